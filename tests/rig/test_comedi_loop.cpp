// The real-time loop on the Comedi backend against the stand-in comedilib: a healthy run ends
// safe, a failed write goes safe in that period, a failed safe write is reported. The dry run,
// the refused card and the real-time deployment end to end are in
// tests/workflow/comedi_deploy_test.cpp (deploy's storage lives in workflow/).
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
  for (std::size_t i = 0; i < sink.rows(); ++i)
    ASSERT_NEAR(sink.at(i, "t"), static_cast<double>(i) * kPeriod, 1e-9) << i;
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
    EXPECT_NE(
        std::string(e.what()).find("cannot set the valves safe at activation: " + std::string(std::strerror(EIO))),
        std::string::npos)
        << e.what();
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
  fake_comedi_fail_reads(200, 1, EIO);        // read-error at t = 0.2 s
  fake_comedi_fail_writes(2 + 200, 10, EIO);  // and the card takes no write any more
  RecordingWriter sink(sample_columns(false), 1000);
  const LoopResult r = run(&sink);
  ASSERT_TRUE(r.aborted);
  EXPECT_EQ(r.trip.trip, Trip::read_error);
  EXPECT_FALSE(r.valves_safe);
  EXPECT_EQ(r.reason.rfind("read-error", 0), 0u) << r.reason;
  EXPECT_NE(r.reason.find("; then the safe values could not be written at deactivation"), std::string::npos)
      << r.reason;
}

}  // namespace
}  // namespace pneuforce::rig
