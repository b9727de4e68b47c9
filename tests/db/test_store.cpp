// The run database through its contract: runs, records, samples, lineage, deletion and the
// views (compare, lineage) the CLI prints.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "db_test_util.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/core/version.hpp"
#include "pneuforce/db/run_io.hpp"
#include "pneuforce/db/store.hpp"
#include "rig_log_samples.hpp"

namespace pneuforce::db {
namespace {

using testing_support::TempDir;

class StoreTest : public ::testing::Test {
 protected:
  TempDir dir;
  std::string path = dir.file("runs.db");
  std::unique_ptr<Store> store = Store::open(path);

  std::string make_run(RunKind kind, const std::string& name, const std::string& config = "{}") {
    NewRun r;
    r.kind = kind;
    r.name = name;
    r.config_json = config;
    return store->create_run(r);
  }
};

TEST_F(StoreTest, CreateRecordsProvenanceAndFinishEndsTheRun) {
  NewRun r;
  r.kind = RunKind::identification;
  r.name = "ident-a";
  r.config_json = R"({"solver":{"max_iterations":50}})";
  r.seed = 42;
  r.notes = "first try";
  const std::string id = store->create_run(r);
  EXPECT_EQ(id.size(), 8u);
  auto info = store->find_run(id).value();
  EXPECT_EQ(info.status, RunStatus::running);
  EXPECT_EQ(info.kind, RunKind::identification);
  EXPECT_EQ(info.seed, 42);
  EXPECT_EQ(info.software_version, software_version());
  EXPECT_EQ(info.git_commit, git_commit());
  EXPECT_FALSE(info.host.empty());
  EXPECT_EQ(info.pid, getpid());
  EXPECT_TRUE(info.ended_at.empty());
  EXPECT_EQ(info.config_json, r.config_json);
  store->finish_run(id, RunStatus::failed, "did not converge");
  info = store->find_run(id).value();
  EXPECT_EQ(info.status, RunStatus::failed);
  EXPECT_EQ(info.status_reason, "did not converge");
  EXPECT_FALSE(info.ended_at.empty());
}

TEST_F(StoreTest, InvalidConfigJsonIsRefused) {
  EXPECT_THROW(make_run(RunKind::simulation, "bad", "{not json"), InputError);
}

TEST_F(StoreTest, PrefixLookupFindsUniqueAndRefusesAmbiguous) {
  std::vector<std::string> ids;
  for (int i = 0; i < 40; ++i) ids.push_back(make_run(RunKind::simulation, "s" + std::to_string(i)));
  const std::string& id = ids.front();
  EXPECT_EQ(store->find_run(id.substr(0, 7))->id, id);
  std::string upper = id;
  for (auto& c : upper) c = static_cast<char>(std::toupper(c));
  EXPECT_EQ(store->find_run(upper)->id, id);
  EXPECT_FALSE(store->find_run("zzzzzzzzz").has_value());
  EXPECT_FALSE(store->find_run("!").has_value());
  // 40 ids over 32 first characters: at least two share one.
  std::map<char, int> first;
  for (const auto& i : ids) ++first[i[0]];
  auto shared = std::find_if(first.begin(), first.end(), [](auto& kv) { return kv.second > 1; });
  ASSERT_NE(shared, first.end());
  EXPECT_THROW(store->find_run(std::string(1, shared->first)), InputError);
}

TEST_F(StoreTest, ListFiltersAndPutsNewestFirst) {
  const auto a = make_run(RunKind::experiment, "bench-a");
  const auto b = make_run(RunKind::simulation, "sim-b");
  const auto c = make_run(RunKind::simulation, "sim-c");
  store->finish_run(b, RunStatus::finished);
  auto all = store->list_runs({});
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0].id, c);
  EXPECT_EQ(all[2].id, a);
  RunFilter sims;
  sims.kind = RunKind::simulation;
  EXPECT_EQ(store->list_runs(sims).size(), 2u);
  sims.status = RunStatus::finished;
  ASSERT_EQ(store->list_runs(sims).size(), 1u);
  EXPECT_EQ(store->list_runs(sims)[0].id, b);
  RunFilter named;
  named.name_contains = "bench";
  ASSERT_EQ(store->list_runs(named).size(), 1u);
  named.name_contains = "";
  named.limit = 2;
  EXPECT_EQ(store->list_runs(named).size(), 2u);
}

