// pneuforce identify: fit the plant to experiment runs or rig logs, print the parameter table
// and the fits, store an identification run with lineage, write the parameters as TOML.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/identify/config.hpp"
#include "pneuforce/workflow/identification.hpp"
#include "pneuforce/workflow/identify.hpp"

namespace pneuforce::app {
namespace {

struct IdentifyCli {
  std::vector<std::string> estimation, validation;
  std::string config, out, db_path, profile;
  bool json = false, quiet = false;
};

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string flags(const identify::ParameterEstimate& e) {
  std::string f = e.fixed ? "fixed" : "";
  if (e.at_bound) f += f.empty() ? "at bound" : ", at bound";
  if (e.undetermined) f += f.empty() ? "undetermined" : ", undetermined";
  return f;
}

void print_table(const identify::IdentifyResult& r) {
  std::printf("%-22s %-11s %12s %12s %27s  %s\n", "parameter", "unit", "start", "estimate", "95 % interval", "flags");
  for (const auto& e : r.estimates) {
    const std::string interval = e.fixed ? "" : "[" + number(e.ci_low) + ", " + number(e.ci_high) + "]";
    std::printf("%-22s %-11s %12s %12s %27s  %s\n", e.name.c_str(), e.unit.c_str(), number(e.start).c_str(),
                number(e.estimate).c_str(), interval.c_str(), flags(e).c_str());
  }
  std::printf("\n%-11s %-24s %8s %8s %8s %8s   (fit %%, free run)\n", "role", "log", "f", "p1", "p2", "x");
  for (const auto& fit : r.summary.fits) {
    std::printf("%-11s %-24s", fit.role.c_str(), fit.name.c_str());
    for (const char* name : {"f", "p1", "p2", "x"}) {  // by name: a stage subset fits only some
      const auto c =
          std::find_if(fit.channels.begin(), fit.channels.end(), [&](const auto& ch) { return ch.channel == name; });
      if (c == fit.channels.end())
        std::printf(" %8s", "-");
      else
        std::printf(" %8.2f", c->fit_percent);
    }
    std::printf("%s\n", fit.simulated_ok ? "" : "  diverged");
  }
  if (!r.summary.fit_meaning.empty()) std::printf("%s\n", r.summary.fit_meaning.c_str());
  std::printf("\n%s", r.summary.BriefReport().c_str());
}

void run(const IdentifyCli& c) {
  workflow::IdentifyRequest q;
  q.estimation = c.estimation;
  q.validation = c.validation;
  q.config_path = c.config;
  q.out_path = c.out;
  q.profile_path = c.profile;
  if (!c.config.empty()) q.options = identify::load_identify_config(c.config);
  if (!c.quiet)
    q.options.progress = [](const identify::ProgressEvent& e) {
      std::fprintf(stderr, "identify: %-9s iter %3d  cost %12.6g  step %10.3g  %7.1f s\n", identify::to_string(e.stage),
                   e.iteration, e.cost, e.step_norm, e.elapsed_s);
    };
  auto store = db::Store::open(c.db_path);
  const workflow::IdentifyOutcome out = workflow::run_identification(*store, q, c.quiet ? nullptr : stderr);
  const identify::IdentifyResult& r = out.result;
  if (c.json)
    std::cout << workflow::to_json(workflow::identification_record(r, out.run_id)) << "\n";
  else
    print_table(r);
  if (!r.summary.ok)
    throw CommandFailed(2, "identify: " + r.summary.message + " (stored as failed run " + out.run_id + ")");
  if (!c.quiet)
    std::fprintf(stderr, "identify: run %s finished%s\n", out.run_id.c_str(),
                 c.out.empty() ? "" : ("; parameters in " + c.out).c_str());
}

void setup(CLI::App& root) {
  auto c = std::make_shared<IdentifyCli>();
  CLI::App* cmd = root.add_subcommand(
      "identify", "Fit the plant model to experiment runs or rig logs (Ceres output-error, multiple shooting)");
  cmd->add_option("logs", c->estimation, "Estimation data: experiment run ids or rig log CSV files")->required();
  cmd->add_option("--validate", c->validation, "Validation data (free-run fit only): run ids or rig log files");
  cmd->add_option("--config", c->config, "Identification TOML (docs/identification.md)")->check(CLI::ExistingFile);
  cmd->add_option("--out", c->out, "Write the identified parameters as TOML (read by simulate --params and tune)");
  cmd->add_option("--profile", c->profile,
                  "Log profile TOML for log files in another lab's layout (docs/log-profiles.md)")
      ->check(CLI::ExistingFile);
  add_db_option(cmd, &c->db_path);
  add_json_option(cmd, &c->json);
  add_quiet_option(cmd, &c->quiet);
  cmd->callback([c] { run(*c); });
}

const bool registered = register_command("identify", setup);

}  // namespace
}  // namespace pneuforce::app
