// The identification record: what identify stores is what tuning and reports read back.
#include <cmath>

#include <gtest/gtest.h>

#include "../rig/deploy_test_util.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/workflow/artifacts.hpp"
#include "pneuforce/workflow/identification.hpp"

namespace pneuforce::workflow {
namespace {

IdentificationRecord sample_record() {
  IdentificationRecord rec;
  rec.run_id = "id000001";
  rec.ok = false;
  rec.failure = "coulomb_n undetermined";
  rec.parameters = {{"coulomb_n", "N", 20.0, 14.0, 1.1, 11.8, 16.2, 0.0, 100.0, false, false, true},
                    {"supply_pa", "Pa", 6e5, 6e5, 0.0, std::nan(""), std::nan(""), 1e5, 1e6, true, false, false}};
  rec.fits = {{"chirp", "estimation", true, {{"f", 97.0, 0.8, 0.5}, {"p1", 98.4, 410.0, 200.0}}},
              {"steps", "validation", false, {{"f", 95.2, std::nan(""), 0.5}}}};
  rec.stages = {
      {"mechanics", "Function tolerance reached.", 12, 5e4, 812.5, 2.5, true, "equation error", "converged"},
      {"joint", "statistical stop", 3, 900.0, 812.0, 1.5, true, "output error, first 1/16 of each log", "converged"}};
  rec.residuals = {{"f", 0.02, 1.1, 4.2, 0.001}};
  rec.undetermined = {"coulomb_n"};
  rec.residual_variance = 1.3;
  rec.residual_correlation_samples = 4.5;
  rec.total_time_s = 9.25;
  rec.covariance_names = {"coulomb_n"};
  rec.covariance = Eigen::MatrixXd::Constant(1, 1, 1.21);
  rec.logs = {{"chirp", "ex000001", "estimation", {0.0, 0.001}, {{"f", "N", {1.0, 2.0}, {1.1, 2.1}}}}};
  return rec;
}

TEST(IdentificationRecord, RoundTripsThroughJson) {
  const IdentificationRecord a = sample_record();
  const IdentificationRecord b = parse_identification(to_json(a), "test");
  EXPECT_EQ(b.run_id, a.run_id);
  EXPECT_EQ(b.ok, a.ok);
  EXPECT_EQ(b.failure, a.failure);
  ASSERT_EQ(b.parameters.size(), 2u);
  EXPECT_EQ(b.parameters[0].name, "coulomb_n");
  EXPECT_EQ(b.parameters[0].ci_high, 16.2);
  EXPECT_TRUE(b.parameters[0].undetermined);
  EXPECT_TRUE(std::isnan(b.parameters[1].ci_low));  // stored as null
  EXPECT_TRUE(b.parameters[1].fixed);
  ASSERT_EQ(b.fits.size(), 2u);
  EXPECT_EQ(b.fits[1].role, "validation");
  EXPECT_FALSE(b.fits[1].simulated_ok);
  ASSERT_EQ(b.fits[0].channels.size(), 2u);
  EXPECT_TRUE(std::isnan(b.fits[1].channels[0].rms));
  ASSERT_EQ(b.stages.size(), 2u);
  EXPECT_EQ(b.stages[0].iterations, 12);
  EXPECT_EQ(b.stages[1].method, "output error, first 1/16 of each log");  // the joint stage's passes apart
  EXPECT_EQ(b.stages[1].status, "converged");
  EXPECT_EQ(b.residuals[0].max_abs, 4.2);
  EXPECT_EQ(b.undetermined, a.undetermined);
  EXPECT_EQ(b.residual_correlation_samples, 4.5);
  EXPECT_EQ(b.covariance_names, a.covariance_names);
  EXPECT_EQ(b.covariance(0, 0), 1.21);
  EXPECT_FALSE(b.covariance_is_correlation);
  ASSERT_EQ(b.logs.size(), 1u);
  EXPECT_EQ(b.logs[0].run_id, "ex000001");
  EXPECT_EQ(b.logs[0].channels[0].simulated[1], 2.1);
}

TEST(IdentificationRecord, StoredAndLoadedUnderItsArtifactName) {
  rig::testing::TempDir dir;
  auto store = db::Store::open(dir.path("runs.db"));
  const std::string id = store->create_run({db::RunKind::identification, "ident", "{}", std::nullopt, ""});
  EXPECT_FALSE(load_identification(*store, id));
  store->add_artifact(id, {artifact::kIdentification, artifact::kJson, to_json(sample_record())});
  const auto loaded = load_identification(*store, id);
  ASSERT_TRUE(loaded);
  EXPECT_EQ(loaded->parameters[0].estimate, 14.0);
}

TEST(IdentificationRecord, ABrokenDocumentIsAnInputErrorNamingItsSource) {
  try {
    parse_identification("{not json", "run x identification.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("run x identification.json: ", 0), 0u) << e.what();
  }
  // A matrix that is not square over its names is no covariance.
  const auto r = parse_identification(R"({"covariance": {"names": ["a", "b"], "matrix": [[1.0]]}})", "t");
  EXPECT_TRUE(r.covariance_names.empty());
}

}  // namespace
}  // namespace pneuforce::workflow
