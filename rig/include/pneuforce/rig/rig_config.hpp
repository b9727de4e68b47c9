#pragma once
// One rig's configuration, read from a rig TOML file (docs/rig.md has a commented example):
// which backend, the control period, the valves' safe commands, the ramps, the safety limits
// and the backend's own section (the simulated rig's seed and plant, or the Comedi channel map
// and calibration). Unknown keys are refused with file, line, column and key.
#include <cstdint>
#include <string>

#include "pneuforce/rig/backend.hpp"

namespace pneuforce::rig {

// The supervisor's trip limits ([limits]). A limit of 0 periods switches that check off.
struct Limits {
  double force_min_n = -20.0;  // below: the sensor or the contact is lost
  double force_max_n = 400.0;
  double p1_max_pa = 7.5e5;
  double p2_max_pa = 7.5e5;
  double command_rate_per_s = 1000.0;  // max |du/dt| of each command (rate limit, not a trip)
  int frozen_periods = 50;             // force or a pressure repeating one value this long
  double supply_min_pa = 4.5e5;        // measured supply below this: supply lost
  double collapse_pa = 1.5e5;          // both chambers below this (supply not measured) ...
  int collapse_periods = 20;           // ... for this many periods: supply lost
  int max_consecutive_overruns = 10;
  // A valve commanded past valve_check_command for valve_check_periods must move its chamber
  // pressure by valve_check_min_dp_pa the commanded way, unless the chamber is already within
  // valve_check_headroom_pa of supply (filling) or ambient (exhausting).
  double valve_check_command = 0.5;
  int valve_check_periods = 150;
  double valve_check_min_dp_pa = 5.0e3;
  double valve_check_headroom_pa = 5.0e4;
  double supply_nominal_pa = 6.0e5;
  double ambient_pa = 101325.0;
  // A reference must stay this far inside [force_min_n, force_max_n] to be deployed.
  double reference_margin_n = 10.0;

  bool IsValid(std::string* error) const;
};

struct SensorChannel {
  bool present = false;
  int subdevice = 0, channel = 0, range = 0;
  int aref = 0;                // AREF_GROUND, AREF_COMMON, AREF_DIFF or AREF_OTHER
  double unit_per_volt = 1.0;  // SI value = unit_per_volt * volts + offset
  double offset = 0.0;
  // Whether the converter at a rail (raw code 0 or maxdata) trips sensor-saturated: always for
  // force and pressures; for the position only with [comedi.x] rail_is_fault = true, since a
  // potentiometer over the stroke reads a rail at the cylinder's ends.
  bool rail_is_fault = true;
};

struct ValveChannel {
  int subdevice = 1, channel = 0, range = 0;
  int aref = 0;
  double volts_at_minus1 = 0.0;  // volts = linear map of the command u in [-1, 1]
  double volts_at_plus1 = 10.0;
};

struct ComediConfig {
  std::string source = "(rig file)";  // the rig file, for messages that name its keys
  std::string device = "/dev/comedi0";
  SensorChannel f, p1, p2, ps;  // ps optional
  SensorChannel x{.rail_is_fault = false};
  ValveChannel u1, u2;
};

struct SimConfig {
  std::uint64_t seed = 1;
  bool ideal = false;
  std::string plant_toml;       // parameters over simulated_rig_params(); "" = nominal
  std::string named_rig;        // plant::sim_rig_params(name) under plant_toml; "" = default
  bool measure_supply = false;  // report ps (the supply) like a rig with a supply sensor
};

struct RigConfig {
  std::string source = "(built-in simulated rig)";
  std::string name = "reference-sim";
  std::string backend = "sim";
  double period_s = 1.0e-3;
  int rt_priority = 80;       // SCHED_FIFO priority when permitted
  RigCommand safe{0.0, 0.0};  // [valves] u1_safe, u2_safe: both valves closed
  double ramp_in_s = 0.5, ramp_out_s = 0.5;
  Limits limits;
  SimConfig sim;
  ComediConfig comedi;

  bool IsValid(std::string* error) const;
};

RigConfig default_sim_rig_config();
RigConfig load_rig_config(const std::string& path);
RigConfig rig_config_from_string(const std::string& text, const std::string& source);

}  // namespace pneuforce::rig
