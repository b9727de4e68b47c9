// The real-time loop and pneuforce deploy on the Comedi backend against the stand-in comedilib:
// a failed write goes safe in that period, a failed safe write is reported, a dry run and a
// real-time deployment end to end, and the real-time scheduling in force inside the loop.
#include <gtest/gtest.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>

#include "comedi_rig.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/rig/comedi_backend.hpp"
#include "pneuforce/rig/deploy.hpp"
#include "pneuforce/rig/realtime.hpp"
#include "rig_test_support.hpp"

namespace pneuforce::rig {
namespace {

using testing::code_of;
using testing::RecordingWriter;

constexpr double kPeriod = 1e-3;

class ComediLoop : public testing::StandInCard {
 protected:
  // A PI run of 0.1 + 0.2 + 0.1 s on sine-low (400 periods). Writes on the card: #0 configure,
  // #1 activate, #2..#401 the periods, #402 the safe values at the end, #403 deactivate.
  LoopResult run(RecordingWriter* sink) {
    const RigConfig c = config();
    auto backend = make_comedi_backend(c.comedi, c.safe);
    backend->configure();
    controller::PiController pi(controller::PiConfig{});
    Limits limits;
    limits.valve_check_periods = 0;  // the stand-in's pressures do not answer the valves
    Supervisor supervisor(limits, kPeriod, false);
    LoopOptions o = testing::fast_options(0.1);
    o.safe = c.safe;
    return run_loop({*backend, &pi, supervisor, sink, nullptr}, testing::short_scenario("sine-low", 0.2), o);
  }
  const lsampl_t safe1_ = code_of(4.0, 0.0, 10.0), safe2_ = code_of(4.5, -10.0, 10.0);
};

TEST_F(ComediLoop, AHealthyRunEndsWithTheValvesSafe) {
  RecordingWriter sink(sample_columns(false), 1000);
  const LoopResult r = run(&sink);
  ASSERT_FALSE(r.aborted) << r.reason;
  EXPECT_TRUE(r.valves_safe);
  EXPECT_EQ(sink.rows(), 400u);
  EXPECT_EQ(fake_comedi_read_calls(), 400);
  EXPECT_EQ(fake_comedi_write_calls(), 404);
  EXPECT_NEAR(sink.at(10, "f"), 100.0, 0.1);  // 2 V at 50 N/V, +-2 codes of dither
  EXPECT_NE(sink.at(10, "f"), sink.at(11, "f"));
  EXPECT_EQ(fake_comedi_output_code(1, 0), safe1_);
  EXPECT_EQ(fake_comedi_output_code(1, 1), safe2_);
  EXPECT_EQ(fake_comedi_open_handles(), 0);
}

TEST_F(ComediLoop, AFailedWriteGoesSafeInThatPeriodAndKeepsEverySample) {
  fake_comedi_fail_writes(2 + 300, 1, EIO);  // the write of period 300 (t = 0.3 s)
  RecordingWriter sink(sample_columns(false), 1000);
  const LoopResult r = run(&sink);
  ASSERT_TRUE(r.aborted);
  EXPECT_EQ(r.trip.trip, Trip::write_error);
  EXPECT_NEAR(r.trip.t_s, 0.3, 1e-12);
  EXPECT_EQ(r.reason.rfind("write-error", 0), 0u) << r.reason;
  EXPECT_NE(r.reason.find(std::strerror(EIO)), std::string::npos) << r.reason;
  // The retry in that period wrote the safe values (#303), then deactivate (#304).
  EXPECT_EQ(fake_comedi_write_calls(), 305);
  EXPECT_EQ(fake_comedi_output_code(1, 0), safe1_);
  EXPECT_EQ(fake_comedi_output_code(1, 1), safe2_);
  EXPECT_TRUE(r.valves_safe);
  // Every period to the fault recorded, the last with the safe commands.
  ASSERT_EQ(sink.rows(), 301u);
  for (std::size_t i = 0; i < sink.rows(); ++i) ASSERT_NEAR(sink.at(i, "t"), static_cast<double>(i) * kPeriod, 1e-9) << i;
  EXPECT_EQ(sink.at(300, "u1"), -0.2);
  EXPECT_EQ(sink.at(300, "u2"), 0.1);
  EXPECT_NE(sink.at(299, "u1"), -0.2);  // the controller was driving before
}

TEST_F(ComediLoop, AFailedSafeWriteAtActivationStopsTheRunBeforeAnyPeriod) {
  const RigConfig c = config();
  auto backend = make_comedi_backend(c.comedi, c.safe);
  backend->configure();
  fake_comedi_fail_writes(1, 1, EIO);
  try {
    backend->activate();
    FAIL() << "expected a refusal";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot set the valves safe at activation: " + std::string(std::strerror(EIO))),
              std::string::npos) << e.what();
  }
  EXPECT_EQ(fake_comedi_read_calls(), 0);
}

TEST_F(ComediLoop, AFailedSafeWriteAtTheEndIsReported) {
  struct Case {
    long failing;
    bool valves_safe;
    const char* says;
  };
  for (const Case& c : {Case{1, true, "at the end of the run (they were at deactivation)"},
                        Case{2, false, "at deactivation: the valves may be where the last command left them"}}) {
    SCOPED_TRACE(c.says);
    testing::StandInCard::SetUp();
    fake_comedi_fail_writes(402, c.failing, EIO);
    RecordingWriter sink(sample_columns(false), 1000);
    const LoopResult r = run(&sink);
    ASSERT_TRUE(r.aborted);
    EXPECT_EQ(r.trip.trip, Trip::write_error);
    EXPECT_EQ(r.valves_safe, c.valves_safe);
    EXPECT_EQ(r.reason.rfind("write-error: the safe values could not be written ", 0), 0u) << r.reason;
    EXPECT_NE(r.reason.find(c.says), std::string::npos) << r.reason;
    EXPECT_NE(r.reason.find(std::strerror(EIO)), std::string::npos) << r.reason;
    EXPECT_EQ(sink.rows(), 400u);  // every period ran
  }
}

TEST_F(ComediLoop, AFailedSafeWriteAfterATripIsAddedToItsReason) {
  fake_comedi_fail_reads(200, 1, EIO);            // read-error at t = 0.2 s
  fake_comedi_fail_writes(2 + 200, 10, EIO);      // and the card takes no write any more
  RecordingWriter sink(sample_columns(false), 1000);
  const LoopResult r = run(&sink);
  ASSERT_TRUE(r.aborted);
  EXPECT_EQ(r.trip.trip, Trip::read_error);
  EXPECT_FALSE(r.valves_safe);
  EXPECT_EQ(r.reason.rfind("read-error", 0), 0u) << r.reason;
  EXPECT_NE(r.reason.find("; then the safe values could not be written at deactivation"), std::string::npos) << r.reason;
}

// pneuforce deploy --rig comedi through the library, against a run database.
class ComediDeploy : public testing::StandInCard {
 protected:
  void SetUp() override {
    testing::StandInCard::SetUp();
    store_ = db::Store::open(dir_.path("runs.db"));
    std::ofstream(dir_.path("ref.csv")) << "t,f_ref\n0,100\n0.1,110\n0.2,100\n";
  }
  DeployOptions options() {
    DeployOptions o;
    o.controller = "pi";
    o.rig = "comedi";
    o.rig_config = rig_file();
    o.reference_csv = dir_.path("ref.csv");
    return o;
  }
  std::unique_ptr<db::Store> store_;
};

TEST_F(ComediDeploy, DryRunRecordsTheCalibratedSensorsWithTheValvesHeldSafe) {
  DeployOptions o = options();
  o.dry_run = true;
  o.pace = Pace::fast;
  const auto out = deploy(o, *store_, nullptr);
  ASSERT_EQ(out.size(), 1u);
  ASSERT_EQ(out[0].status, db::RunStatus::finished) << out[0].reason;
  EXPECT_EQ(out[0].backend, "comedi");
  const db::RigLog log = store_->samples(out[0].run_id);
  ASSERT_EQ(log.rows(), 300u);  // 0.2 s and two 0.05 s ramps
  for (std::size_t i = 0; i < log.rows(); ++i) {
    ASSERT_NEAR(log.column("f")[i], 100.0, 0.1) << i;
    ASSERT_NEAR(log.column("p1")[i], 3.01325e5, 100.0) << i;
    ASSERT_NEAR(log.column("x")[i], 0.045, 1e-5) << i;
    ASSERT_EQ(log.column("u1")[i], -0.2) << i;
    ASSERT_EQ(log.column("u2")[i], 0.1) << i;
  }
  // Nothing but the safe values ever reached the card.
  EXPECT_EQ(fake_comedi_output_min_code(1, 0), code_of(4.0, 0.0, 10.0));
  EXPECT_EQ(fake_comedi_output_max_code(1, 0), code_of(4.0, 0.0, 10.0));
  EXPECT_EQ(fake_comedi_output_min_code(1, 1), code_of(4.5, -10.0, 10.0));
  EXPECT_EQ(fake_comedi_output_max_code(1, 1), code_of(4.5, -10.0, 10.0));
  EXPECT_EQ(fake_comedi_open_handles(), 0);
  EXPECT_TRUE(store_->artifact(out[0].run_id, "rig.toml"));
}

TEST_F(ComediDeploy, AMisconfiguredCardIsRefusedBeforeAnyRunExists) {
  DeployOptions o = options();
  o.rig_config = rig_file(testing::edited(testing::comedi_rig_toml(device_), "[comedi.p1]\nchannel = 1",
                                          "[comedi.p1]\nchannel = 99"));
  try {
    deploy(o, *store_, nullptr);
    FAIL() << "expected a refusal";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("comedi.p1.channel = 99"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(store_->list_runs({}).empty());
  EXPECT_EQ(fake_comedi_write_calls(), 0);
}

// What the loop's thread is while it runs, seen from inside comedi_do_insnlist.
struct Inside {
  int policy = -1, priority = -1;
  long locked_kb = -1;
};

long vm_locked_kb() {
  std::FILE* f = std::fopen("/proc/self/status", "r");
  if (!f) return -1;
  char line[256];
  long kb = -1;
  while (std::fgets(line, sizeof line, f))
    if (std::sscanf(line, "VmLck: %ld kB", &kb) == 1) break;
  std::fclose(f);
  return kb;
}

void look_inside(long call, void* user) {
  if (call != 100) return;  // once, mid-run: one period pays for reading /proc
  auto* in = static_cast<Inside*>(user);
  in->policy = sched_getscheduler(0);
  sched_param p{};
  sched_getparam(0, &p);
  in->priority = p.sched_priority;
  in->locked_kb = vm_locked_kb();
}

bool may_use_fifo() {
  sched_param p{};
  p.sched_priority = 1;
  if (sched_setscheduler(0, SCHED_FIFO, &p) != 0) return false;
  p.sched_priority = 0;
  sched_setscheduler(0, SCHED_OTHER, &p);
  return true;
}

// A short real-time deployment (0.3 s of 1 ms periods that sleep between them: a SCHED_FIFO
// thread that cannot starve the machine's cores).
TEST_F(ComediDeploy, RealtimeDeploymentRunsUnderSchedFifoAtTheRigsPriorityWithMemoryLocked) {
  Inside inside;
  fake_comedi_set_read_hook(look_inside, &inside);
  DeployOptions o = options();
  o.pace = Pace::realtime;
  o.realtime_scheduling = true;
  const bool privileged = may_use_fifo();
  RecordProperty("privileged", privileged ? "yes" : "no");
  std::FILE* progress = std::tmpfile();
  const auto out = deploy(o, *store_, progress);
  ASSERT_EQ(out.size(), 1u);
  const DeploySummary& d = out[0];
  EXPECT_EQ(d.loop.timing.periods + d.loop.timing.missed_periods, 300);
  ASSERT_NE(inside.policy, -1) << "the hook never ran";
  EXPECT_EQ(sched_getscheduler(0), SCHED_OTHER);  // undone after the run
  if (privileged) {
    EXPECT_EQ(d.status, db::RunStatus::finished) << d.reason;
    EXPECT_TRUE(d.fifo);
    EXPECT_EQ(inside.policy, SCHED_FIFO);
    EXPECT_EQ(inside.priority, 67);  // rt_priority of the rig file
    EXPECT_TRUE(d.memory_locked);
#if defined(__SANITIZE_ADDRESS__)
    // ASan turns mlockall into a no-op (it would lock the shadow memory): the call succeeded,
    // the kernel has nothing locked.
    EXPECT_GE(inside.locked_kb, 0);
#else
    EXPECT_GT(inside.locked_kb, 1024) << "VmLck inside the loop";
#endif
    EXPECT_TRUE(d.warnings.empty());
  } else {
    EXPECT_FALSE(d.fifo);
    EXPECT_EQ(inside.policy, SCHED_OTHER);
    ASSERT_FALSE(d.warnings.empty());
    for (const auto& w : d.warnings) EXPECT_EQ(w.find('\n'), std::string::npos) << w;
    std::rewind(progress);
    char line[512] = {};
    std::size_t printed = 0;
    while (std::fgets(line, sizeof line, progress)) printed += std::string(line).rfind("deploy: warning: ", 0) == 0;
    EXPECT_EQ(printed, d.warnings.size());
  }
  std::fclose(progress);
  EXPECT_EQ(vm_locked_kb(), 0);  // munlockall after the run
}

}  // namespace
}  // namespace pneuforce::rig
