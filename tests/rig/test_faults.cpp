// Fault injection on the simulated and the scripted backends: each fault ends the run aborted
// with its reason, the valves told their safe value in the period that tripped, and every
// sample up to the fault recorded.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "pneuforce/rig/fault_injector.hpp"
#include "pneuforce/rig/loop.hpp"
#include "deploy_test_util.hpp"
#include "rig_test_support.hpp"

namespace pneuforce::rig {
namespace {

using testing::RecordingWriter;
using testing::WriteLog;

constexpr double kPeriod = 1e-3;
constexpr double kFaultAt = 0.6;
const RigCommand kSafe{-0.01, 0.01};

struct FaultRun {
  LoopResult result;
  std::vector<WrittenCommand> writes;
  std::unique_ptr<RecordingWriter> sink;
};

FaultRun run_with_fault(Backend& base, const Fault& fault, const Limits& limits) {
  FaultInjector injected(base, fault);
  WriteLog backend(injected);
  backend.configure();
  controller::PiController pi(controller::PiConfig{});
  Supervisor supervisor(limits, kPeriod, backend.measures_supply());
  FaultRun run;
  run.sink = std::make_unique<RecordingWriter>(sample_columns(backend.measures_supply()), 4000);
  LoopOptions o = testing::fast_options(0.1);
  o.safe = kSafe;
  run.result = run_loop({backend, &pi, supervisor, run.sink.get(), nullptr}, testing::short_scenario("sine-low", 2.0), o);
  run.writes = backend.writes();
  return run;
}

// What every fault must show; `within_s` bounds the time from the fault to the trip.
void expect_safe_abort(const FaultRun& run, Trip expected, double within_s) {
  const LoopResult& r = run.result;
  ASSERT_TRUE(r.aborted);
  EXPECT_EQ(r.trip.trip, expected) << r.reason;
  EXPECT_EQ(r.reason.rfind(trip_name(expected), 0), 0u) << r.reason;
  EXPECT_GE(r.trip.t_s, kFaultAt - 1e-9);
  EXPECT_LE(r.trip.t_s, kFaultAt + within_s + 1e-9) << r.reason;
  ::testing::Test::RecordProperty("detection_ms", std::to_string((r.trip.t_s - kFaultAt) * 1e3));
  // The valves were told safe in the period that tripped, and nothing after it.
  ASSERT_FALSE(run.writes.empty());
  const WrittenCommand& last = run.writes.back();
  EXPECT_NEAR(last.t_s, r.trip.t_s, 1e-12);
  EXPECT_EQ(last.command.u1, kSafe.u1);
  EXPECT_EQ(last.command.u2, kSafe.u2);
  // Every sample up to the trip is recorded, one per period, the trip's row last with the safe commands.
  const auto periods = static_cast<std::size_t>(std::llround(r.trip.t_s / kPeriod)) + 1;
  ASSERT_EQ(run.sink->rows(), periods);
  for (std::size_t i = 0; i < periods; ++i) ASSERT_NEAR(run.sink->at(i, "t"), i * kPeriod, 1e-9) << i;
  EXPECT_EQ(run.sink->at(periods - 1, "u1"), kSafe.u1);
  EXPECT_EQ(run.sink->at(periods - 1, "u2"), kSafe.u2);
  EXPECT_EQ(r.samples_dropped, 0);
}

class SimFaults : public ::testing::Test {
 protected:
  std::unique_ptr<SimBackend> sim(bool measure_supply = false) {
    SimBackendOptions o = testing::sim_options(50.0);
    o.measure_supply = measure_supply;
    o.safe = kSafe;
    return std::make_unique<SimBackend>(plant::simulated_rig_params(), o);
  }
  Limits limits_;
};

TEST_F(SimFaults, HealthyRunEndsNormally) {
  auto rig = sim();
  FaultRun run = run_with_fault(*rig, Fault{}, limits_);
  EXPECT_FALSE(run.result.aborted) << run.result.reason;
  EXPECT_EQ(run.sink->rows(), 2200u);
}

TEST_F(SimFaults, FrozenForce) {
  auto rig = sim();
  expect_safe_abort(run_with_fault(*rig, {FaultKind::frozen_force, kFaultAt}, limits_), Trip::sensor_frozen,
                    limits_.frozen_periods * kPeriod);
}

TEST_F(SimFaults, NanForce) {
  auto rig = sim();
  expect_safe_abort(run_with_fault(*rig, {FaultKind::nan_force, kFaultAt}, limits_), Trip::sensor_nan, 0.0);
}

TEST_F(SimFaults, ForceSpikeOverItsLimit) {
  auto rig = sim();
  expect_safe_abort(run_with_fault(*rig, {FaultKind::force_spike, kFaultAt, 2e-3, 450.0}, limits_), Trip::force_high, 0.0);
}

TEST_F(SimFaults, PressureOverItsLimit) {
  auto rig = sim();
  expect_safe_abort(run_with_fault(*rig, {FaultKind::pressure_over, kFaultAt, 1.0, 7.8e5}, limits_), Trip::p1_high, 0.0);
}

TEST_F(SimFaults, MeasuredSupplyLoss) {
  auto rig = sim(true);
  expect_safe_abort(run_with_fault(*rig, {FaultKind::supply_loss, kFaultAt}, limits_), Trip::supply_loss, 0.0);
}

TEST_F(SimFaults, UnmeasuredSupplyLossFromCollapsingChambers) {
  auto rig = sim(false);
  // p decays with 20 ms to ambient: below 1.5e5 Pa after ~35 ms, then 20 periods of debounce.
  expect_safe_abort(run_with_fault(*rig, {FaultKind::supply_loss, kFaultAt}, limits_), Trip::supply_loss, 0.1);
}

// Valve 1 stuck closed: PI winds up until it commands past valve_check_command, and the
// supervisor trips exactly one window (valve_check_periods) after that, not "some time later".
TEST_F(SimFaults, StuckValve) {
  auto rig = sim();
  const FaultRun run = run_with_fault(*rig, {FaultKind::stuck_valve, kFaultAt, 1e9, 0.0}, limits_);
  ASSERT_TRUE(run.result.aborted);
  ASSERT_EQ(run.result.trip.trip, Trip::valve_stuck) << run.result.reason;
  // The commands as the loop wrote them (the log sits outside the injector), one per period up
  // to the trip; the window starts where u1 last crossed the check threshold.
  const auto trip_k = static_cast<std::size_t>(std::llround(run.result.trip.t_s / kPeriod));
  ASSERT_GT(run.writes.size(), trip_k);
  std::size_t start = trip_k;
  while (start > 0 && std::abs(run.writes[start - 1].command.u1) >= limits_.valve_check_command &&
         (run.writes[start - 1].command.u1 > 0) == (run.writes[trip_k - 1].command.u1 > 0))
    --start;
  const double crossed_s = static_cast<double>(start) * kPeriod;
  EXPECT_GE(crossed_s, kFaultAt) << "the command was past the threshold before the fault";
  EXPECT_EQ(trip_k - start + 1, static_cast<std::size_t>(limits_.valve_check_periods))
      << "crossed at " << crossed_s << " s, tripped at " << run.result.trip.t_s << " s";
  expect_safe_abort(run, Trip::valve_stuck, crossed_s - kFaultAt + limits_.valve_check_periods * kPeriod);
  ::testing::Test::RecordProperty("windup_ms", std::to_string((crossed_s - kFaultAt) * 1e3));
}

TEST_F(SimFaults, ReadError) {
  auto rig = sim();
  const FaultRun run = run_with_fault(*rig, {FaultKind::read_error, kFaultAt}, limits_);
  expect_safe_abort(run, Trip::read_error, 0.0);
  EXPECT_NE(run.result.reason.find("injected I/O error"), std::string::npos) << run.result.reason;
}

TEST_F(SimFaults, WriteError) {
  auto rig = sim();
  const FaultRun run = run_with_fault(*rig, {FaultKind::write_error, kFaultAt}, limits_);
  expect_safe_abort(run, Trip::write_error, 0.0);
  EXPECT_NE(run.result.reason.find("injected I/O error"), std::string::npos) << run.result.reason;
  // The period that failed: the controller's command, then the safe values once more.
  ASSERT_GE(run.writes.size(), 2u);
  const WrittenCommand& failed = run.writes[run.writes.size() - 2];
  EXPECT_NEAR(failed.t_s, kFaultAt, 1e-12);
  EXPECT_NE(failed.command.u1, kSafe.u1);
  EXPECT_EQ(run.result.last_written.u1, kSafe.u1);
}

TEST_F(SimFaults, BurstOfOverruns) {
  auto rig = sim();
  // From the fault on, each period takes 1.5 ms (fast pace: an overrun is work over a period).
  const FaultRun run = run_with_fault(*rig, {FaultKind::compute_delay, kFaultAt, 0.5, 1.5e-3}, limits_);
  expect_safe_abort(run, Trip::overruns, limits_.max_consecutive_overruns * kPeriod);
  EXPECT_EQ(run.result.timing.longest_overrun_run, limits_.max_consecutive_overruns);
}

// The scripted backend replays a healthy run of the simulated rig, then the faults hit it.
class ScriptedFaults : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    SimBackendOptions o = testing::sim_options(50.0);
    SimBackend rig(plant::simulated_rig_params(), o);
    Limits limits;
    FaultRun healthy = run_with_fault(rig, Fault{}, limits);
    ASSERT_FALSE(healthy.result.aborted);
    script_ = new ScriptedInput;
    for (std::size_t i = 0; i < healthy.sink->rows(); ++i) {
      script_->f.push_back(healthy.sink->at(i, "f"));
      script_->p1.push_back(healthy.sink->at(i, "p1"));
      script_->p2.push_back(healthy.sink->at(i, "p2"));
      script_->x.push_back(healthy.sink->at(i, "x"));
    }
  }
  static void TearDownTestSuite() { delete script_; }
  ScriptedBackend backend() const { return ScriptedBackend(*script_, kPeriod); }
  static ScriptedInput* script_;
  Limits limits_;
};
ScriptedInput* ScriptedFaults::script_ = nullptr;

