// The real-time loop: no allocation, ramps, dry run, rate limit, skipped (not caught-up)
// periods, timing statistics.
#include <gtest/gtest.h>

#include <cmath>

#include "alloc_counter.hpp"
#include "pneuforce/rig/loop.hpp"
#include "pneuforce/rig/fault_injector.hpp"
#include "rig_test_support.hpp"

namespace pneuforce::rig {
namespace {

using testing::RecordingWriter;

TEST(RigLoop, AllocatesNothingOverThousandsOfPeriods) {
  const auto scenario = testing::short_scenario("sine-low", 5.0);
  ScriptedBackend backend(constant_script(100, 50.0, 3.3e5, 3.0e5, 0.045), 1e-3, 8000);
  backend.configure();
  controller::PiController pi(controller::PiConfig{});
  Limits limits;
  limits.frozen_periods = 0;      // a script repeats its last row
  limits.valve_check_periods = 0;
  Supervisor supervisor(limits, 1e-3, false);
  RecordingWriter sink(sample_columns(false), 8000);
  const LoopOptions options = testing::fast_options(0.5);
  LoopResult result;
  {
    pneuforce::testing::AllocationScope scope;
    result = run_loop({backend, &pi, supervisor, &sink, nullptr}, scenario, options);
    EXPECT_EQ(scope.allocations(), 0u);
  }
  EXPECT_FALSE(result.aborted) << result.reason;
  EXPECT_EQ(result.timing.periods, 6000);
  EXPECT_EQ(sink.rows(), 6000u);
  EXPECT_EQ(result.scenario_periods, 5000);
}

TEST(RigLoop, SimulatedRigLoopAllocatesNothingEither) {
  const auto scenario = *sim::find_scenario("sine-low");
  SimBackend backend(plant::simulated_rig_params(), testing::sim_options(scenario.f0_n));
  backend.configure();
  controller::PiController pi(controller::PiConfig{});
  Supervisor supervisor(Limits{}, 1e-3, false);
  RecordingWriter sink(sample_columns(false), 10400);
  pneuforce::testing::AllocationScope scope;
  const LoopResult result = run_loop({backend, &pi, supervisor, &sink, nullptr}, scenario, testing::fast_options());
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_FALSE(result.aborted) << result.reason;
  // PI on the whole sine-low case: `pneuforce simulate` reports rmse 4.82 N, max 18.4 N
  // (docs/controller.md, seed 1); the loop adds a 0.5 s ramp in and the supervisor's rate limit
  // and measured 4.85 N, 19.1 N. A period of delay, a lost or stale write would show here.
  EXPECT_NEAR(result.metrics.rmse_n, 4.82, 0.25);
  EXPECT_NEAR(result.metrics.max_abs_n, 18.4, 1.5);
}

TEST(RigLoop, RampsInFromTheMeasuredForceAndBackDown) {
  const auto scenario = testing::short_scenario("sine-low", 1.0);  // starts at 50 N
  ScriptedBackend backend(constant_script(10, 80.0, 3.3e5, 3.0e5, 0.045), 1e-3);
  backend.configure();
  controller::PiController pi(controller::PiConfig{});
  Limits limits;
  limits.frozen_periods = 0;
  limits.valve_check_periods = 0;
  Supervisor supervisor(limits, 1e-3, false);
  RecordingWriter sink(sample_columns(false), 3000);
  const LoopResult r = run_loop({backend, &pi, supervisor, &sink, nullptr}, scenario, testing::fast_options(0.4));
  ASSERT_FALSE(r.aborted) << r.reason;
  ASSERT_EQ(sink.rows(), 1800u);
  EXPECT_DOUBLE_EQ(sink.at(0, "f_ref"), 80.0);          // starts at the measured force
  EXPECT_NEAR(sink.at(200, "f_ref"), 65.0, 1e-9);       // half way: 80 -> 50
  EXPECT_NEAR(sink.at(400, "f_ref"), 50.0, 1e-9);       // the scenario's start
  EXPECT_EQ(sink.at(399, "phase"), 0.0);
  EXPECT_EQ(sink.at(400, "phase"), 1.0);
  EXPECT_EQ(sink.at(1400, "phase"), 2.0);
  EXPECT_NEAR(sink.at(1799, "f_ref"), 80.0, 0.01);      // ramped back to where it started
  // After the run the valves are left safe.
  ASSERT_FALSE(backend.writes().empty());
  EXPECT_EQ(backend.writes().back().command.u1, 0.0);
  EXPECT_EQ(backend.writes().back().command.u2, 0.0);
}

TEST(RigLoop, DryRunReadsSensorsWithValvesHeldSafe) {
  const auto scenario = testing::short_scenario("sine-low", 0.5);
  SimBackend sim(plant::simulated_rig_params(), testing::sim_options(50.0));
  testing::WriteLog backend(sim);
  backend.configure();
  Supervisor supervisor(Limits{}, 1e-3, false);
  RecordingWriter sink(sample_columns(false), 1000);
  LoopOptions o = testing::fast_options(0.1);
  o.dry_run = true;
  o.safe = RigCommand{-0.01, 0.015};  // inside the valves' deadband: no flow
  const LoopResult r = run_loop({backend, nullptr, supervisor, &sink, nullptr}, scenario, o);
  ASSERT_FALSE(r.aborted) << r.reason;
  ASSERT_EQ(backend.writes().size(), 701u);  // 700 periods and the final safe write
  for (const auto& w : backend.writes()) {
    ASSERT_EQ(w.command.u1, -0.01);
    ASSERT_EQ(w.command.u2, 0.015);
  }
  EXPECT_NEAR(sink.at(0, "f"), 50.0, 3.0);
  EXPECT_NEAR(sink.at(600, "f"), 50.0, 3.0);  // valves held: the force stays
}

TEST(RigLoop, CommandsAreRateLimited) {
  const auto scenario = testing::short_scenario("sine-low", 0.2);
  ScriptedBackend backend(constant_script(10, 0.0, 3.3e5, 3.0e5, 0.045), 1e-3);  // far below 50 N
  backend.configure();
  controller::PiConfig big;
  big.kp = 1.0;  // saturates at once
  controller::PiController pi(big);
  Limits limits;
  limits.frozen_periods = 0;
  limits.valve_check_periods = 0;
  limits.command_rate_per_s = 100.0;  // 0.1 per period
  Supervisor supervisor(limits, 1e-3, false);
  const LoopResult r = run_loop({backend, &pi, supervisor, nullptr, nullptr}, scenario, testing::fast_options(0.0));
  ASSERT_FALSE(r.aborted) << r.reason;
  const auto& w = backend.writes();
  ASSERT_GT(w.size(), 20u);
  EXPECT_NEAR(w[0].command.u1, 0.1, 1e-12);
  EXPECT_NEAR(w[4].command.u1, 0.5, 1e-12);
  EXPECT_NEAR(w[15].command.u1, 1.0, 1e-12);
  for (std::size_t i = 1; i + 1 < w.size(); ++i) ASSERT_LE(std::abs(w[i].command.u1 - w[i - 1].command.u1), 0.1 + 1e-12);
}

TEST(RigLoop, RealtimeSkipsMissedPeriodsInsteadOfCatchingUp) {
  const auto scenario = testing::short_scenario("sine-low", 0.3);
  ScriptedBackend script(constant_script(10, 50.0, 3.3e5, 3.0e5, 0.045), 1e-3);
  // Periods from t = 0.1 s for 20 ms take 5.5 ms longer (a window, not one period: a loaded
  // machine may itself skip the period at 0.1 s).
  FaultInjector backend(script, Fault{FaultKind::compute_delay, 0.1, 0.02, 5.5e-3});
  backend.configure();
  controller::PiController pi(controller::PiConfig{});
  Limits limits;
  limits.frozen_periods = 0;
  limits.valve_check_periods = 0;
  limits.max_consecutive_overruns = 0;
  Supervisor supervisor(limits, 1e-3, false);
  RecordingWriter sink(sample_columns(false), 1000);
  LoopOptions o;
  o.pace = Pace::realtime;
  o.ramp_in_s = o.ramp_out_s = 0.0;
  const LoopResult r = run_loop({backend, &pi, supervisor, &sink, nullptr}, scenario, o);
  ASSERT_FALSE(r.aborted) << r.reason;
  EXPECT_GE(r.timing.missed_periods, 5);
  // (No upper bound: a loaded machine without SCHED_FIFO misses more periods of its own.)
  EXPECT_GE(r.timing.overruns, 1);
  EXPECT_EQ(r.timing.periods + r.timing.missed_periods, 300);  // the grid, not a burst
  // The row after the first slow period is at least 5 periods later: nothing run back to back.
  std::size_t slow = 0;
  while (slow < sink.rows() && sink.at(slow, "t") < 0.1 - 1e-9) ++slow;
  ASSERT_LT(slow + 1, sink.rows());
  EXPECT_GE(sink.at(slow + 1, "t") - sink.at(slow, "t"), 0.0059);
  EXPECT_EQ(r.timing.wake_latency.count(), r.timing.periods);
  EXPECT_GE(r.timing.compute.max_s(), 5.5e-3);
}

TEST(RigTiming, HistogramGivesPercentilesToTheBinEdge) {
  TimingStats s;
  for (int i = 0; i < 99; ++i) s.add(10e-6);
  s.add(1e-3);
  EXPECT_EQ(s.count(), 100);
  EXPECT_DOUBLE_EQ(s.min_s(), 10e-6);
  EXPECT_DOUBLE_EQ(s.max_s(), 1e-3);
  EXPECT_NEAR(s.mean_s(), (99 * 10e-6 + 1e-3) / 100, 1e-15);
  EXPECT_NEAR(s.percentile_s(0.99), 12e-6, 1e-12);   // bin [10, 12) us
  EXPECT_NEAR(s.percentile_s(1.0), 1e-3, 1e-12);
  s.add(1.0);  // far beyond the histogram: the overflow bin, max exact
  EXPECT_EQ(s.bins()[TimingStats::kBins], 1u);
  EXPECT_DOUBLE_EQ(s.percentile_s(1.0), 1.0);
  EXPECT_NE(s.to_json().find("\"p99_us\""), std::string::npos);
}

}  // namespace
}  // namespace pneuforce::rig
