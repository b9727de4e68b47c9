// pneuforce deploy through workflow/, against a real run database: what a deployment run
// holds, where its controller and model come from, what is refused before the valves move.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/workflow/deploy.hpp"
#include "../rig/deploy_test_util.hpp"

namespace pneuforce::workflow {
namespace {

using rig::DeploySummary;
using rig::testing::TempDir;

class Deploy : public ::testing::Test {
 protected:
  void SetUp() override { store_ = db::Store::open(dir_.path("runs.db")); }
  DeployRequest fast(const std::string& controller, const std::string& scenario) {
    DeployRequest o;
    o.controller = controller;
    o.scenarios = {scenario};
    o.rig.pace = rig::Pace::fast;
    o.rig.realtime_scheduling = false;
    return o;
  }
  std::optional<double> metric(const std::string& id, const std::string& key) {
    for (const auto& m : store_->metrics(id))
      if (m.key == key) return m.value;
    return std::nullopt;
  }
  TempDir dir_;
  std::unique_ptr<db::Store> store_;
};

TEST_F(Deploy, BuiltinControllerOnTheSimulatedRigIsRecordedWhole) {
  const auto out = deploy(fast("pi", "sine-high"), *store_, nullptr);
  ASSERT_EQ(out.size(), 1u);
  const DeploySummary& d = out[0];
  ASSERT_EQ(d.status, db::RunStatus::finished) << d.failure;
  const auto run = store_->find_run(d.run_id);
  ASSERT_TRUE(run);
  EXPECT_EQ(run->kind, db::RunKind::deployment);
  EXPECT_EQ(run->status, db::RunStatus::finished);
  const db::RigLog log = store_->samples(d.run_id);
  EXPECT_EQ(log.rows(), 6000u);  // 5 s and two 0.5 s ramps at 1 kHz
  EXPECT_EQ(d.samples_committed, 6000u);
  for (const char* c : {"t", "u1", "u2", "p1", "p2", "x", "f", "f_ref", "phase", "f_filt", "idf", "lambda_2"})
    EXPECT_TRUE(log.column_index(c)) << c;
  EXPECT_NEAR(*metric(d.run_id, "rmse_n"), d.loop.metrics.rmse_n, 1e-12);
  EXPECT_TRUE(metric(d.run_id, "predicted_rmse_n"));
  EXPECT_TRUE(metric(d.run_id, "gap_rmse_n"));
  EXPECT_TRUE(metric(d.run_id, "compute_p99_us"));
  EXPECT_DOUBLE_EQ(*metric(d.run_id, "periods"), 6000.0);
  ASSERT_TRUE(store_->artifact(d.run_id, "timing.json"));
  ASSERT_TRUE(store_->artifact(d.run_id, "controller.toml"));
  EXPECT_TRUE(store_->parents(d.run_id).empty());  // a built-in has no tuning run
  // Same controller, same nominal model: the gap is small.
  EXPECT_LT(std::abs(d.loop.metrics.rmse_n - d.gap.front().predicted), 0.2 * d.gap.front().predicted);
  EXPECT_NE(d.FullReport().find("Sim-to-real gap"), std::string::npos);
  EXPECT_NE(d.BriefReport().find("finished"), std::string::npos);
}

TEST_F(Deploy, ControllerFromATuningRunGetsLineageAndItsModel) {
  db::NewRun ident{db::RunKind::identification, "ident", "{}", std::nullopt, ""};
  const std::string ident_id = store_->create_run(ident);
  plant::Params identified = plant::simulated_rig_params();
  identified[plant::ParamId::coulomb_n] = 30.0;  // a model that differs from the rig
  store_->add_artifact(ident_id, {"plant.toml", "application/toml", plant::params_to_toml(identified)});
  store_->finish_run(ident_id, db::RunStatus::finished);
  const std::string tune_id = store_->create_run({db::RunKind::tuning, "tune", "{}", std::nullopt, ""});
  store_->add_artifact(tune_id, {"controller.toml", "application/toml",
                                 controller::controller_config_to_toml(controller::builtin_controller_config("smfc"))});
  store_->add_lineage(tune_id, {{ident_id, "plant"}});
  store_->finish_run(tune_id, db::RunStatus::finished);

  const auto out = deploy(fast(tune_id, "cycloid"), *store_, nullptr);
  ASSERT_EQ(out.size(), 1u);
  const DeploySummary& d = out[0];
  ASSERT_EQ(d.status, db::RunStatus::finished) << d.failure;
  EXPECT_EQ(d.controller_kind, "smfc");
  EXPECT_EQ(d.tuning_run_id, tune_id);
  EXPECT_EQ(d.plant_source, "run " + ident_id + " plant.toml");
  const auto parents = store_->parents(d.run_id);
  ASSERT_EQ(parents.size(), 1u);
  EXPECT_EQ(parents[0].parent_id, tune_id);
  EXPECT_EQ(parents[0].role, "controller");
  ASSERT_EQ(d.gap.size(), sim::Metrics::keys().size());
  EXPECT_NEAR(*metric(d.run_id, "gap_rmse_n"), d.gap[0].achieved - d.gap[0].predicted, 1e-12);
}

TEST_F(Deploy, ReferenceBeyondTheForceLimitIsRefusedBeforeAnyRun) {
  const std::string rig = dir_.write("tight.toml", "name = \"tight\"\n[limits]\nforce_max_n = 200.0\n");
  DeployRequest o = fast("pi", "sine-low");  // reaches 250 N
  o.rig.rig_config = rig;
  try {
    deploy(o, *store_, nullptr);
    FAIL() << "expected a refusal";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("refused before the valves move"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sine-low"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(store_->list_runs({}).empty());
}

TEST_F(Deploy, ARunTheModelPredictsOverALimitIsRefusedUnlessAskedFor) {
  // The reference (max 250 N) fits inside 256 - 5 N, but PI overshoots it to ~258.6 N.
  const std::string rig =
      dir_.write("close.toml", "name = \"close\"\n[limits]\nforce_max_n = 256.0\nreference_margin_n = 5.0\n");
  DeployRequest o = fast("pi", "sine-low");
  o.rig.rig_config = rig;
  try {
    deploy(o, *store_, nullptr);
    FAIL() << "expected a refusal";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the model (the simulated rig's nominal parameters) predicts f = "),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("limits.force_max_n = 256"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(store_->list_runs({}).empty());
  // Forced through, the supervisor stops it on the rig.
  o.rig.skip_prediction_check = true;
  const auto out = deploy(o, *store_, nullptr);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].status, db::RunStatus::aborted);
  EXPECT_EQ(out[0].failure.rfind("force-high", 0), 0u) << out[0].failure;
  EXPECT_EQ(out[0].end, rig::DeployEnd::tripped);
  EXPECT_EQ(store_->find_run(out[0].run_id)->status, db::RunStatus::aborted);
}

TEST_F(Deploy, ControllerPeriodThatIsNotTheRigsIsRefused) {
  const std::string rig = dir_.write("slow.toml", "name = \"slow\"\nperiod_s = 0.002\n");
  DeployRequest o = fast("pi", "cycloid");
  o.rig.rig_config = rig;
  EXPECT_THROW(
      {
        try {
          deploy(o, *store_, nullptr);
        } catch (const InputError& e) {
          EXPECT_NE(std::string(e.what()).find("period"), std::string::npos) << e.what();
          throw;
        }
      },
      InputError);
  EXPECT_TRUE(store_->list_runs({}).empty());
}

TEST_F(Deploy, ComediWithoutACardRefusesAtConfigureNamingTheDevice) {
  const std::string rig = dir_.write("card.toml", rig::testing::kComediRigToml);
  DeployRequest o = fast("pi", "cycloid");
  o.rig.rig = rig::RigBackendKind::comedi;
  o.rig.rig_config = rig;
  try {
    deploy(o, *store_, nullptr);
    FAIL() << "expected a refusal";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/comedi-pneuforce-test"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(store_->list_runs({}).empty());
}

TEST_F(Deploy, DryRunRecordsTheSensorsWithTheValvesSafe) {
  const std::string rig = dir_.write("safe.toml", "name = \"safe\"\n[valves]\nu1_safe = -0.01\nu2_safe = 0.01\n");
  DeployRequest o = fast("pi", "sine-high");
  o.rig.rig_config = rig;
  o.rig.dry_run = true;
  const auto out = deploy(o, *store_, nullptr);
  ASSERT_EQ(out[0].status, db::RunStatus::finished) << out[0].failure;
  const db::RigLog log = store_->samples(out[0].run_id);
  ASSERT_EQ(log.rows(), 6000u);
  for (std::size_t i = 0; i < log.rows(); ++i) {
    ASSERT_EQ(log.column("u1")[i], -0.01);
    ASSERT_EQ(log.column("u2")[i], 0.01);
  }
  EXPECT_FALSE(metric(out[0].run_id, "rmse_n"));  // no tracking without a controller
  ASSERT_TRUE(store_->artifact(out[0].run_id, "rig.toml"));
}

TEST_F(Deploy, OptionsValidateThemselves) {
  DeployRequest o;
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("--controller"), std::string::npos);
  o.controller = "pi";
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("--scenario"), std::string::npos);
  o.scenarios = {"cycloid"};
  EXPECT_TRUE(o.IsValid(&why)) << why;
  o.rig.rig = rig::RigBackendKind::comedi;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("--rig-config"), std::string::npos);
  o.rig.rig = rig::RigBackendKind::sim;
  EXPECT_THROW(deploy(fast("no-such-run", "cycloid"), *store_, nullptr), InputError);
  EXPECT_THROW(deploy(fast("pi", "no-such-scenario"), *store_, nullptr), InputError);
}

}  // namespace
}  // namespace pneuforce::workflow