TEST_F(ScriptedFaults, ReplayOfAHealthyRunPasses) {
  limits_.valve_check_periods = 0;  // a replay does not answer the valves
  ScriptedBackend b = backend();
  EXPECT_FALSE(run_with_fault(b, Fault{}, limits_).result.aborted);
}

TEST_F(ScriptedFaults, EachFaultTripsWithItsReason) {
  limits_.valve_check_periods = 0;
  struct Case {
    Fault fault;
    Trip trip;
    double within_s;
  };
  const Case cases[] = {
      {{FaultKind::frozen_force, kFaultAt}, Trip::sensor_frozen, limits_.frozen_periods * kPeriod},
      {{FaultKind::nan_force, kFaultAt}, Trip::sensor_nan, 0.0},
      {{FaultKind::force_spike, kFaultAt, 1e-3, 1e4}, Trip::force_high, 0.0},
      {{FaultKind::force_spike, kFaultAt, 1e-3, -100.0}, Trip::force_low, 0.0},
      {{FaultKind::pressure_over, kFaultAt, 1.0, 9e5}, Trip::p1_high, 0.0},
      {{FaultKind::supply_loss, kFaultAt}, Trip::supply_loss, 0.1},
      {{FaultKind::read_error, kFaultAt}, Trip::read_error, 0.0},
      {{FaultKind::write_error, kFaultAt}, Trip::write_error, 0.0},
      {{FaultKind::compute_delay, kFaultAt, 1.0, 1.2e-3}, Trip::overruns, limits_.max_consecutive_overruns * kPeriod},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(fault_name(c.fault.kind));
    ScriptedBackend b = backend();
    expect_safe_abort(run_with_fault(b, c.fault, limits_), c.trip, c.within_s);
  }
}

