#pragma once
// A rig file for the stand-in comedilib's default card (tests/support/fake_comedi/fake_comedi.h)
// and a fixture that resets the card, makes a device file the backend's access() check finds and
// sets every input to a plausible, never repeating reading.
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "deploy_test_util.hpp"
#include "fake_comedi.h"
#include "pneuforce/rig/rig_config.hpp"

namespace pneuforce::rig::testing {

// f: +-10 V range, 50 N/V; p1, p2: 0-10 V, 1 bar/V + ambient; x: 0-10 V over 100 mm;
// u1: 0-10 V over [-1, 1]; u2 the other way round (10 V at -1) on the +-10 V range.
inline std::string comedi_rig_toml(const std::string& device) {
  return R"(name = "stand-in"
backend = "comedi"
period_s = 0.001
rt_priority = 67
[valves]
u1_safe = -0.2
u2_safe = 0.1
[ramp]
in_s = 0.05
out_s = 0.05
[comedi]
device = ")" + device + R"("
[comedi.f]
subdevice = 0
channel = 0
range = 0
aref = "diff"
unit_per_volt = 50.0
[comedi.p1]
channel = 1
range = 1
unit_per_volt = 1.0e5
offset = 101325.0
[comedi.p2]
channel = 2
range = 1
unit_per_volt = 1.0e5
offset = 101325.0
[comedi.x]
channel = 3
range = 1
unit_per_volt = 0.01
[comedi.u1]
subdevice = 1
channel = 0
range = 0
volts_at_minus1 = 0.0
volts_at_plus1 = 10.0
[comedi.u2]
subdevice = 1
channel = 1
range = 1
volts_at_minus1 = 10.0
volts_at_plus1 = 0.0
)";
}

// One text edit of the rig file; the pattern must be there.
inline std::string edited(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at == std::string::npos) throw std::runtime_error("no '" + from + "' in the rig file");
  return text.replace(at, from.size(), to);
}

class StandInCard : public ::testing::Test {
 protected:
  void SetUp() override {
    fake_comedi_reset();
    device_ = dir_.write("comedi0", "");
    middle_inputs();
  }
  static void middle_inputs() {
    fake_comedi_set_input_volts(0, 0, 2.0, 2);   // f = 100 N
    fake_comedi_set_input_volts(0, 1, 2.0, 2);   // p1 = 3.01 bar abs
    fake_comedi_set_input_volts(0, 2, 1.8, 2);   // p2 = 2.81 bar abs
    fake_comedi_set_input_volts(0, 3, 4.5, 2);   // x = 45 mm
  }
  void TearDown() override { fake_comedi_set_read_hook(nullptr, nullptr); }
  std::string rig_file(const std::string& text) const { return dir_.write("rig.toml", text); }
  std::string rig_file() const { return rig_file(comedi_rig_toml(device_)); }
  RigConfig config(const std::string& text) const { return load_rig_config(rig_file(text)); }
  RigConfig config() const { return load_rig_config(rig_file()); }

  TempDir dir_;
  std::string device_;
};

// comedi_from_phys of the stand-in (and comedilib): nearest code, clamped.
inline lsampl_t code_of(double volts, double min_v, double max_v, lsampl_t maxdata = 65535) {
  comedi_range r{min_v, max_v, UNIT_volt};
  return comedi_from_phys(volts, &r, maxdata);
}

}  // namespace pneuforce::rig::testing
