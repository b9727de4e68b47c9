// The README's main job end to end: `pneuforce demo` runs the whole chain on the simulated lab
// rig (unlike the defaults), identifies it close to its truth, tunes four controllers with
// equivalent control, deploys them and the hand-set default in and out of sample, prints a
// headline table and a verdict, stores every step as a run with its lineage, writes a report
// under 8 MB whose summary comes first and that renders in headless Chromium; a second demo in
// the same database adds runs without breaking on the old ones.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "browser.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/plant/params.hpp"

namespace {

namespace fs = std::filesystem;
using namespace pneuforce;
namespace browser = pneuforce::testing;

struct DemoRun {
  int exit_code = -1;
  nlohmann::json doc;
};

// Short experiments and budgets keep the test fast; the defaults are measured in docs.
DemoRun run_demo(const fs::path& dir, int budget, bool json = true) {
  const fs::path out = dir / "out.json";
  const std::string command = "cd '" + dir.string() + "' && '" + std::string(PNEUFORCE_BIN) + "' demo --quiet " +
                              (json ? "--json" : "") + " --experiment-s 6 --budget " + std::to_string(budget) +
                              " --db demo.db --out-dir demo > '" + out.string() + "' 2> '" +
                              (dir / "err.txt").string() + "'";
  DemoRun r;
  const int status = std::system(command.c_str());
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.doc =
      json ? nlohmann::json::parse(browser::read_file(out), nullptr, false) : nlohmann::json(browser::read_file(out));
  return r;
}

// Each free parameter of the lab rig within its tolerance of the truth. 5 % for most (the
// parameters the equivalent control inverts come out within 0.5 %, the mass and the viscous
// friction within 3 %); the static friction and the Stribeck velocity are weakly determined by
// these designs (the demo's defaults give -12.5 % and +72 %, their intervals miss the truth:
// docs/identification.md), so they only have to stay within 25 % and a factor of two.
double tolerance_of(const std::string& name) {
  if (name == "static_n") return 0.25;
  if (name == "stribeck_mps") return 1.0;
  return 0.05;
}

void expect_identified_near_truth(const nlohmann::json& parameters) {
  const plant::Params truth = plant::lab_rig_params();
  int free = 0;
  for (const auto& p : parameters) {
    const std::string name = p["name"];
    const auto id = plant::find_param(name);
    ASSERT_TRUE(id.has_value()) << name;
    EXPECT_DOUBLE_EQ(p["truth"].get<double>(), truth[*id]) << name;
    if (p["fixed"].get<bool>()) continue;
    ++free;
    const double est = p["estimate"], t = truth[*id];
    EXPECT_LT(std::abs(est / t - 1.0), tolerance_of(name))
        << name << " " << est << " truth " << t << " ci " << p["ci95"];
  }
  EXPECT_GE(free, 12);
}

TEST(Demo, RunsTheWholeChainTwiceAndItsReportRenders) {
  const fs::path dir = browser::artefact_dir() / "demo";
  fs::remove_all(dir);
  fs::create_directories(dir);

  const DemoRun first = run_demo(dir, 40);
  ASSERT_EQ(first.exit_code, 0) << browser::read_file(dir / "err.txt");
  ASSERT_TRUE(first.doc.is_object());
  EXPECT_EQ(first.doc["rig"], "sim:lab");
  expect_identified_near_truth(first.doc["parameters"]);
  const std::string identification = first.doc["identification"];
  // The verdict names a controller that won and where it lost; the headline has every one.
  ASSERT_TRUE(first.doc["verdict"].is_string());
  EXPECT_NE(first.doc["verdict"].get<std::string>().find(" won: held-out summed IAE"), std::string::npos)
      << first.doc["verdict"];
  ASSERT_EQ(first.doc["headline"].size(), 5u);
  for (const auto& h : first.doc["headline"]) {
    EXPECT_GT(h["held_out_iae_ns"].get<double>(), 0.0) << h["controller"];
    EXPECT_GT(h["in_sample_iae_ns"].get<double>(), 0.0) << h["controller"];
  }
  EXPECT_TRUE(first.doc["headline"][4]["tuning_improvement_pct"].is_null());  // the hand-set default is not tuned
  EXPECT_TRUE(first.doc["headline"][0]["tuning_improvement_pct"].is_number());
  EXPECT_EQ(first.doc["held_out"].size(), 4u);
  // The tunings' own held-out costs (on the model) against the rig: six pairs of four tuned
  // controllers, each counted once; the rig's lowest is the tuned row with the lowest held-out IAE.
  const auto& trust = first.doc["model_vs_rig"];
  EXPECT_EQ(trust["pairs_alike"].get<int>() + trust["pairs_opposite"].get<int>() + trust["pairs_left_out"].get<int>(),
            6)
      << trust;
  std::string rig_lowest;
  double low = INFINITY;
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& h = first.doc["headline"][i];
    EXPECT_TRUE(first.doc["tunings"][i]["holdout_cost"].is_number()) << first.doc["tunings"][i];
    if (h["held_out_iae_ns"].get<double>() < low) low = h["held_out_iae_ns"], rig_lowest = h["controller"];
  }
  EXPECT_EQ(trust["rig_lowest"], rig_lowest);
  std::set<std::string> tuned_labels;
  for (std::size_t i = 0; i < 4; ++i) tuned_labels.insert(first.doc["headline"][i]["controller"].get<std::string>());
  EXPECT_TRUE(tuned_labels.count(trust["model_lowest"].get<std::string>())) << trust;
  ASSERT_EQ(first.doc["deployments"].size(), 5u);
  std::vector<std::string> deployment_ids;
  for (const auto& d : first.doc["deployments"]) {
    ASSERT_EQ(d["scenarios"].size(), 10u) << d["controller"];
    for (const auto& [scenario, s] : d["scenarios"].items()) {
      deployment_ids.push_back(s["run_id"]);
      EXPECT_GT(s["metrics"]["iae_ns"].get<double>(), 0.0) << scenario;
    }
  }

