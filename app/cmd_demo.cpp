// pneuforce demo: the whole workbench on its embedded defaults. Identification experiments on
// the simulated rig, identification, tuning of the SMFC and of the PI and SMC baselines on the
// identified model, deployment of all of them and of the paper-default SMFC on the six
// reference cases, a report, and a summary table. Every step is a run in the database, made by
// the same command a user would type, so the lineage is the one those commands record.
#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>

#include <nlohmann/json.hpp>

#include "child_process.hpp"
#include "command.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/sim/metrics.hpp"
#include "progress.hpp"

namespace pneuforce::app {
namespace {

struct DemoOptions {
  std::string db, out_dir = "pneuforce-demo";
  // The designs and payloads of the identification evidence (docs/identification.md): the
  // 3 kg random steps make the mass and the friction visible; validation on an unseen payload.
  std::vector<std::pair<std::string, double>> designs{{"multisine", 0.0}, {"random-steps", 3.0}, {"chirp", 0.0}};
  std::pair<std::string, double> validation_design{"multisine", 1.0};
  double experiment_s = 10.0;
  // A modest budget, spent on a local polish from each kind's hand-set start: docs/tuning.md
  // shows the global search wasting a small budget in the SMFC's 29 dimensions.
  long long budget = 300;
  std::string global_algorithm = "none";
  std::uint64_t seed = 1;
  bool json = false, quiet = false;
};

struct Deployment {
  std::string label, source;  // label in the table; --controller argument
  std::map<std::string, nlohmann::json> by_scenario;  // scenario -> summary
};

nlohmann::json run_stage(const std::vector<std::string>& args, const std::string& what) {
  const ChildResult r = run_self(args);
  if (r.exit_code != 0) throw CommandFailed(r.exit_code, "demo: " + what + " failed (exit " + std::to_string(r.exit_code) + "); the runs made so far stay in the database");
  auto doc = nlohmann::json::parse(r.out, nullptr, false);
  if (doc.is_discarded()) throw CommandFailed(1, "demo: " + what + " printed no JSON result");
  return doc;
}

std::string id_of(const nlohmann::json& doc) {
  for (const char* key : {"run_id", "id"})
    if (doc.is_object() && doc.contains(key) && doc[key].is_string()) return doc[key].get<std::string>();
  throw CommandFailed(1, "demo: a stage's JSON result names no run id");
}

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
  mkdir(o.out_dir.c_str(), 0755);
  const std::vector<std::string> common = {"--db", o.db, "--json", "--quiet"};
  auto with = [&](std::vector<std::string> args) {
    args.insert(args.end(), common.begin(), common.end());
    return args;
  };
  std::vector<std::pair<std::string, double>> stages;
  for (const auto& [design, payload] : o.designs) stages.push_back({"experiment " + design, 1.0});
  stages.push_back({"experiment " + o.validation_design.first + " (validation)", 1.0});
  stages.push_back({"identify", 6.0});
  const std::vector<std::string> tuned_kinds = {"smfc", "pi", "smc"};
  for (const auto& k : tuned_kinds) stages.push_back({"tune " + k, 4.0});
  stages.push_back({"deploy", 3.0});
  stages.push_back({"report", 1.0});
  StageProgress progress(stages, o.quiet);
  std::size_t stage = 0;

  std::vector<std::string> estimation;
  std::uint64_t seed = o.seed;
  auto experiment = [&](const std::pair<std::string, double>& design) {
    char detail[128];
    std::snprintf(detail, sizeof detail, "%s, %g s, payload %g kg on the simulated rig", design.first.c_str(), o.experiment_s,
                  design.second);
    progress.begin(stage, detail);
    const auto doc = run_stage(with({"experiment", "--rig", "sim", "--design", design.first, "--duration",
                                     std::to_string(o.experiment_s), "--payload", std::to_string(design.second), "--seed",
                                     std::to_string(seed++)}),
                               "experiment " + design.first);
    progress.end("run " + id_of(doc));
    ++stage;
    return id_of(doc);
  };
  for (const auto& design : o.designs) estimation.push_back(experiment(design));
  const std::string validation = experiment(o.validation_design);

  progress.begin(stage, std::to_string(estimation.size()) + " logs, validated on " + validation);
  std::vector<std::string> identify_args = {"identify"};
  identify_args.insert(identify_args.end(), estimation.begin(), estimation.end());
  identify_args.insert(identify_args.end(), {"--validate", validation, "--out", o.out_dir + "/plant.toml"});
  const auto identified = run_stage(with(identify_args), "identify");
  const std::string plant_id = id_of(identified);
  progress.end("run " + plant_id + ", parameters in " + o.out_dir + "/plant.toml");
  ++stage;

