// Logs as the fit sees them, the experiment designs, and the refusals of bad data.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "../../identify/src/internal.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/identify/experiment.hpp"
#include "pneuforce/identify/identify.hpp"
#include "pneuforce/identify/study.hpp"
#include "pneuforce/plant/simulated_rig.hpp"

namespace pneuforce::identify {
namespace {

using plant::ParamId;

db::RigLog short_log(const std::string& design, double duration_s = 3.0) {
  ExperimentOptions o;
  o.design = design;
  o.duration_s = duration_s;
  o.seed = 5;
  ExperimentResult r = run_experiment(o);
  EXPECT_TRUE(r.ok) << r.failure;
  return r.log;
}

TEST(NoiseEstimate, RecoversWhiteNoiseOnASmoothSignal) {
  plant::NormalSource rng(3);
  std::vector<double> y(20000);
  for (std::size_t k = 0; k < y.size(); ++k) y[k] = 100.0 * std::sin(2e-3 * k) + 0.5 * rng.normal();
  EXPECT_NEAR(detail::estimate_noise_sigma(y), 0.5, 0.03);
  // A flat quantized channel still gets a weight: the quantization step over sqrt(12).
  std::vector<double> flat(1000, 1.0);
  flat[500] = 1.25;
  EXPECT_NEAR(detail::estimate_noise_sigma(flat), 0.25 / std::sqrt(12.0), 1e-12);
}

TEST(SavitzkyGolay, IsExactOnAQuadratic) {
  std::vector<double> y(200);
  const double dt = 1e-3;
  for (std::size_t k = 0; k < y.size(); ++k) {
    const double t = k * dt;
    y[k] = 0.01 + 0.2 * t - 3.0 * t * t;
  }
  std::vector<double> v, d1, d2;
  detail::savitzky_golay(y, dt, 10, &v, &d1, &d2);
  for (std::size_t k : {0u, 5u, 100u, 199u}) {
    const double t = k * dt;
    EXPECT_NEAR(v[k], y[k], 1e-12);
    EXPECT_NEAR(d1[k], 0.2 - 6.0 * t, 1e-9);
    EXPECT_NEAR(d2[k], -6.0, 1e-6);
  }
}

TEST(Experiment, ContactDesignsStayInContactAndInsideTheStroke) {
  for (const std::string design : {"chirp", "multisine", "random-steps"}) {
    const db::RigLog log = short_log(design, 8.0);
    const auto& f = log.column("f_true");
    const auto& x = log.column("x_true");
    double f_min = 1e9, x_max = 0.0;
    for (std::size_t k = 200; k < log.rows(); ++k) f_min = std::min(f_min, f[k]), x_max = std::max(x_max, x[k]);
    EXPECT_GT(f_min, 5.0) << design;
    EXPECT_LT(x_max, 0.1) << design;
    EXPECT_EQ(log.meta("design"), design);
    EXPECT_TRUE(log.meta("payload_kg").has_value());
    EXPECT_TRUE(log.meta("sample_period_s").has_value());
  }
}

TEST(Experiment, FreeMotionMovesOutOfContact) {
  const db::RigLog log = short_log("free-motion", 6.0);
  const auto& f = log.column("f_true");
  const auto& x = log.column("x_true");
  const auto& v = log.column("v_true");
  double v_max = 0.0;
  for (std::size_t k = 600; k < log.rows(); ++k) {
    EXPECT_EQ(f[k], 0.0) << "t = " << k * 1e-3;
    EXPECT_GT(x[k], 0.002);
    v_max = std::max(v_max, std::abs(v[k]));
  }
  EXPECT_GT(v_max, 0.01) << "the piston must actually move";
}

TEST(Experiment, RefusesUnknownDesignsAndBadOptions) {
  ExperimentOptions o;
  o.design = "sawtooth";
  std::string why;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("sawtooth"), std::string::npos);
  EXPECT_THROW(run_experiment(o), InputError);
  o = ExperimentOptions{};
  o.duration_s = 0.1;
  EXPECT_FALSE(o.IsValid(&why));
}

std::string identify_error(const db::RigLog& log) {
  try {
    identify({log}, {}, IdentifyOptions{});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(IdentifyRefuses, ALogFromAnotherGeometry) {
  db::RigLog log = short_log("multisine");
  log.set_meta("source", "other-rig.csv");
  log.set_meta("bore_m", "0.05");
  const std::string e = identify_error(log);
  EXPECT_NE(e.find("other-rig.csv"), std::string::npos) << e;
  EXPECT_NE(e.find("bore_m"), std::string::npos) << e;
}

TEST(IdentifyRefuses, ALogWithoutItsPayload) {
  db::RigLog log = short_log("multisine");
  log.metadata.erase(
      std::remove_if(log.metadata.begin(), log.metadata.end(), [](const auto& kv) { return kv.first == "payload_kg"; }),
      log.metadata.end());
  EXPECT_NE(identify_error(log).find("payload_kg"), std::string::npos);
}

TEST(IdentifyRefuses, TooLittleExcitation) {
  db::RigLog log = short_log("multisine");
  // A rig left alone: constant commands, channels that only carry noise.
  plant::NormalSource rng(9);
  for (const char* c : {"u1", "u2"})
    for (double& v : log.data[*log.column_index(c)]) v = 0.0;
  for (double& v : log.data[*log.column_index("f")]) v = 50.0 + 0.5 * rng.normal();
  for (double& v : log.data[*log.column_index("x")]) v = 0.045 + 5e-6 * rng.normal();
  for (const char* c : {"p1", "p2"})
    for (double& v : log.data[*log.column_index(c)]) v = 3e5 + 300 * rng.normal();
  EXPECT_NE(identify_error(log).find("too little excitation"), std::string::npos) << identify_error(log);
}

TEST(IdentifyReports, WhatTheDataCannotDetermine) {
  // Out of contact the force sensor reads nothing: stiffness and contact point are not in the
  // data. The first second (leaving the contact point) is cut off.
  db::RigLog log = short_log("free-motion", 4.0);
  for (auto& column : log.data) column.erase(column.begin(), column.begin() + 1000);
  IdentifyOptions o;
  for (auto& c : o.parameters) c.free = false;
  for (ParamId id : {ParamId::stiffness_npm, ParamId::contact_m, ParamId::mass_kg, ParamId::viscous_nspm})
    o.parameters[static_cast<int>(id)].free = true;
  o.stages = {Stage::mechanics};
  const IdentifyResult r = identify({log}, {}, o);
  EXPECT_FALSE(r.summary.ok);
  EXPECT_NE(r.summary.message.find("stiffness_npm"), std::string::npos) << r.summary.message;
  EXPECT_NE(r.summary.message.find("contact_m"), std::string::npos) << r.summary.message;
  int undetermined = 0;
  for (const auto& e : r.estimates) undetermined += e.undetermined ? 1 : 0;
  EXPECT_EQ(undetermined, 2);
  EXPECT_NE(r.summary.FullReport().find("rank-deficient"), std::string::npos);
}

}  // namespace
}  // namespace pneuforce::identify

namespace pneuforce::identify {
namespace {
TEST(GaussianFilter, DerivativesAreThoseOfTheFilteredSignal) {
  // On a sine the filter is a gain exp(-(w sigma)^2 / 2) on the value and on every derivative.
  const double dt = 1e-3, w = 2.0 * 3.14159265358979 * 7.0, sigma_s = 4.0;
  std::vector<double> y(2000);
  for (std::size_t k = 0; k < y.size(); ++k) y[k] = std::sin(w * k * dt);
  std::vector<double> f0, f1, f2;
  int m = 0;
  detail::gaussian_filter(y, dt, sigma_s, 0, &f0, &m);
  detail::gaussian_filter(y, dt, sigma_s, 1, &f1, &m);
  detail::gaussian_filter(y, dt, sigma_s, 2, &f2, &m);
  const double gain = std::exp(-0.5 * std::pow(w * sigma_s * dt, 2));
  for (std::size_t k : {100u, 777u, 1500u}) {
    const double t = k * dt;
    EXPECT_NEAR(f0[k], gain * std::sin(w * t), 1e-4);
    EXPECT_NEAR(f1[k], gain * w * std::cos(w * t), 1e-3 * w);
    EXPECT_NEAR(f2[k], -gain * w * w * std::sin(w * t), 1e-3 * w * w);
  }
}
}  // namespace
}  // namespace pneuforce::identify

namespace pneuforce::identify {
namespace {
TEST(RailDetection, MarksAClippedChannelAndNothingElse) {
  const plant::Channel force{-500.0, 500.0, 12, 0.5};
  plant::NormalSource rng(7);
  std::vector<double> clipped(4000), free(4000), constant(4000, 0.0);
  int above = 0;
  for (std::size_t k = 0; k < clipped.size(); ++k) {
    const double truth = 300.0 + 260.0 * std::sin(2e-3 * static_cast<double>(k));
    above += truth > 500.0 ? 1 : 0;
    clipped[k] = plant::quantize(truth + 0.5 * rng.normal(), force);
    free[k] = plant::quantize(0.8 * (truth - 300.0) + 0.5 * rng.normal(), force);
  }
  const std::vector<char> mask = detail::clipped_at_rail(clipped);
  ASSERT_EQ(mask.size(), clipped.size());
  int marked = 0;
  for (std::size_t k = 0; k < mask.size(); ++k) {
    marked += mask[k];
    if (mask[k]) {
      EXPECT_EQ(clipped[k], *std::max_element(clipped.begin(), clipped.end()));
    }
  }
  EXPECT_GT(marked, above * 9 / 10) << "most samples whose truth is beyond the rail";
  EXPECT_LE(marked, above + 20);
  EXPECT_TRUE(detail::clipped_at_rail(free).empty()) << "a noisy signal inside the range visits its extremes once";
  EXPECT_TRUE(detail::clipped_at_rail(constant).empty()) << "a constant channel (a slide's force) is not clipped";
}

TEST(RailDetection, TheStudysRandomStepsLogClipsItsForceAndTheFitDropsThoseSamples) {
  // The random-steps design with 3 kg on the far truth (the Monte Carlo study's log, seed 1)
  // drives the force beyond the sensor's 500 N: those samples are marked, and only those.
  const plant::Params truth = far_truth();
  ExperimentOptions o;
  o.design = "random-steps";
  o.duration_s = 6.0;
  o.payload_kg = 3.0;
  o.seed = 1001;
  o.truth = truth;
  const ExperimentResult r = run_experiment(o);
  ASSERT_TRUE(r.ok) << r.failure;
  const detail::LogData log = detail::log_data_from_rig_log(r.log, "random-steps", plant::reference_params(), 0.01);
  ASSERT_EQ(log.f_clipped.size(), log.rows());
  const std::vector<double>& f_true = r.log.column("f_true");
  int marked = 0;
  for (std::size_t k = 0; k < log.rows(); ++k) {
    if (!log.f_clipped[k]) continue;
    ++marked;
    EXPECT_GT(f_true[k], 499.0) << "row " << k;
  }
  EXPECT_GT(marked, 10);
}
}  // namespace
}  // namespace pneuforce::identify