  // Every step is a finished run, and the lineage leads from a tuned deployment back to the
  // experiments through the tuning and the identification.
  auto store = db::Store::open((dir / "demo.db").string());
  db::RunFilter limit_1000;
  limit_1000.limit = 1000;
  const auto runs = store->list_runs(limit_1000);
  EXPECT_EQ(runs.size(), 4u + 1u + 4u + 50u);
  for (const auto& r : runs) EXPECT_EQ(r.status, db::RunStatus::finished) << r.id << " " << r.name;
  // The lab rig's truth is stored with each experiment, and the deployments name the rig.
  const auto truth_file = store->artifact(first.doc["experiments"][0].get<std::string>(), "truth.toml");
  ASSERT_TRUE(truth_file.has_value());
  const plant::Params stored =
      plant::params_from_toml_string(truth_file->content, "truth.toml", plant::simulated_rig_params());
  EXPECT_EQ(stored.values, plant::lab_rig_params().values);
  const auto deployed =
      store->find_run(first.doc["deployments"][0]["scenarios"]["cycloid"]["run_id"].get<std::string>());
  ASSERT_TRUE(deployed.has_value());
  EXPECT_EQ(nlohmann::json::parse(deployed->config_json).value("rig", ""), "sim:lab");
  const auto tuned_deployment = store->parents(first.doc["deployments"][0]["scenarios"]["cycloid"]["run_id"]);
  ASSERT_EQ(tuned_deployment.size(), 1u);
  const auto tuning_parents = store->parents(tuned_deployment[0].parent_id);
  ASSERT_EQ(tuning_parents.size(), 1u);
  EXPECT_EQ(tuning_parents[0].parent_id, identification);
  EXPECT_EQ(store->parents(identification).size(), 4u);  // three for estimation, one for validation

  const fs::path report = dir / first.doc["report"].get<std::string>();
  ASSERT_TRUE(fs::exists(report));
  EXPECT_LT(fs::file_size(report), 8u * 1000u * 1000u);
  const std::string html = browser::read_file(report);
  const auto summary = html.find("id=\"pf-summary\"");
  ASSERT_NE(summary, std::string::npos);
  EXPECT_EQ(html.find("<section"), html.rfind("<section", summary)) << "the summary is not the first section";
  const browser::BrowserRun browser = browser::open_in_chromium(report, "--dump-dom");
  const browser::PageStatus status = browser::status_of(browser.dom);
  EXPECT_EQ(status.status, "ok") << status.text;
  EXPECT_GT(status.expected, 24);
  EXPECT_EQ(status.drawn, status.expected);
  EXPECT_EQ(browser::console_lines(browser.log), "");

  // The text output ends with the headline table and the verdict.
  const DemoRun second = run_demo(dir, 20, false);
  ASSERT_EQ(second.exit_code, 0) << browser::read_file(dir / "err.txt");
  const std::string text = second.doc.get<std::string>();
  const auto headline = text.find("\nHeadline on sim:lab");
  ASSERT_NE(headline, std::string::npos) << text;
  EXPECT_NE(text.find("\nVerdict: ", headline), std::string::npos) << text;
  EXPECT_NE(text.find("\nModel against rig: the tunings' held-out costs", headline), std::string::npos) << text;
  EXPECT_EQ(store->list_runs(limit_1000).size(), 2 * runs.size());
  for (const auto& id : deployment_ids) EXPECT_TRUE(store->find_run(id).has_value()) << id;
}

TEST(Demo, RefusesAnUnknownSimulatedRigWithTheNames) {
  const fs::path dir = browser::artefact_dir() / "demo-bad-rig";
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const std::string cmd : {"experiment --design chirp", "deploy --controller pi --scenario cycloid"}) {
    const std::string command = "cd '" + dir.string() + "' && '" + std::string(PNEUFORCE_BIN) + "' " + cmd +
                                " --rig sim:bogus --db x.db 2> err.txt";
    const int status = std::system(command.c_str());
    EXPECT_NE(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 0) << cmd;
    const std::string err = browser::read_file(dir / "err.txt");
    EXPECT_NE(err.find("--rig: 'sim:bogus' is not a simulated rig"), std::string::npos) << err;
    EXPECT_NE(err.find("sim:lab"), std::string::npos) << err;
  }
}

}  // namespace