  std::vector<Deployment> deployments;
  for (const auto& kind : tuned_kinds) {
    progress.begin(stage, "budget " + std::to_string(o.budget) + " on the identified model");
    const auto doc = run_stage(with({"tune", "--plant", plant_id, "--controller", kind, "--budget", std::to_string(o.budget), "--global", o.global_algorithm,
                                     "--seed", std::to_string(o.seed), "--out", o.out_dir + "/tuned-" + kind}),
                               "tune " + kind);
    deployments.push_back({"tuned " + kind, id_of(doc), {}});
    char outcome[160];
    std::snprintf(outcome, sizeof outcome, "run %s, cost %.4g -> %.4g", id_of(doc).c_str(), doc.value("start_cost", 0.0),
                  doc.value("best_cost", 0.0));
    progress.end(outcome);
    ++stage;
  }
  deployments.push_back({"paper smfc", "smfc", {}});

  progress.begin(stage, "4 controllers x 6 reference cases on the simulated rig");
  std::vector<std::string> deployment_ids;
  std::vector<std::string> scenarios;
  for (auto& d : deployments) {
    const auto doc = run_stage(with({"deploy", "--controller", d.source, "--rig", "sim", "--scenario", "all", "--pace", "fast"}),
                               "deploy " + d.label);
    for (const auto& summary : doc) {
      const std::string scenario = summary.value("scenario", "");
      if (std::find(scenarios.begin(), scenarios.end(), scenario) == scenarios.end()) scenarios.push_back(scenario);
      d.by_scenario[scenario] = summary;
      deployment_ids.push_back(summary.value("run_id", ""));
      if (summary.value("status", "") != "finished")
        throw CommandFailed(1, "demo: deployment of " + d.label + " on " + scenario + " ended " + summary.value("status", "") + ": " + summary.value("reason", ""));
    }
  }
  progress.end(std::to_string(deployment_ids.size()) + " deployment runs");
  ++stage;

  progress.begin(stage, "HTML");
  const std::string report_path = o.out_dir + "/report.html";
  // The whole chain on one page: the identification, the three tunings, then the deployments.
  std::vector<std::string> report_args = {"report", plant_id};
  for (const auto& d : deployments)
    if (d.source != "smfc") report_args.push_back(d.source);
  report_args.insert(report_args.end(), deployment_ids.begin(), deployment_ids.end());
  report_args.insert(report_args.end(), {"--out", report_path});
  run_stage(with(report_args), "report");
  progress.end(report_path);

  if (o.json) {
    nlohmann::ordered_json j;
    j["experiments"] = estimation;
    j["validation"] = validation;
    j["identification"] = plant_id;
    nlohmann::ordered_json deps = nlohmann::ordered_json::array();
    for (const auto& d : deployments) {
      nlohmann::ordered_json per = nlohmann::ordered_json::object();
      for (const auto& [s, summary] : d.by_scenario) per[s] = {{"run_id", summary["run_id"]}, {"metrics", summary["metrics"]}};
      deps.push_back({{"controller", d.label}, {"source", d.source}, {"scenarios", per}});
    }
    j["deployments"] = deps;
    j["report"] = report_path;
    j["db"] = o.db;
    j["elapsed_s"] = progress.elapsed_s();
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("pneuforce demo: identified plant %s from %zu experiments (validated on %s)\n", plant_id.c_str(), estimation.size(),
              validation.c_str());
  for (const auto& d : deployments)
    std::printf("  %-11s controller from %s\n", d.label.c_str(), d.source.c_str());
  print_summary(deployments, scenarios);
  std::printf("\nreport:   %s\ndatabase: %s (pneuforce runs list --db %s)\ntime:     %.1f s\n", report_path.c_str(), o.db.c_str(),
              o.db.c_str(), progress.elapsed_s());
}

void setup(CLI::App& root) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = root.add_subcommand("demo", "The whole chain on the simulated rig: experiments, identify, tune, deploy, compare, report");
  cmd->add_option("--out-dir", o->out_dir, "Folder for the report and the identified/tuned files")->capture_default_str();
  cmd->add_option("--budget", o->budget, "Objective evaluations per tuning")->capture_default_str();
  cmd->add_option("--global", o->global_algorithm, "Global search of each tuning (none: local polish only)")->capture_default_str();
  cmd->add_option("--experiment-s", o->experiment_s, "Length of each identification experiment, s")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the experiments and the searches")->capture_default_str();
  add_db_option(cmd, &o->db);
  add_json_option(cmd, &o->json);
  add_quiet_option(cmd, &o->quiet);
  cmd->callback([o] { run(*o); });
}

const bool registered = register_command("demo", setup);

}  // namespace
}  // namespace pneuforce::app