TEST_F(StoreTest, ParametersMetricsArtifactsTagsReadBack) {
  const auto id = make_run(RunKind::identification, "ident");
  store->add_parameters(id,
                        {{"mass_kg", 1.25, 0.1, 10.0, 0.02, false, "kg"}, {"supply_pa", 6e5, {}, {}, {}, true, "Pa"}});
  store->add_parameters(id, {{"mass_kg", 1.5, 0.1, 10.0, 0.01, false, "kg"}});  // replaces, keeps order
  store->add_metrics(id, {{"cycloid", "rmse_n", 1.5}, {"", "cost", std::numeric_limits<double>::quiet_NaN()}});
  store->add_artifact(id, {"summary.txt", "text/plain", std::string("line\0binary", 11)});
  store->set_tag(id, "operator", "ada");
  store->set_tag(id, "operator", "grace");
  const auto params = store->parameters(id);
  ASSERT_EQ(params.size(), 2u);
  EXPECT_EQ(params[0].name, "mass_kg");
  EXPECT_DOUBLE_EQ(params[0].value, 1.5);
  EXPECT_DOUBLE_EQ(params[0].std_error.value(), 0.01);
  EXPECT_TRUE(params[1].fixed);
  EXPECT_FALSE(params[1].lower.has_value());
  const auto metrics = store->metrics(id);
  ASSERT_EQ(metrics.size(), 2u);
  EXPECT_EQ(metrics[0].scenario, "cycloid");
  EXPECT_TRUE(std::isnan(metrics[1].value));  // NaN survives as NULL
  EXPECT_EQ(store->artifact(id, "summary.txt")->content.size(), 11u);
  EXPECT_FALSE(store->artifact(id, "missing").has_value());
  ASSERT_EQ(store->tags(id).size(), 1u);
  EXPECT_EQ(store->tags(id)[0].second, "grace");
}

TEST_F(StoreTest, SamplesKeepColumnOrderMetadataAndExtras) {
  const auto id = make_run(RunKind::simulation, "sim");
  RigLog log = rig_log_from_string(testing_support::good_log_text(), "ok.csv");
  store->add_samples(id, log);
  const RigLog back = store->samples(id);
  EXPECT_EQ(back.columns, log.columns);
  EXPECT_EQ(back.metadata, log.metadata);
  EXPECT_EQ(back.data, log.data);
  EXPECT_EQ(store->sample_count(id), 3);
  EXPECT_THROW(store->add_samples(id, log), InputError);  // one sample set per run
}

TEST_F(StoreTest, ImportExportReproducesTheFile) {
  const std::string in = dir.file("log.csv"), out = dir.file("out.csv");
  RigLog log;
  log.set_meta("rig", "reference-sim");
  log.set_meta("sample_period_s", "0.001");
  log.set_meta("custom_key", "kept");
  for (const char* n : {"x", "t", "u1", "u2", "p1", "p2", "f", "x_true"}) log.add_column(n);
  for (int k = 0; k < 500; ++k) {
    const double t = k * 1e-3;
    const double row[] = {
        0.01 + 1e-9 * k,  t,      std::sin(t) / 3, -std::sin(t + 1e-3) / 7, 3e5 + k / 3.0, 2e5 + k / 7.0,
        50 + std::exp(t), 0.1 / 3};
    for (int c = 0; c < 8; ++c) log.data[c].push_back(row[c]);
  }
  write_rig_log(log, in);
  const std::string id = import_rig_log_file(*store, in);
  const auto info = store->find_run(id).value();
  EXPECT_EQ(info.kind, RunKind::experiment);
  EXPECT_EQ(info.status, RunStatus::finished);
  EXPECT_EQ(info.name, "log");
  export_run(*store, id, out);
  EXPECT_EQ(testing_support::file_bytes(out), testing_support::file_bytes(in));
}

