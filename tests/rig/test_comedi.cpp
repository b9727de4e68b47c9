// The Comedi backend, unchanged, against the stand-in comedilib (tests/support/fake_comedi):
// configure against the channel map, refusals that name the rig file's key, reads and writes
// through the calibration, converter rails, and what a failed write does.
#include <dlfcn.h>
#include <gtest/gtest.h>

#include <cerrno>
#include <cstring>

#include "comedi_rig.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/rig/comedi_backend.hpp"
#include "pneuforce/rig/supervisor.hpp"

namespace pneuforce::rig {
namespace {

using testing::code_of;
using testing::edited;

class ComediBackendTest : public testing::StandInCard {
 protected:
  std::unique_ptr<Backend> backend(const RigConfig& c) { return make_comedi_backend(c.comedi, c.safe); }
  std::string refusal(const std::string& text) {
    auto b = backend(config(text));
    try {
      b->configure();
    } catch (const InputError& e) {
      return e.what();
    }
    return "(configured)";
  }
};

TEST(ComediStandIn, IsTheComedilibTheBackendCalls) {
  // If libcomedi came first, the backend would open /dev/comedi* and these tests would test
  // nothing: the symbol the backend binds to must live in the stand-in.
  Dl_info info{};
  void* symbol = dlsym(RTLD_DEFAULT, "comedi_open");
  ASSERT_NE(symbol, nullptr);
  ASSERT_NE(dladdr(symbol, &info), 0);
  EXPECT_NE(std::strstr(info.dli_fname, "libpneuforce_fake_comedi"), nullptr) << info.dli_fname;
}

TEST_F(ComediBackendTest, ConfiguresAgainstTheChannelMapAndSetsTheValvesSafe) {
  auto b = backend(config());
  b->configure();
  EXPECT_EQ(fake_comedi_open_handles(), 1);
  EXPECT_FALSE(b->measures_supply());
  // u1_safe = -0.2: 4 V on [0, 10] V; u2_safe = 0.1: 4.5 V (10 V at -1, 0 V at +1) on [-10, 10] V.
  EXPECT_EQ(fake_comedi_write_calls(), 1);
  EXPECT_EQ(fake_comedi_output_code(1, 0), code_of(4.0, 0.0, 10.0));
  EXPECT_EQ(fake_comedi_output_code(1, 1), code_of(4.5, -10.0, 10.0));
  b->activate();
  EXPECT_EQ(fake_comedi_write_calls(), 2);
  EXPECT_TRUE(b->deactivate());
  EXPECT_EQ(fake_comedi_open_handles(), 0);
  EXPECT_TRUE(b->deactivate());  // twice is harmless
  EXPECT_EQ(fake_comedi_write_calls(), 3);
}

TEST_F(ComediBackendTest, ASupplySensorIsReadWhenWired) {
  fake_comedi_set_input_volts(0, 4, 5.0, 0);
  const std::string text = testing::comedi_rig_toml(device_) +
                           "[comedi.ps]\nchannel = 4\nrange = 1\nunit_per_volt = 1.0e5\noffset = 101325.0\n";
  auto b = backend(config(text));
  b->configure();
  EXPECT_TRUE(b->measures_supply());
  RigSample s;
  ASSERT_EQ(b->read(0.0, &s), IoStatus::ok);
  EXPECT_NEAR(s.ps, 5.0e5 + 101325.0, 1e5 * 10.0 / 65535);
}

TEST_F(ComediBackendTest, AWrongSubdeviceChannelOrRangeIsRefusedWithTheRigFilesKey) {
  const std::string base = testing::comedi_rig_toml(device_);
  struct Case {
    std::string from, to, key, says;
  };
  const Case cases[] = {
      {"[comedi.f]\nsubdevice = 0", "[comedi.f]\nsubdevice = 1", "comedi.f.subdevice = 1",
       "is an analog output subdevice, expected an analog input"},
      {"[comedi.f]\nsubdevice = 0", "[comedi.f]\nsubdevice = 3", "comedi.f.subdevice = 3", "has no such subdevice"},
      {"[comedi.p1]\nchannel = 1", "[comedi.p1]\nchannel = 16", "comedi.p1.channel = 16", "has 16 channels (0 to 15)"},
      {"[comedi.x]\nchannel = 3\nrange = 1", "[comedi.x]\nchannel = 3\nrange = 3", "comedi.x.range = 3",
       "has 3 ranges (0 to 2)"},
      {"[comedi.u1]\nsubdevice = 1", "[comedi.u1]\nsubdevice = 0", "comedi.u1.subdevice = 0",
       "is an analog input subdevice, expected an analog output"},
      {"[comedi.u1]\nsubdevice = 1", "[comedi.u1]\nsubdevice = 2", "comedi.u1.subdevice = 2",
       "is a digital I/O subdevice, expected an analog output"},
      {"[comedi.u2]\nsubdevice = 1\nchannel = 1", "[comedi.u2]\nsubdevice = 1\nchannel = 2", "comedi.u2.channel = 2",
       "has 2 channels (0 to 1)"},
      {"[comedi.u2]\nsubdevice = 1\nchannel = 1\nrange = 1", "[comedi.u2]\nsubdevice = 1\nchannel = 1\nrange = 2",
       "comedi.u2.range = 2", "has 2 ranges (0 to 1)"},
      // u1 on [0, 10] V with +1 at 12 V: the map leaves the card's output range.
      {"volts_at_plus1 = 10.0", "volts_at_plus1 = 12.0", "comedi.u1: 12.000000 V (u = 1.000000",
       "outside the output range [0.000000, 10.000000] V"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.to);
    fake_comedi_reset();
    const std::string why = refusal(edited(base, c.from, c.to));
    EXPECT_EQ(why.rfind(dir_.path("rig.toml") + ": " + c.key, 0), 0u) << why;
    EXPECT_NE(why.find(c.says), std::string::npos) << why;
    EXPECT_EQ(why.find('\n'), std::string::npos) << why;
    EXPECT_EQ(fake_comedi_open_handles(), 0);  // the refused backend closed the card
  }
  // A card whose output range is narrower than the valve's map.
  fake_comedi_reset();
  const comedi_range narrow[] = {{4.5, 10.0, UNIT_volt}};
  fake_comedi_set_ranges(1, narrow, 1);
  const std::string why = refusal(base);
  EXPECT_NE(why.find("comedi.u1: 0.000000 V (u = -1.000000"), std::string::npos) << why;
  EXPECT_NE(why.find("outside the output range [4.500000, 10.000000] V"), std::string::npos) << why;
}

TEST_F(ComediBackendTest, AMissingDeviceIsRefusedNamingTheFileAndKey) {
  const std::string why = refusal(edited(testing::comedi_rig_toml(device_), device_, device_ + "-absent"));
  EXPECT_NE(why.find(device_ + "-absent"), std::string::npos) << why;
  EXPECT_NE(why.find("comedi.device"), std::string::npos) << why;
  EXPECT_NE(why.find("not found"), std::string::npos) << why;
  fake_comedi_fail_open(EACCES);
  const std::string denied = refusal(testing::comedi_rig_toml(device_));
  EXPECT_NE(denied.find(std::strerror(EACCES)), std::string::npos) << denied;
}

TEST_F(ComediBackendTest, ReadsAndWritesThroughTheCalibration) {
  fake_comedi_set_input_volts(0, 0, -0.4, 0);   // -20 N on the bipolar range
  fake_comedi_set_input_volts(0, 1, 2.5, 0);    // 2.5 bar gauge
  fake_comedi_set_input_volts(0, 2, 6.0, 0);
  fake_comedi_set_input_volts(0, 3, 4.5, 0);    // 45 mm
  auto b = backend(config());
  b->configure();
  b->activate();
  RigSample s;
  ASSERT_EQ(b->read(0.25, &s), IoStatus::ok);
  const double lsb_bipolar = 20.0 / 65535, lsb_unipolar = 10.0 / 65535;
  EXPECT_EQ(s.t, 0.25);
  EXPECT_NEAR(s.f, -20.0, 50.0 * lsb_bipolar);
  EXPECT_NEAR(s.p1, 2.5e5 + 101325.0, 1e5 * lsb_unipolar);
  EXPECT_NEAR(s.p2, 6.0e5 + 101325.0, 1e5 * lsb_unipolar);
  EXPECT_NEAR(s.x, 0.045, 0.01 * lsb_unipolar);
  EXPECT_TRUE(std::isnan(s.ps));
  EXPECT_TRUE(std::isnan(s.f_true));
  EXPECT_EQ(s.saturated, 0u);
  struct Out {
    RigCommand u;
    double v1, v2;
  };
  // u1: volts = 5 (u + 1); u2: volts = 5 (1 - u).
  for (const Out& o : {Out{{0.5, 0.5}, 7.5, 2.5}, Out{{-1.0, 1.0}, 0.0, 0.0}, Out{{1.0, -1.0}, 10.0, 10.0},
                       Out{{1.7, -3.0}, 10.0, 10.0}}) {  // clamped to [-1, 1] first
    ASSERT_EQ(b->write(0.25, o.u), IoStatus::ok);
    EXPECT_NEAR(fake_comedi_output_volts(1, 0), o.v1, lsb_unipolar) << o.u.u1;
    EXPECT_NEAR(fake_comedi_output_volts(1, 1), o.v2, lsb_bipolar) << o.u.u2;
  }
  EXPECT_EQ(fake_comedi_output_code(1, 0), 65535u);
  EXPECT_TRUE(b->deactivate());
  EXPECT_EQ(fake_comedi_output_code(1, 0), code_of(4.0, 0.0, 10.0));  // safe again
}

// Force and pressures at a rail: the value is beyond the converter, the supervisor trips.
TEST_F(ComediBackendTest, ForceOrPressureAtARailTripsSensorSaturated) {
  auto b = backend(config());
  b->configure();
  b->activate();
  struct Case {
    unsigned channel;
    lsampl_t code;
    unsigned bit;
    const char* name;
  };
  for (const Case& c : {Case{0, 65535, kForceBit, "f"}, Case{0, 0, kForceBit, "f"}, Case{1, 65535, kP1Bit, "p1"},
                        Case{2, 0, kP2Bit, "p2"}}) {
    SCOPED_TRACE(std::string(c.name) + " at " + std::to_string(c.code));
    middle_inputs();
    fake_comedi_set_input_code(0, c.channel, c.code);
    RigSample s;
    ASSERT_EQ(b->read(0.1, &s), IoStatus::ok);
    EXPECT_EQ(s.saturated, c.bit);
    Supervisor supervisor(Limits{}, 1e-3, false);
    supervisor.reset(RigCommand{});
    const TripEvent trip = supervisor.check_sample(s);
    EXPECT_EQ(trip.trip, Trip::sensor_saturated);
    EXPECT_NE(describe(trip).find(std::string(c.name) + " converter at its rail"), std::string::npos) << describe(trip);
  }
}

// The position sensor spans the stroke: a rail is the cylinder's end, a fault only if configured.
TEST_F(ComediBackendTest, PositionAtARailIsTheStrokesEndUnlessTheRigFileSaysOtherwise) {
  for (const bool configured : {false, true}) {
    SCOPED_TRACE(configured ? "rail_is_fault = true" : "default");
    const std::string base = testing::comedi_rig_toml(device_);
    const RigConfig c = config(configured ? edited(base, "unit_per_volt = 0.01", "unit_per_volt = 0.01\nrail_is_fault = true") : base);
    EXPECT_EQ(c.comedi.x.rail_is_fault, configured);
    auto b = backend(c);
    b->configure();
    for (const lsampl_t code : {lsampl_t{0}, lsampl_t{65535}}) {
      fake_comedi_set_input_code(0, 3, code);
      RigSample s;
      ASSERT_EQ(b->read(0.1, &s), IoStatus::ok);
      EXPECT_EQ(s.saturated, configured ? unsigned{kPositionBit} : 0u) << code;
      EXPECT_NEAR(s.x, code == 0 ? 0.0 : 0.1, 1e-9);
      Supervisor supervisor(Limits{}, 1e-3, false);
      supervisor.reset(RigCommand{});
      EXPECT_EQ(supervisor.check_sample(s).trip, configured ? Trip::sensor_saturated : Trip::none);
    }
  }
  // Only the position may say so: force and pressure rails always trip.
  try {
    config(edited(testing::comedi_rig_toml(device_), "unit_per_volt = 50.0", "unit_per_volt = 50.0\nrail_is_fault = false"));
    FAIL() << "expected a refusal";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rail_is_fault"), std::string::npos) << e.what();
  }
}

TEST_F(ComediBackendTest, AFailedReadOrWriteSaysWhy) {
  auto b = backend(config());
  b->configure();
  b->activate();
  fake_comedi_fail_reads(fake_comedi_read_calls(), 1, EIO);
  RigSample s;
  EXPECT_EQ(b->read(0.0, &s), IoStatus::error);
  EXPECT_STREQ(b->last_error(), std::strerror(EIO));
  EXPECT_EQ(b->read(0.0, &s), IoStatus::ok);  // one transient failure
  fake_comedi_fail_writes(fake_comedi_write_calls(), 1, ETIMEDOUT);
  const lsampl_t before = fake_comedi_output_code(1, 0);
  EXPECT_EQ(b->write(0.0, RigCommand{1.0, 1.0}), IoStatus::error);
  EXPECT_STREQ(b->last_error(), std::strerror(ETIMEDOUT));
  EXPECT_EQ(fake_comedi_output_code(1, 0), before);  // nothing reached the card
}

}  // namespace
}  // namespace pneuforce::rig
