// Each stage as one recorded call: what the run holds when it ends, and that bad input leaves
// either no run or a failed one, never a running one.
#include <gtest/gtest.h>

#include "../rig/deploy_test_util.hpp"
#include "pneuforce/controller/config.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/workflow/artifacts.hpp"
#include "pneuforce/workflow/experiment.hpp"
#include "pneuforce/workflow/identify.hpp"
#include "pneuforce/workflow/lineage.hpp"
#include "pneuforce/workflow/simulate.hpp"
#include "pneuforce/workflow/tune.hpp"

namespace pneuforce::workflow {
namespace {

class Stages : public ::testing::Test {
 protected:
  void SetUp() override { store_ = db::Store::open(dir_.path("runs.db")); }
  rig::testing::TempDir dir_;
  std::unique_ptr<db::Store> store_;
};

TEST_F(Stages, ExperimentRunHoldsItsSamplesAndItsTruth) {
  ExperimentRequest q;
  q.options.design = "multisine";
  q.options.duration_s = 2.0;
  const ExperimentOutcome out = run_experiment(*store_, q, nullptr);
  ASSERT_TRUE(out.result.ok) << out.result.failure;
  const auto run = store_->find_run(out.run_id);
  EXPECT_EQ(run->kind, db::RunKind::experiment);
  EXPECT_EQ(run->status, db::RunStatus::finished);
  EXPECT_EQ(static_cast<std::size_t>(store_->sample_count(out.run_id)), out.result.log.rows());
  EXPECT_EQ(store_->parameters(out.run_id).size(), plant::param_table().size());
  q.rig = "comedi";
  EXPECT_THROW(run_experiment(*store_, q, nullptr), InputError);
  EXPECT_EQ(store_->list_runs({}).size(), 1u);  // refused before a run exists
}

TEST_F(Stages, SimulationRunHoldsMetricsSamplesAndTheController) {
  const std::string controller =
      dir_.write("pi.toml", controller::controller_config_to_toml(controller::builtin_controller_config("pi")));
  SimulateRequest q;
  q.controller = controller;
  q.scenarios = {"cycloid"};
  q.db_path = dir_.path("runs.db");
  const SimulateOutcome out = run_simulation(q, nullptr);
  ASSERT_EQ(out.results.size(), 1u);
  EXPECT_TRUE(out.results[0].second.ok) << out.results[0].second.failure;
  EXPECT_EQ(out.termination, Termination::completed);
  EXPECT_EQ(out.controller_kind, "pi");
  const auto run = store_->find_run(out.run_id);
  ASSERT_TRUE(run);
  EXPECT_EQ(run->status, db::RunStatus::finished);
  EXPECT_GT(store_->sample_count(out.run_id), 0);
  EXPECT_FALSE(store_->metrics(out.run_id).empty());
  EXPECT_TRUE(store_->artifact(out.run_id, artifact::kController));

  q.scenarios = {"no-such-scenario"};
  try {
    run_simulation(q, nullptr);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--scenario: unknown scenario 'no-such-scenario'", 0), 0u) << e.what();
  }
  q.controller.clear();
  EXPECT_THROW(run_simulation(q, nullptr), InputError);  // neither open nor closed loop
  for (const auto& r : store_->list_runs({})) EXPECT_NE(r.status, db::RunStatus::running);
}

TEST_F(Stages, TuningRunHoldsTheControllerThePlantAndItsLineage) {
  plant::Params p = plant::simulated_rig_params();
  const std::string ident = store_->create_run({db::RunKind::identification, "ident", "{}", std::nullopt, ""});
  store_->add_artifact(ident, {artifact::kPlant, artifact::kToml, plant::params_to_toml(p)});
  store_->finish_run(ident, db::RunStatus::finished);
  TuneRequest q;
  q.plant = ident;
  q.options.start = controller::builtin_controller_config("pi");
  q.options.objective.scenarios = sim::scenarios_by_name({"cycloid"});
  q.options.global_algorithm = "none";
  q.options.budget = 6;
  q.out_prefix = dir_.path("tuned");
  const TuneOutcome out = run_tuning(*store_, q, nullptr);
  EXPECT_EQ(out.termination, Termination::completed);
  EXPECT_EQ(out.plant.run_id, ident);
  EXPECT_EQ(store_->find_run(out.run_id)->status, db::RunStatus::finished);
  for (const char* a : {artifact::kController, artifact::kStartController, artifact::kPlant, artifact::kTuneHistory})
    EXPECT_TRUE(store_->artifact(out.run_id, a)) << a;
  EXPECT_EQ(parents_in_role(*store_, out.run_id, LineageRole::plant), std::vector<std::string>{ident});
  ASSERT_EQ(out.written.size(), 1u);  // PI has no fuzzy systems: the TOML alone
  EXPECT_EQ(controller::load_controller_config(out.written[0]).kind, controller::ControllerKind::pi);
  q.plant = "no-such-plant";
  EXPECT_THROW(run_tuning(*store_, q, nullptr), InputError);
}

TEST_F(Stages, ARefusedLogIsAFailedIdentificationRunWithTheReason) {
  const std::string sim_run = store_->create_run({db::RunKind::simulation, "sim", "{}", std::nullopt, ""});
  store_->finish_run(sim_run, db::RunStatus::finished);
  IdentifyRequest q;
  q.estimation = {sim_run};
  try {
    run_identification(*store_, q, nullptr);
    FAIL() << "a simulation run was taken as an experiment";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("expected an experiment"), std::string::npos) << e.what();
  }
  const auto runs = store_->list_runs({db::RunKind::identification, std::nullopt, "", 10});
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0].status, db::RunStatus::failed);
  EXPECT_NE(runs[0].status_reason.find("expected an experiment"), std::string::npos) << runs[0].status_reason;
}

}  // namespace
}  // namespace pneuforce::workflow
