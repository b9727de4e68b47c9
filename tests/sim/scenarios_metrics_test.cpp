// The scenarios and metrics of docs/scenarios.md against values computed by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "pneuforce/controller/pi.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/sim/episode.hpp"
#include "pneuforce/sim/metrics.hpp"
#include "pneuforce/sim/scenario.hpp"

namespace pneuforce::sim {
namespace {

TEST(Scenarios, TheSixReferenceCasesInTheSpecOrder) {
  const auto all = reference_scenarios();
  ASSERT_EQ(all.size(), 6u);
  const char* names[] = {"cycloid", "sine-low", "sine-high", "cycloid-p3", "sine-low-p3", "sine-high-p3"};
  const double durations[] = {4.0, 10.0, 5.0, 4.0, 10.0, 5.0};
  const double f0[] = {20.0, 50.0, 50.0, 20.0, 50.0, 50.0};
  for (int i = 0; i < 6; ++i) {
    const Scenario& s = all[static_cast<std::size_t>(i)];
    EXPECT_EQ(s.name, names[i]);
    EXPECT_DOUBLE_EQ(s.duration_s, durations[i]) << s.name;
    EXPECT_DOUBLE_EQ(s.f0_n, f0[i]) << s.name;
    EXPECT_DOUBLE_EQ(s.payload_kg, i < 3 ? 0.0 : 3.0) << s.name;
    ASSERT_TRUE(find_scenario(s.name).has_value()) << s.name;
  }
  EXPECT_FALSE(find_scenario("sine-lo").has_value());
}

TEST(Scenarios, CycloidAtHandComputedPoints) {
  const Scenario s = *find_scenario("cycloid");
  EXPECT_NEAR(s.at(0.0).f, 20.0, 1e-12);
  EXPECT_NEAR(s.at(1.0).f, 20.0 + 200.0 * 0.5, 1e-12);                          // tau = 1/2, sin(pi) = 0
  EXPECT_NEAR(s.at(0.5).f, 20.0 + 200.0 * (0.25 - 1.0 / (2.0 * M_PI)), 1e-12);  // sin(pi/2) = 1
  EXPECT_NEAR(s.at(2.0).f, 220.0, 1e-12);
  EXPECT_NEAR(s.at(3.5).f, 220.0, 1e-12);
  // Its derivative: 200/2 * (1 - cos(2 pi tau)) = 200 N/s at tau = 1/2, 0 at the ends.
  EXPECT_NEAR(s.at(1.0).df, 200.0, 1e-9);
  EXPECT_NEAR(s.at(0.0).df, 0.0, 1e-9);
}

TEST(Scenarios, SinesAtHandComputedPoints) {
  const Scenario low = *find_scenario("sine-low"), high = *find_scenario("sine-high-p3");
  EXPECT_NEAR(low.at(0.0).f, 50.0, 1e-12);
  EXPECT_NEAR(low.at(0.5).f, 150.0, 1e-9);   // cos(pi/2) = 0
  EXPECT_NEAR(low.at(1.0).f, 250.0, 1e-12);  // cos(pi) = -1
  EXPECT_NEAR(high.at(0.25).f, 250.0, 1e-12);
  EXPECT_NEAR(high.at(0.5).f, 50.0, 1e-12);
  EXPECT_DOUBLE_EQ(high.payload_kg, 3.0);
  // df = 100 * w * sin(w t): at t = 0.5 s (sine-low), w = pi, sin(pi/2) = 1.
  EXPECT_NEAR(low.at(0.5).df, 100.0 * M_PI, 1e-9);
}

TEST(Metrics, ConstantErrorGivesHandComputedValues) {
  const double period = 1.0e-3, e = 2.5;
  MetricsAccumulator acc(period);
  const int n = 4000;
  double sum_t = 0.0;
  for (int k = 0; k < n; ++k) {
    const double t = k * period;
    const double ref = 100.0 + 50.0 * std::sin(t);  // the reference moves; the error does not
    acc.add(t, ref, ref - e, 0.1, -0.1);
    sum_t += t;
  }
  const Metrics m = acc.finish(0.002);
  const double total = n * period;
  EXPECT_NEAR(m.rmse_n, e, 1e-12);
  EXPECT_NEAR(m.iae_ns, e * total, 1e-9);
  EXPECT_NEAR(m.ise_n2s, e * e * total, 1e-9);
  EXPECT_NEAR(m.itae_ns2, e * sum_t * period, 1e-9);
  EXPECT_NEAR(m.itae_ns2, e * total * total / 2.0, e * total * period);  // ~ e T^2 / 2
  EXPECT_NEAR(m.max_abs_n, e, 1e-12);
  EXPECT_DOUBLE_EQ(m.tv_per_s, 0.0);  // constant commands
  EXPECT_NEAR(m.air_g, 2.0, 1e-12);
  // Half range of the reference: (max - min)/2 of 100 + 50 sin(t) over t in [0, 4) s.
  const double half_range = 0.5 * (50.0 * 1.0 - 50.0 * std::sin(3.999));
  EXPECT_NEAR(m.rmse_pct, 100.0 * e / half_range, 1e-3);
}

TEST(Metrics, TotalVariationOfTheCommands) {
  MetricsAccumulator acc(1.0e-3);
  for (int k = 0; k < 1000; ++k) {
    const double u = (k % 2) ? 0.2 : -0.2;  // each step changes u1 by 0.4 and u2 by 0.4
    acc.add(k * 1.0e-3, 10.0, 10.0, u, -u);
  }
  const Metrics m = acc.finish(-1.0);
  EXPECT_NEAR(m.tv_per_s, 999 * 0.8 / 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(m.air_g, 0.0);  // unknown air
  EXPECT_DOUBLE_EQ(m.rmse_n, 0.0);
  EXPECT_EQ(Metrics::keys().size(), m.items().size());
  EXPECT_EQ(m.items().front().first, "rmse_n");
}

TEST(Scenarios, CsvReferenceIsReadAndBadRowsAreRefused) {
  const std::string path = ::testing::TempDir() + "pneuforce_ref.csv";
  {
    std::ofstream out(path);
    out << "f_ref,t\n10,0\n30,1\n30,2\n";
  }
  const Scenario s = scenario_from_csv(path, 12.0, 3.0);
  EXPECT_NEAR(s.at(0.5).f, 20.0, 1e-12);
  EXPECT_NEAR(s.at(5.0).f, 30.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.f0_n, 12.0);
  EXPECT_DOUBLE_EQ(s.payload_kg, 3.0);
  {
    std::ofstream out(path);
    out << "t,f_ref\n0,10\n1,abc\n";
  }
  try {
    scenario_from_csv(path, 0.0, 0.0);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ":3"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

TEST(Episode, ClosedLoopMetricsMatchTheTrace) {
  controller::PiController pi(controller::PiConfig{});
  EpisodeOptions options;
  const Scenario s = *find_scenario("sine-high");
  const EpisodeResult r = run_closed_loop(plant::simulated_rig_params(), pi, s, options);
  ASSERT_TRUE(r.ok) << r.failure;
  ASSERT_EQ(r.trace.size(), 5000u);
  double sum_sq = 0.0, iae = 0.0;
  for (std::size_t k = 0; k < r.trace.size(); ++k) {
    const double e = r.trace.f_ref[k] - r.trace.f_true[k];
    sum_sq += e * e;
    iae += std::fabs(e) * 1.0e-3;
  }
  EXPECT_NEAR(r.metrics.rmse_n, std::sqrt(sum_sq / 5000.0), 1e-9);
  EXPECT_NEAR(r.metrics.iae_ns, iae, 1e-9);
  EXPECT_DOUBLE_EQ(r.simulated_s, 5.0);
  EXPECT_GT(r.metrics.air_g, 0.0);
}

}  // namespace
}  // namespace pneuforce::sim
