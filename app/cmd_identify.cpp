// pneuforce identify: fit the plant to experiment runs or rig logs, print the parameter table
// and the fits, store an identification run with lineage, write the parameters as TOML.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/identify/config.hpp"
#include "pneuforce/identify/identify.hpp"

namespace pneuforce::app {
namespace {

struct IdentifyCli {
  std::vector<std::string> estimation, validation;
  std::string config, out, db_path;
  bool json = false, quiet = false;
};

struct Source {
  db::RigLog log;
  std::string run_id;  // "" for a file
};

// A file path is read strictly (rig-log.md); anything else must name a run in the database.
Source load_source(db::Store& store, const std::string& what) {
  Source s;
  if (std::filesystem::exists(what)) {
    s.log = db::read_rig_log(what);
    s.log.set_meta("source", what);
    return s;
  }
  const auto run = store.find_run(what);
  if (!run) throw InputError("'" + what + "': neither a rig log file nor a run in " + store.path());
  if (run->kind != db::RunKind::experiment)
    throw InputError("'" + what + "': run " + run->id + " is a " + db::to_string(run->kind) + " run, expected an experiment");
  s.run_id = run->id;
  s.log = store.samples(run->id);
  s.log.set_meta("source", run->id);
  return s;
}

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
    for (const auto& c : fit.channels) std::printf(" %8.2f", c.fit_percent);
    std::printf("%s\n", fit.simulated_ok ? "" : "  diverged");
  }
  std::printf("\n%s", r.summary.BriefReport().c_str());
}

nlohmann::json to_json(const identify::IdentifyResult& r, const std::string& run_id) {
  auto finite = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json params = nlohmann::json::array();
  for (const auto& e : r.estimates)
    params.push_back({{"name", e.name}, {"unit", e.unit}, {"start", e.start}, {"estimate", e.estimate},
                      {"std_error", e.std_error}, {"ci95", {finite(e.ci_low), finite(e.ci_high)}},
                      {"lower", e.lower}, {"upper", e.upper}, {"fixed", e.fixed}, {"at_bound", e.at_bound},
                      {"undetermined", e.undetermined}});
  nlohmann::json fits = nlohmann::json::array();
  for (const auto& f : r.summary.fits) {
    nlohmann::json ch = nlohmann::json::object();
    for (const auto& c : f.channels) ch[c.channel] = {{"fit_percent", finite(c.fit_percent)}, {"rms", finite(c.rms)}, {"noise_sigma", c.noise_sigma}};
    fits.push_back({{"log", f.name}, {"role", f.role}, {"simulated_ok", f.simulated_ok}, {"channels", ch}});
  }
  nlohmann::json stages = nlohmann::json::array();
  for (const auto& s : r.summary.stages)
    stages.push_back({{"stage", identify::to_string(s.stage)}, {"iterations", s.iterations}, {"initial_cost", s.initial_cost},
                      {"final_cost", s.final_cost}, {"time_s", s.time_s}, {"converged", s.converged}, {"termination", s.termination}});
  nlohmann::json cov = nlohmann::json::array();
  for (int i = 0; i < r.covariance.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < r.covariance.cols(); ++j) row.push_back(r.covariance(i, j));
    cov.push_back(row);
  }
  nlohmann::json names = nlohmann::json::array();
  for (auto id : r.free_ids) names.push_back(std::string(plant::param_info(id).name));
  return {{"run_id", run_id}, {"ok", r.summary.ok}, {"message", r.summary.message}, {"parameters", params},
          {"fits", fits}, {"stages", stages}, {"undetermined", r.summary.undetermined},
          {"residual_variance", r.summary.residual_variance},
          {"residual_correlation_samples", r.summary.residual_correlation_samples},
          {"covariance", {{"names", names}, {"matrix", cov}}}, {"total_time_s", r.summary.total_time_s}};
}

void store_result(db::Store& store, const std::string& id, const identify::IdentifyResult& r,
                  const identify::IdentifyOptions& options) {
  std::vector<db::ParameterRecord> params;
  for (const auto& e : r.estimates) {
    db::ParameterRecord p{e.name, e.estimate, e.lower, e.upper, std::nullopt, e.fixed, e.unit};
    if (!e.fixed && !e.undetermined) p.std_error = e.std_error;
    params.push_back(p);
  }
  store.add_parameters(id, params);
  std::vector<db::MetricRecord> metrics;
  for (const auto& f : r.summary.fits)
    for (const auto& c : f.channels)
      if (std::isfinite(c.fit_percent)) metrics.push_back({f.role + ":" + f.name, "fit_" + c.channel + "_percent", c.fit_percent});
  for (const auto& s : r.summary.residuals) {
    metrics.push_back({"", "residual_" + s.channel + "_std_sigma", s.std_dev});
    metrics.push_back({"", "residual_" + s.channel + "_outlier_fraction", s.outlier_fraction});
  }
  metrics.push_back({"", "residual_variance", r.summary.residual_variance});
  metrics.push_back({"", "residual_correlation_samples", r.summary.residual_correlation_samples});
  metrics.push_back({"", "undetermined_count", static_cast<double>(r.summary.undetermined.size())});
  metrics.push_back({"", "total_time_s", r.summary.total_time_s});
  store.add_metrics(id, metrics);
  store.add_artifact(id, {"ceres-summary.txt", "text/plain", r.summary.FullReport()});
  store.add_artifact(id, {"identify-config.toml", "application/toml", identify::identify_config_to_toml(options)});
  if (r.summary.ok) store.add_artifact(id, {"params.toml", "application/toml", plant::params_to_toml(r.params)});
  store.add_artifact(id, {"identification.json", "application/json", to_json(r, id).dump(2)});
}

