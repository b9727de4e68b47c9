// The chain's contracts through a real run database: the run scope, the lineage roles, where a
// plant and a controller come from, the uncertainty of an identification, the scenario list.
#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

#include "../rig/deploy_test_util.hpp"
#include "pneuforce/controller/config.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/sim/scenario.hpp"
#include "pneuforce/workflow/artifacts.hpp"
#include "pneuforce/workflow/identification.hpp"
#include "pneuforce/workflow/lineage.hpp"
#include "pneuforce/workflow/run_scope.hpp"
#include "pneuforce/workflow/sources.hpp"
#include "pneuforce/workflow/termination.hpp"

namespace pneuforce::workflow {
namespace {

class Contracts : public ::testing::Test {
 protected:
  void SetUp() override { store_ = db::Store::open(dir_.path("runs.db")); }
  std::string finished_run(db::RunKind kind) {
    const std::string id = store_->create_run({kind, "test", "{}", std::nullopt, ""});
    store_->finish_run(id, db::RunStatus::finished);
    return id;
  }
  rig::testing::TempDir dir_;
  std::unique_ptr<db::Store> store_;
};

TEST_F(Contracts, RunScopeFinishesOrFailsWithTheExceptionsMessage) {
  std::string ok_id, failed_id, dropped_id;
  {
    RunScope scope(*store_, {db::RunKind::simulation, "ok", "{}", std::nullopt, ""});
    ok_id = scope.id();
    EXPECT_EQ(store_->find_run(ok_id)->status, db::RunStatus::running);
    EXPECT_EQ(scope.guard([] { return 42; }), 42);
    scope.finish(db::RunStatus::finished, "");
  }
  try {
    RunScope scope(*store_, {db::RunKind::simulation, "bad", "{}", std::nullopt, ""});
    failed_id = scope.id();
    scope.guard([] { throw InputError("cfg.toml:3:1: key 'x': expected a number"); });
    FAIL() << "guard swallowed the exception";
  } catch (const InputError&) {
  }
  try {
    RunScope scope(*store_, {db::RunKind::simulation, "dropped", "{}", std::nullopt, ""});
    dropped_id = scope.id();
    throw std::runtime_error("not through guard");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(store_->find_run(ok_id)->status, db::RunStatus::finished);
  const auto failed = store_->find_run(failed_id);
  EXPECT_EQ(failed->status, db::RunStatus::failed);
  EXPECT_EQ(failed->status_reason, "cfg.toml:3:1: key 'x': expected a number");
  const auto dropped = store_->find_run(dropped_id);
  EXPECT_EQ(dropped->status, db::RunStatus::failed);
  EXPECT_EQ(dropped->status_reason, "ended by an error");
}

TEST_F(Contracts, LineageRolesRoundTripAndSelectParents) {
  for (auto r : {LineageRole::estimation, LineageRole::validation, LineageRole::plant, LineageRole::controller})
    EXPECT_EQ(parse_lineage_role(to_string(r)), r);
  EXPECT_FALSE(parse_lineage_role("parent"));
  for (auto t : {Termination::completed, Termination::interrupted}) EXPECT_EQ(parse_termination(to_string(t)), t);
  const std::string a = finished_run(db::RunKind::experiment), b = finished_run(db::RunKind::experiment);
  const std::string child = finished_run(db::RunKind::identification);
  add_parents(*store_, child, {{a, LineageRole::estimation}, {b, LineageRole::validation}});
  EXPECT_EQ(parents_in_role(*store_, child, LineageRole::estimation), std::vector<std::string>{a});
  EXPECT_EQ(parents_in_role(*store_, child, LineageRole::validation), std::vector<std::string>{b});
  EXPECT_TRUE(parents_in_role(*store_, child, LineageRole::plant).empty());
}

TEST_F(Contracts, PlantOfRunReadsTheArtifactTheLegacyNameOrTheRecords) {
  plant::Params p = plant::reference_params();
  p[plant::ParamId::coulomb_n] = 31.5;
  const std::string current = finished_run(db::RunKind::identification);
  store_->add_artifact(current, {artifact::kPlant, artifact::kToml, plant::params_to_toml(p)});
  const std::string legacy = finished_run(db::RunKind::identification);
  store_->add_artifact(legacy, {"params.toml", artifact::kToml, plant::params_to_toml(p)});
  const std::string records = finished_run(db::RunKind::identification);
  store_->add_parameters(records, {{"coulomb_n", 31.5, std::nullopt, std::nullopt, 1.2, false, "N"}});
  for (const auto& id : {current, legacy, records}) {
    const auto source = plant_of_run(*store_, id);
    ASSERT_TRUE(source) << id;
    EXPECT_EQ(source->params[plant::ParamId::coulomb_n], 31.5);
    EXPECT_EQ(source->kind, SourceKind::run);
    EXPECT_EQ(source->run_id, id);
  }
  EXPECT_EQ(plant_of_run(*store_, legacy)->artifact, "params.toml");
  EXPECT_FALSE(plant_of_run(*store_, finished_run(db::RunKind::identification)));
  const std::string wrong = finished_run(db::RunKind::identification);
  store_->add_parameters(wrong, {{"kp", 0.01, std::nullopt, std::nullopt, std::nullopt, false, ""}});
  EXPECT_THROW(plant_of_run(*store_, wrong), InputError);
}

TEST_F(Contracts, ResolversTakeABuiltinAFileOrARun) {
  EXPECT_EQ(resolve_plant("simulated-rig", store_.get(), "--plant").kind, SourceKind::builtin);
  const std::string file = dir_.write("plant.toml", "[plant]\ncoulomb_n = 12.5\n");
  const PlantSource from_file = resolve_plant(file, nullptr, "--plant");
  EXPECT_EQ(from_file.kind, SourceKind::file);
  EXPECT_EQ(from_file.params[plant::ParamId::coulomb_n], 12.5);
  try {
    resolve_plant("nothing-here", store_.get(), "--plant");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("--plant: 'nothing-here' is neither", 0), 0u) << e.what();
  }

  EXPECT_EQ(resolve_controller("smc", nullptr, "--controller").config.kind, controller::ControllerKind::smc);
  const std::string tuning = finished_run(db::RunKind::tuning);
  store_->add_artifact(tuning, {artifact::kController, artifact::kToml,
                                controller::controller_config_to_toml(controller::builtin_controller_config("pi"))});
  const ControllerSource c = resolve_controller(tuning, store_.get(), "--controller");
  EXPECT_EQ(c.kind, SourceKind::run);
  EXPECT_EQ(c.run_id, tuning);
  EXPECT_EQ(c.config.kind, controller::ControllerKind::pi);
  EXPECT_FALSE(controller_of_run(*store_, finished_run(db::RunKind::experiment)));
  EXPECT_THROW(resolve_controller(finished_run(db::RunKind::experiment), store_.get(), "--controller"), InputError);
  EXPECT_THROW(resolve_controller("nonsense", nullptr, "--controller"), InputError);
}

TEST_F(Contracts, TheDeployedControllersModelIsTheIdentificationsPlant) {
  // The identification writes artifact::kPlant; the tuning links to it in the plant role and
  // writes no plant of its own (as older tunings did): the model is still found.
  plant::Params p = plant::simulated_rig_params();
  p[plant::ParamId::coulomb_n] = 27.0;
  const std::string ident = finished_run(db::RunKind::identification);
  store_->add_artifact(ident, {artifact::kPlant, artifact::kToml, plant::params_to_toml(p)});
  const std::string tuning = finished_run(db::RunKind::tuning);
  store_->add_parameters(tuning, {{"kp", 0.01, std::nullopt, std::nullopt, std::nullopt, false, "1/N"}});
  add_parents(*store_, tuning, {{ident, LineageRole::plant}});
  ControllerSource c{controller::builtin_controller_config("pi"), SourceKind::run, "run " + tuning, tuning};
  const PlantSource model = model_of_controller(c, *store_);
  EXPECT_EQ(model.params[plant::ParamId::coulomb_n], 27.0);
  EXPECT_EQ(model.source, "run " + ident + " plant.toml");
  const PlantSource nominal =
      model_of_controller({controller::builtin_controller_config("pi"), SourceKind::builtin, "pi", ""}, *store_);
  EXPECT_EQ(nominal.params[plant::ParamId::coulomb_n], plant::simulated_rig_params()[plant::ParamId::coulomb_n]);
}

TEST_F(Contracts, UncertaintyOfRunIsTheStoredCovarianceElseTheStandardErrors) {
  const std::string id = finished_run(db::RunKind::identification);
  store_->add_parameters(id, {{"coulomb_n", 14.0, 0.0, 100.0, 1.5, false, "N"},
                              {"mass_kg", 0.5, 0.0, 10.0, 0.05, false, "kg"},
                              {"supply_pa", 6e5, std::nullopt, std::nullopt, std::nullopt, true, "Pa"}});
  const tune::PlantUncertainty independent = uncertainty_of_run(*store_, id);
  ASSERT_EQ(independent.ids.size(), 2u);
  EXPECT_DOUBLE_EQ(independent.covariance(0, 0), 1.5 * 1.5);
  EXPECT_DOUBLE_EQ(independent.covariance(0, 1), 0.0);

  IdentificationRecord rec;
  rec.ok = true;
  rec.covariance_names = {"coulomb_n", "mass_kg"};
  rec.covariance.resize(2, 2);
  rec.covariance << 2.25, -0.06, -0.06, 0.0025;
  store_->add_artifact(id, {artifact::kIdentification, artifact::kJson, to_json(rec)});
  const tune::PlantUncertainty full = uncertainty_of_run(*store_, id);
  ASSERT_EQ(full.ids.size(), 2u);
  EXPECT_EQ(full.ids[1], plant::ParamId::mass_kg);
  EXPECT_DOUBLE_EQ(full.covariance(0, 1), -0.06);

  // An older record holding a correlation: scaled by the standard errors.
  const std::string old = finished_run(db::RunKind::identification);
  store_->add_parameters(
      old, {{"coulomb_n", 14.0, 0.0, 100.0, 2.0, false, "N"}, {"mass_kg", 0.5, 0.0, 10.0, 0.1, false, "kg"}});
  store_->add_artifact(
      old, {artifact::kIdentification, artifact::kJson,
            R"({"correlation": {"names": ["coulomb_n", "mass_kg"], "matrix": [[1.0, -0.5], [-0.5, 1.0]]}})"});
  const tune::PlantUncertainty scaled = uncertainty_of_run(*store_, old);
  ASSERT_EQ(scaled.ids.size(), 2u);
  EXPECT_DOUBLE_EQ(scaled.covariance(0, 0), 4.0);
  EXPECT_DOUBLE_EQ(scaled.covariance(0, 1), -0.5 * 2.0 * 0.1);
  EXPECT_TRUE(uncertainty_of_run(*store_, finished_run(db::RunKind::identification)).empty());
}

TEST(ScenarioList, AllNamesAndCommasWithTheOneMessage) {
  EXPECT_EQ(sim::scenarios_by_name({"all"}).size(), 6u);
  const auto two = sim::scenarios_by_name({"cycloid,sine-low-p3"});
  ASSERT_EQ(two.size(), 2u);
  EXPECT_EQ(two[1].name, "sine-low-p3");
  EXPECT_EQ(two[1].payload_kg, 3.0);
  EXPECT_TRUE(sim::scenarios_by_name({}).empty());
  try {
    sim::scenarios_by_name({"cycloid", "sine-nope"});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("unknown scenario 'sine-nope' (expected all, cycloid", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace pneuforce::workflow
