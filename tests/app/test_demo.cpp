// The README's main job end to end: `pneuforce demo` runs the whole chain on the simulated rig,
// stores every step as a run with its lineage, writes a report that renders in headless
// Chromium, and a second demo in the same database adds runs without breaking on the old ones.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "browser.hpp"
#include "pneuforce/db/store.hpp"

namespace {

namespace fs = std::filesystem;
using namespace pneuforce;
namespace browser = pneuforce::testing;

struct DemoRun {
  int exit_code = -1;
  nlohmann::json doc;
};

DemoRun run_demo(const fs::path& dir, int budget) {
  const fs::path out = dir / "out.json";
  const std::string command = "cd '" + dir.string() + "' && '" + std::string(PNEUFORCE_BIN) +
                              "' demo --quiet --json --experiment-s 6 --budget " + std::to_string(budget) +
                              " --db demo.db --out-dir demo > '" + out.string() + "' 2> '" +
                              (dir / "err.txt").string() + "'";
  DemoRun r;
  const int status = std::system(command.c_str());
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.doc = nlohmann::json::parse(browser::read_file(out), nullptr, false);
  return r;
}

TEST(Demo, RunsTheWholeChainTwiceAndItsReportRenders) {
  const fs::path dir = browser::artefact_dir() / "demo";
  fs::remove_all(dir);
  fs::create_directories(dir);

  const DemoRun first = run_demo(dir, 40);
  ASSERT_EQ(first.exit_code, 0) << browser::read_file(dir / "err.txt");
  ASSERT_TRUE(first.doc.is_object());
  const std::string identification = first.doc["identification"];
  ASSERT_EQ(first.doc["deployments"].size(), 4u);
  std::vector<std::string> deployment_ids;
  for (const auto& d : first.doc["deployments"]) {
    ASSERT_EQ(d["scenarios"].size(), 6u) << d["controller"];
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
  EXPECT_EQ(runs.size(), 4u + 1u + 3u + 24u);
  for (const auto& r : runs) EXPECT_EQ(r.status, db::RunStatus::finished) << r.id << " " << r.name;
  const auto tuned_deployment = store->parents(first.doc["deployments"][0]["scenarios"]["cycloid"]["run_id"]);
  ASSERT_EQ(tuned_deployment.size(), 1u);
  const auto tuning_parents = store->parents(tuned_deployment[0].parent_id);
  ASSERT_EQ(tuning_parents.size(), 1u);
  EXPECT_EQ(tuning_parents[0].parent_id, identification);
  EXPECT_EQ(store->parents(identification).size(), 4u);  // three for estimation, one for validation

  const fs::path report = dir / first.doc["report"].get<std::string>();
  ASSERT_TRUE(fs::exists(report));
  const browser::BrowserRun browser = browser::open_in_chromium(report, "--dump-dom");
  const browser::PageStatus status = browser::status_of(browser.dom);
  EXPECT_EQ(status.status, "ok") << status.text;
  EXPECT_GT(status.expected, 24);
  EXPECT_EQ(status.drawn, status.expected);
  EXPECT_EQ(browser::console_lines(browser.log), "");

  const DemoRun second = run_demo(dir, 20);
  ASSERT_EQ(second.exit_code, 0) << browser::read_file(dir / "err.txt");
  EXPECT_NE(second.doc["identification"], first.doc["identification"]);
  EXPECT_EQ(store->list_runs(limit_1000).size(), 2 * runs.size());
  for (const auto& id : deployment_ids) EXPECT_TRUE(store->find_run(id).has_value()) << id;
}

}  // namespace
