#include "demo.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cstdio>

#include "child_process.hpp"
#include "command.hpp"
#include "progress.hpp"

namespace pneuforce::app {
namespace {

nlohmann::json run_stage(const std::vector<std::string>& args, const std::string& what) {
  const ChildResult r = run_self(args);
  if (r.exit_code != 0)
    throw CommandFailed(r.exit_code, "demo: " + what + " failed (exit " + std::to_string(r.exit_code) +
                                         "); the runs made so far stay in the database");
  auto doc = nlohmann::json::parse(r.out, nullptr, false);
  if (doc.is_discarded()) throw CommandFailed(1, "demo: " + what + " printed no JSON result");
  return doc;
}

std::string id_of(const nlohmann::json& doc) {
  for (const char* key : {"run_id", "id"})
    if (doc.is_object() && doc.contains(key) && doc[key].is_string()) return doc[key].get<std::string>();
  throw CommandFailed(1, "demo: a stage's JSON result names no run id");
}

}  // namespace

DemoResult run_demo(const DemoOptions& o) {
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

  DemoResult result;
  std::vector<std::string>& estimation = result.estimation;
  std::uint64_t seed = o.seed;
  auto experiment = [&](const std::pair<std::string, double>& design) {
    char detail[128];
    std::snprintf(detail, sizeof detail, "%s, %g s, payload %g kg on the simulated rig", design.first.c_str(),
                  o.experiment_s, design.second);
    progress.begin(stage, detail);
    const auto doc = run_stage(
        with({"experiment", "--rig", "sim", "--design", design.first, "--duration", std::to_string(o.experiment_s),
              "--payload", std::to_string(design.second), "--seed", std::to_string(seed++)}),
        "experiment " + design.first);
    progress.end("run " + id_of(doc));
    ++stage;
    return id_of(doc);
  };
  for (const auto& design : o.designs) estimation.push_back(experiment(design));
  result.validation = experiment(o.validation_design);
  const std::string& validation = result.validation;

  progress.begin(stage, std::to_string(estimation.size()) + " logs, validated on " + validation);
  std::vector<std::string> identify_args = {"identify"};
  identify_args.insert(identify_args.end(), estimation.begin(), estimation.end());
  identify_args.insert(identify_args.end(), {"--validate", validation, "--out", o.out_dir + "/plant.toml"});
  const auto identified = run_stage(with(identify_args), "identify");
  result.identification = id_of(identified);
  const std::string& plant_id = result.identification;
  progress.end("run " + plant_id + ", parameters in " + o.out_dir + "/plant.toml");
  ++stage;

  std::vector<Deployment>& deployments = result.deployments;
  for (const auto& kind : tuned_kinds) {
    progress.begin(stage, "budget " + std::to_string(o.budget) + " on the identified model");
    const auto doc = run_stage(
        with({"tune", "--plant", plant_id, "--controller", kind, "--budget", std::to_string(o.budget), "--global",
              o.global_algorithm, "--seed", std::to_string(o.seed), "--out", o.out_dir + "/tuned-" + kind}),
        "tune " + kind);
    deployments.push_back({"tuned " + kind, id_of(doc), {}});
    char outcome[160];
    std::snprintf(outcome, sizeof outcome, "run %s, cost %.4g -> %.4g", id_of(doc).c_str(),
                  doc.value("start_cost", 0.0), doc.value("best_cost", 0.0));
    progress.end(outcome);
    ++stage;
  }
  deployments.push_back({"paper smfc", "smfc", {}});

  progress.begin(stage, "4 controllers x 6 reference cases on the simulated rig");
  std::vector<std::string> deployment_ids;
  std::vector<std::string>& scenarios = result.scenarios;
  for (auto& d : deployments) {
    const auto doc =
        run_stage(with({"deploy", "--controller", d.source, "--rig", "sim", "--scenario", "all", "--pace", "fast"}),
                  "deploy " + d.label);
    for (const auto& summary : doc) {
      const std::string scenario = summary.value("scenario", "");
      if (std::find(scenarios.begin(), scenarios.end(), scenario) == scenarios.end()) scenarios.push_back(scenario);
      d.by_scenario[scenario] = summary;
      deployment_ids.push_back(summary.value("run_id", ""));
      if (summary.value("status", "") != "finished")
        throw CommandFailed(1, "demo: deployment of " + d.label + " on " + scenario + " ended " +
                                   summary.value("status", "") + ": " + summary.value("reason", ""));
    }
  }
  progress.end(std::to_string(deployment_ids.size()) + " deployment runs");
  ++stage;

  progress.begin(stage, "HTML");
  result.report_path = o.out_dir + "/report.html";
  const std::string& report_path = result.report_path;
  // The whole chain on one page: the identification, the three tunings, then the deployments.
  std::vector<std::string> report_args = {"report", plant_id};
  for (const auto& d : deployments)
    if (d.source != "smfc") report_args.push_back(d.source);
  report_args.insert(report_args.end(), deployment_ids.begin(), deployment_ids.end());
  report_args.insert(report_args.end(), {"--out", report_path});
  run_stage(with(report_args), "report");
  progress.end(report_path);
  result.elapsed_s = progress.elapsed_s();
  return result;
}

}  // namespace pneuforce::app