TEST_F(StoreTest, LineageChainsBackAndDeleteRefusesWhileChildrenExist) {
  const auto exp1 = make_run(RunKind::experiment, "est");
  const auto exp2 = make_run(RunKind::experiment, "val");
  const auto ident = make_run(RunKind::identification, "ident");
  const auto tune = make_run(RunKind::tuning, "tune");
  store->add_lineage(ident, {{exp1, "estimation"}, {exp2, "validation"}});
  store->add_lineage(tune, {{ident, "plant"}});
  EXPECT_THROW(store->add_lineage(tune, {{tune, "self"}}), InputError);
  EXPECT_THROW(store->add_lineage(tune, {{"zzzzzzzz", "plant"}}), InputError);
  const auto chain = lineage(*store, tune);
  ASSERT_EQ(chain.size(), 4u);
  EXPECT_EQ(chain[0].run.id, tune);
  EXPECT_EQ(chain[1].run.id, ident);
  EXPECT_EQ(chain[1].role, "plant");
  EXPECT_EQ(chain[2].depth, 2);
  EXPECT_EQ(store->children(exp1), std::vector<std::string>{ident});

  store->finish_run(ident, RunStatus::finished);
  store->finish_run(exp1, RunStatus::finished);
  EXPECT_THROW(store->delete_run(ident, false), InputError);
  EXPECT_TRUE(store->find_run(ident).has_value());
  store->delete_run(tune, true);  // running: needs force
  store->delete_run(ident, false);
  EXPECT_FALSE(store->find_run(ident).has_value());
  EXPECT_TRUE(store->children(exp1).empty());
  store->delete_run(exp1, false);
}

TEST_F(StoreTest, CompareShowsEveryKeyAndMarksDifferences) {
  const auto a = make_run(RunKind::simulation, "a", R"({"controller":{"kind":"pi","kp":0.002}})");
  const auto b = make_run(RunKind::tuning, "b", R"({"controller":{"kind":"pi","kp":0.003},"budget":100})");
  store->add_metrics(a, {{"cycloid", "rmse_n", 2.0}});
  store->add_metrics(b, {{"cycloid", "rmse_n", 2.0}, {"sine-low", "rmse_n", 3.0}});
  store->add_parameters(b, {{"kp", 0.003, {}, {}, {}, false, ""}});
  const auto cmp = compare_runs(*store, {a, b});
  auto row = [&](const std::string& section, const std::string& key) {
    for (const auto& r : cmp.rows)
      if (r.section == section && r.key == key) return r;
    ADD_FAILURE() << "no row " << section << " " << key;
    return ComparisonRow{};
  };
  EXPECT_FALSE(row("config", "controller.kind").differs);
  EXPECT_TRUE(row("config", "controller.kp").differs);
  EXPECT_EQ(row("config", "controller.kp").values[0].value(), "0.002");
  EXPECT_FALSE(row("config", "budget").values[0].has_value());
  EXPECT_FALSE(row("metric", "cycloid/rmse_n").differs);
  EXPECT_TRUE(row("metric", "sine-low/rmse_n").differs);
  EXPECT_TRUE(row("run", "kind").differs);
  EXPECT_EQ(row("parameter", "kp").values[1].value(), "0.003");
  EXPECT_THROW(compare_runs(*store, {a, "zzzzzzzz"}), InputError);
}

TEST_F(StoreTest, ClosingWithARunningRunMarksItAborted) {
  const auto id = make_run(RunKind::deployment, "deploy");
  store.reset();
  store = Store::open(path);
  const auto info = store->find_run(id).value();
  EXPECT_EQ(info.status, RunStatus::aborted);
  EXPECT_NE(info.status_reason.find("without finishing"), std::string::npos);
}

}  // namespace
}  // namespace pneuforce::db
