// pneuforce demo: the whole workbench on its embedded defaults (the chain in demo.hpp), then
// a summary table per metric.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "demo.hpp"

namespace pneuforce::app {
namespace {

void print_summary(const std::vector<Deployment>& deployments, const std::vector<std::string>& scenarios) {
  for (const char* metric : {"iae_ns", "rmse_n", "max_abs_n", "tv_per_s", "air_g"}) {
    std::printf("\n%s per scenario (lower is better; * marks the best)\n%-14s", metric, "scenario");
    for (const auto& d : deployments) std::printf(" %16s", d.label.c_str());
    std::printf("\n");
    for (const auto& s : scenarios) {
      std::printf("%-14s", s.c_str());
      double best = 1e300;
      for (const auto& d : deployments) best = std::min(best, d.by_scenario.at(s)["metrics"].value(metric, 1e300));
      for (const auto& d : deployments) {
        const double v = d.by_scenario.at(s)["metrics"].value(metric, 0.0);
        std::printf(" %15.4g%s", v, v == best ? "*" : " ");
      }
      std::printf("\n");
    }
  }
}

void run(const DemoOptions& o) {
  const DemoResult r = run_demo(o);
  if (o.json) {
    nlohmann::ordered_json j;
    j["experiments"] = r.estimation;
    j["validation"] = r.validation;
    j["identification"] = r.identification;
    nlohmann::ordered_json deps = nlohmann::ordered_json::array();
    for (const auto& d : r.deployments) {
      nlohmann::ordered_json per = nlohmann::ordered_json::object();
      for (const auto& [s, summary] : d.by_scenario)
        per[s] = {{"run_id", summary["run_id"]}, {"metrics", summary["metrics"]}};
      deps.push_back({{"controller", d.label}, {"source", d.source}, {"scenarios", per}});
    }
    j["deployments"] = deps;
    j["report"] = r.report_path;
    j["db"] = o.db;
    j["elapsed_s"] = r.elapsed_s;
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("pneuforce demo: identified plant %s from %zu experiments (validated on %s)\n", r.identification.c_str(),
              r.estimation.size(), r.validation.c_str());
  for (const auto& d : r.deployments) std::printf("  %-11s controller from %s\n", d.label.c_str(), d.source.c_str());
  print_summary(r.deployments, r.scenarios);
  std::printf("\nreport:   %s\ndatabase: %s (pneuforce runs list --db %s)\ntime:     %.1f s\n", r.report_path.c_str(),
              o.db.c_str(), o.db.c_str(), r.elapsed_s);
}

void setup(CLI::App& root) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = root.add_subcommand(
      "demo", "The whole chain on the simulated rig: experiments, identify, tune, deploy, compare, report");
  cmd->add_option("--out-dir", o->out_dir, "Folder for the report and the identified/tuned files")
      ->capture_default_str();
  cmd->add_option("--budget", o->budget, "Objective evaluations per tuning")->capture_default_str();
  cmd->add_option("--global", o->global_algorithm, "Global search of each tuning (none: local polish only)")
      ->capture_default_str();
  cmd->add_option("--experiment-s", o->experiment_s, "Length of each identification experiment, s")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the experiments and the searches")->capture_default_str();
  add_db_option(cmd, &o->db);
  add_json_option(cmd, &o->json);
  add_quiet_option(cmd, &o->quiet);
  cmd->callback([o] { run(*o); });
}

const bool registered = register_command("demo", setup);

}  // namespace
}  // namespace pneuforce::app