TEST_F(ScriptedFaults, StuckValveOnAReplayTrips) {
  // A replay's pressures never answer the valves: exactly what a stuck valve looks like.
  ScriptedInput flat = constant_script(3000, 50.0, 3.0e5, 3.0e5, 0.045);
  for (std::size_t i = 0; i < flat.f.size(); ++i) flat.f[i] = 10.0 + 0.25 * static_cast<double>(i % 7);
  for (std::size_t i = 0; i < flat.p1.size(); ++i) flat.p1[i] = 3.0e5 + 244.0 * static_cast<double>(i % 3);
  for (std::size_t i = 0; i < flat.p2.size(); ++i) flat.p2[i] = 3.0e5 + 244.0 * static_cast<double>(i % 5);
  ScriptedBackend b(flat, kPeriod);
  const FaultRun run = run_with_fault(b, Fault{}, limits_);
  ASSERT_TRUE(run.result.aborted);
  EXPECT_EQ(run.result.trip.trip, Trip::valve_stuck) << run.result.reason;
  EXPECT_EQ(run.writes.back().command.u1, kSafe.u1);
}

// The same through the database's own sample writer: what is stored is every period to the trip.
TEST(FaultsInTheDatabase, EverySampleBeforeTheFaultIsStored) {
  testing::TempDir dir;
  auto store = db::Store::open(dir.path("runs.db"));
  const FaultKind kinds[] = {FaultKind::force_spike, FaultKind::nan_force, FaultKind::frozen_force};
  for (FaultKind kind : kinds) {
    SCOPED_TRACE(fault_name(kind));
    const std::string id = store->create_run({db::RunKind::deployment, fault_name(kind), "{}", std::nullopt, ""});
    SimBackendOptions o = testing::sim_options(50.0);
    o.safe = kSafe;
    SimBackend rig(plant::simulated_rig_params(), o);
    FaultInjector backend(rig, Fault{kind, kFaultAt, 1.0, 450.0});
    backend.configure();
    auto writer = store->open_sample_writer(id, sample_columns(false));
    controller::PiController pi(controller::PiConfig{});
    Supervisor supervisor(Limits{}, kPeriod, false);
    LoopOptions lo = testing::fast_options(0.1);
    lo.safe = kSafe;
    const LoopResult r = run_loop({backend, &pi, supervisor, writer.get(), nullptr}, testing::short_scenario("sine-low", 2.0), lo);
    writer->flush();
    store->finish_run(id, db::RunStatus::aborted, r.reason);
    ASSERT_TRUE(r.aborted);
    const db::RigLog log = store->samples(id);
    const auto periods = static_cast<std::size_t>(std::llround(r.trip.t_s / kPeriod)) + 1;
    ASSERT_EQ(log.rows(), periods);
    EXPECT_EQ(writer->rows_dropped(), 0u);
    EXPECT_NEAR(log.column("t").back(), r.trip.t_s, 1e-12);
    EXPECT_EQ(log.column("u1").back(), kSafe.u1);
    EXPECT_EQ(log.column("u2").back(), kSafe.u2);
    EXPECT_EQ(store->find_run(id)->status_reason, r.reason);
  }
}

}  // namespace
}  // namespace pneuforce::rig
