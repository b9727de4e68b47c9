#pragma once
// The safety supervisor: every period it checks the readings against the rig's limits,
// rate-limits the commands on their way to the valves and watches that each valve moves its
// chamber pressure the way it is told. A trip is reported as a TripEvent; the loop then sets
// both valves safe in the same period and ends the run aborted (it latches: nothing restarts).
// Nothing here allocates or throws.
#include <string>

#include "pneuforce/rig/backend.hpp"
#include "pneuforce/rig/rig_config.hpp"

namespace pneuforce::rig {

enum class Trip {
  none,
  force_high,
  force_low,
  p1_high,
  p2_high,
  sensor_nan,
  sensor_frozen,
  sensor_saturated,
  supply_loss,
  valve_stuck,
  overruns,
  command_nan,
  read_error,
  write_error,
  exception,
  sigint,
  sigterm,
};

struct TripEvent {
  Trip trip = Trip::none;
  unsigned sensor = 0;  // SensorBit of the sensor at fault, or the valve number (1, 2)
  double value = 0.0;   // the offending value (reading, command, overrun count)
  double limit = 0.0;   // the limit it broke
  double t_s = 0.0;     // period in which it tripped
  explicit operator bool() const { return trip != Trip::none; }
};

const char* trip_name(Trip trip);  // "force-high", "sensor-frozen", ... (stable: stored)
// One line for the run's status reason, e.g. "force-high: f = 512.3 N over 400 N at t = 1.234 s".
std::string describe(const TripEvent& event, const char* backend_error = "");

class Supervisor {
 public:
  Supervisor(const Limits& limits, double period_s, bool supply_measured);

  // Before the first period: the commands start from `start` (normally the safe values).
  void reset(const RigCommand& start);
  TripEvent check_sample(const RigSample& s) noexcept;
  // Refuses a non-finite command, then clamps to [-1, 1] and to the rate limit.
  TripEvent limit_command(RigCommand* command, double t_s) noexcept;
  // After the command is written: does each valve move its chamber the commanded way?
  TripEvent check_valves(const RigSample& s, const RigCommand& written) noexcept;
  TripEvent check_overruns(int consecutive_overruns, double t_s) const noexcept;

 private:
  struct Frozen {
    double last = 0.0;
    int repeats = 0;
  };
  struct ValveWindow {
    int sign = 0, periods = 0;
    double p_start = 0.0;
  };
  bool frozen(Frozen& f, double value) const noexcept;
  TripEvent check_valve(ValveWindow& w, unsigned valve, double u, double p, double t_s) const noexcept;
  bool near_end(double p, int sign) const noexcept;

  Limits limits_;
  double period_s_;
  bool supply_measured_;
  RigCommand last_{};
  Frozen frozen_[3];  // f, p1, p2
  int collapsed_periods_ = 0;
  ValveWindow valve_[2];
  bool first_ = true;
};

}  // namespace pneuforce::rig