void run(const IdentifyCli& c) {
  identify::IdentifyOptions options = c.config.empty() ? identify::IdentifyOptions{} : identify::load_identify_config(c.config);
  if (!c.quiet)
    options.progress = [](const identify::ProgressEvent& e) {
      std::fprintf(stderr, "identify: %-9s iter %3d  cost %12.6g  step %10.3g  %7.1f s\n", identify::to_string(e.stage),
                   e.iteration, e.cost, e.step_norm, e.elapsed_s);
    };
  auto store = db::Store::open(c.db_path);
  nlohmann::json inputs = {{"estimation", c.estimation}, {"validation", c.validation}};
  db::NewRun nr;
  nr.kind = db::RunKind::identification;
  nr.name = "identify " + std::to_string(c.estimation.size()) + " log(s)";
  nr.config_json = nlohmann::json{{"inputs", inputs}, {"config_file", c.config},
                                  {"config", identify::identify_config_to_toml(options)}}.dump();
  // The run exists before anything is read, so that a refused log is a failed run too.
  const std::string id = store->create_run(nr);
  std::vector<db::RigLog> est, val;
  identify::IdentifyResult r;
  try {
    std::vector<db::LineageRecord> parents;
    for (const auto& what : c.estimation) {
      Source s = load_source(*store, what);
      if (!s.run_id.empty()) parents.push_back({s.run_id, "estimation"});
      est.push_back(std::move(s.log));
    }
    for (const auto& what : c.validation) {
      Source s = load_source(*store, what);
      if (!s.run_id.empty()) parents.push_back({s.run_id, "validation"});
      val.push_back(std::move(s.log));
    }
    if (!parents.empty()) store->add_lineage(id, parents);
    if (!c.quiet) std::fprintf(stderr, "identify: run %s, %zu estimation and %zu validation log(s)\n", id.c_str(), est.size(), val.size());
    r = identify::identify(est, val, options);
    store_result(*store, id, r, options);
  } catch (const std::exception& e) {
    store->finish_run(id, db::RunStatus::failed, e.what());
    throw;
  }
  if (r.summary.ok && !c.out.empty()) {
    std::ofstream out(c.out);
    out << "# identified by pneuforce identify, run " << id << "\n" << plant::params_to_toml(r.params);
    if (!out) {
      store->finish_run(id, db::RunStatus::failed, "cannot write " + c.out);
      throw InputError(c.out + ": cannot write the parameter file");
    }
  }
  store->finish_run(id, r.summary.ok ? db::RunStatus::finished : db::RunStatus::failed, r.summary.message);
  if (c.json) std::cout << to_json(r, id).dump(2) << "\n";
  else print_table(r);
  if (!r.summary.ok) throw CommandFailed(2, "identify: " + r.summary.message + " (stored as failed run " + id + ")");
  if (!c.quiet) std::fprintf(stderr, "identify: run %s finished%s\n", id.c_str(), c.out.empty() ? "" : ("; parameters in " + c.out).c_str());
}

void setup(CLI::App& root) {
  auto c = std::make_shared<IdentifyCli>();
  CLI::App* cmd = root.add_subcommand("identify", "Fit the plant model to experiment runs or rig logs (Ceres output-error, multiple shooting)");
  cmd->add_option("logs", c->estimation, "Estimation data: experiment run ids or rig log CSV files")->required();
  cmd->add_option("--validate", c->validation, "Validation data (free-run fit only): run ids or rig log files");
  cmd->add_option("--config", c->config, "Identification TOML (docs/identification.md)")->check(CLI::ExistingFile);
  cmd->add_option("--out", c->out, "Write the identified parameters as TOML (read by simulate --params and tune)");
  add_db_option(cmd, &c->db_path);
  add_json_option(cmd, &c->json);
  add_quiet_option(cmd, &c->quiet);
  cmd->callback([c] { run(*c); });
}

const bool registered = register_command("identify", setup);

}  // namespace
}  // namespace pneuforce::app
