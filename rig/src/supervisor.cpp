#include "pneuforce/rig/supervisor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace pneuforce::rig {

namespace {
TripEvent event(Trip trip, unsigned sensor, double value, double limit, double t_s) {
  return TripEvent{trip, sensor, value, limit, t_s};
}

const char* sensor_name(unsigned bit) {
  switch (bit) {
    case kForceBit:
      return "f";
    case kP1Bit:
      return "p1";
    case kP2Bit:
      return "p2";
    case kPositionBit:
      return "x";
    case kSupplyBit:
      return "ps";
    default:
      return "sensor";
  }
}

unsigned first_bit(unsigned mask) {
  for (unsigned bit = 1; bit != 0; bit <<= 1)
    if (mask & bit) return bit;
  return 0;
}
}  // namespace

const char* trip_name(Trip trip) {
  switch (trip) {
    case Trip::none:
      return "none";
    case Trip::force_high:
      return "force-high";
    case Trip::force_low:
      return "force-low";
    case Trip::p1_high:
      return "p1-high";
    case Trip::p2_high:
      return "p2-high";
    case Trip::sensor_nan:
      return "sensor-nan";
    case Trip::sensor_frozen:
      return "sensor-frozen";
    case Trip::sensor_saturated:
      return "sensor-saturated";
    case Trip::supply_loss:
      return "supply-loss";
    case Trip::valve_stuck:
      return "valve-stuck";
    case Trip::overruns:
      return "overruns";
    case Trip::command_nan:
      return "command-nan";
    case Trip::read_error:
      return "read-error";
    case Trip::write_error:
      return "write-error";
    case Trip::exception:
      return "exception";
    case Trip::sigint:
      return "SIGINT";
    case Trip::sigterm:
      return "SIGTERM";
  }
  return "?";
}

std::string describe(const TripEvent& e, const char* backend_error) {
  char text[256];
  const char* name = trip_name(e.trip);
  const char* sensor = sensor_name(e.sensor);
  switch (e.trip) {
    case Trip::none:
      return "";
    case Trip::force_high:
    case Trip::force_low:
      std::snprintf(text, sizeof text, "%s: f = %.1f N beyond its limit %.1f N at t = %.3f s", name, e.value, e.limit,
                    e.t_s);
      break;
    case Trip::p1_high:
    case Trip::p2_high:
      std::snprintf(text, sizeof text, "%s: %s = %.0f Pa over its limit %.0f Pa at t = %.3f s", name,
                    e.trip == Trip::p1_high ? "p1" : "p2", e.value, e.limit, e.t_s);
      break;
    case Trip::sensor_nan:
      std::snprintf(text, sizeof text, "%s: %s read NaN at t = %.3f s", name, sensor, e.t_s);
      break;
    case Trip::sensor_frozen:
      std::snprintf(text, sizeof text, "%s: %s stuck at %.6g for %.0f periods at t = %.3f s", name, sensor, e.value,
                    e.limit, e.t_s);
      break;
    case Trip::sensor_saturated:
      std::snprintf(text, sizeof text, "%s: %s converter at its rail (%.6g) at t = %.3f s", name, sensor, e.value,
                    e.t_s);
      break;
    case Trip::supply_loss:
      std::snprintf(text, sizeof text, "%s: supply pressure %.0f Pa below %.0f Pa at t = %.3f s", name, e.value,
                    e.limit, e.t_s);
      break;
    case Trip::valve_stuck:
      std::snprintf(text, sizeof text, "%s: valve %u moved its chamber by %.0f Pa (need %.0f Pa) at t = %.3f s", name,
                    e.sensor, e.value, e.limit, e.t_s);
      break;
    case Trip::overruns:
      std::snprintf(text, sizeof text, "%s: %.0f consecutive overruns (limit %.0f) at t = %.3f s", name, e.value,
                    e.limit, e.t_s);
      break;
    case Trip::command_nan:
      std::snprintf(text, sizeof text, "%s: the controller commanded a non-finite u%u at t = %.3f s", name, e.sensor,
                    e.t_s);
      break;
    case Trip::read_error:
    case Trip::write_error:
    case Trip::exception:
      std::snprintf(text, sizeof text, "%s: %s at t = %.3f s", name,
                    backend_error && *backend_error ? backend_error : "backend failed", e.t_s);
      break;
    case Trip::sigint:
    case Trip::sigterm:
      std::snprintf(text, sizeof text, "%s: stopped by signal at t = %.3f s", name, e.t_s);
      break;
  }
  return text;
}

Supervisor::Supervisor(const Limits& limits, double period_s, bool supply_measured)
    : limits_(limits), period_s_(period_s), supply_measured_(supply_measured) {}

void Supervisor::reset(const RigCommand& start) {
  last_ = start;
  for (auto& f : frozen_) f = Frozen{};
  for (auto& v : valve_) v = ValveWindow{};
  collapsed_periods_ = 0;
  first_ = true;
}

bool Supervisor::frozen(Frozen& f, double value) const noexcept {
  if (!first_ && value == f.last) {
    ++f.repeats;
  } else {
    f.repeats = 1;
    f.last = value;
  }
  return limits_.frozen_periods > 0 && f.repeats >= limits_.frozen_periods;
}

TripEvent Supervisor::check_sample(const RigSample& s) noexcept {
  const double t = s.t;
  const double channels[4] = {s.f, s.p1, s.p2, s.x};
  const unsigned bits[4] = {kForceBit, kP1Bit, kP2Bit, kPositionBit};
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(channels[i])) return event(Trip::sensor_nan, bits[i], channels[i], 0.0, t);
  if (supply_measured_ && !std::isfinite(s.ps)) return event(Trip::sensor_nan, kSupplyBit, s.ps, 0.0, t);
  if (s.saturated) {
    const unsigned bit = first_bit(s.saturated);
    const double value = bit == kForceBit      ? s.f
                         : bit == kP1Bit       ? s.p1
                         : bit == kP2Bit       ? s.p2
                         : bit == kPositionBit ? s.x
                                               : s.ps;
    return event(Trip::sensor_saturated, bit, value, 0.0, t);
  }
  if (s.f > limits_.force_max_n) return event(Trip::force_high, kForceBit, s.f, limits_.force_max_n, t);
  if (s.f < limits_.force_min_n) return event(Trip::force_low, kForceBit, s.f, limits_.force_min_n, t);
  if (s.p1 > limits_.p1_max_pa) return event(Trip::p1_high, kP1Bit, s.p1, limits_.p1_max_pa, t);
  if (s.p2 > limits_.p2_max_pa) return event(Trip::p2_high, kP2Bit, s.p2, limits_.p2_max_pa, t);
  const double frozen_limit = limits_.frozen_periods;
  const bool f_frozen = frozen(frozen_[0], s.f);
  const bool p1_frozen = frozen(frozen_[1], s.p1);
  const bool p2_frozen = frozen(frozen_[2], s.p2);
  first_ = false;
  if (f_frozen) return event(Trip::sensor_frozen, kForceBit, s.f, frozen_limit, t);
  if (p1_frozen) return event(Trip::sensor_frozen, kP1Bit, s.p1, frozen_limit, t);
  if (p2_frozen) return event(Trip::sensor_frozen, kP2Bit, s.p2, frozen_limit, t);
  if (supply_measured_) {
    if (s.ps < limits_.supply_min_pa) return event(Trip::supply_loss, kSupplyBit, s.ps, limits_.supply_min_pa, t);
  } else if (limits_.collapse_periods > 0) {
    // Without a supply sensor, both chambers draining together is what a lost supply looks like.
    collapsed_periods_ = std::max(s.p1, s.p2) < limits_.collapse_pa ? collapsed_periods_ + 1 : 0;
    if (collapsed_periods_ >= limits_.collapse_periods)
      return event(Trip::supply_loss, kP1Bit | kP2Bit, std::max(s.p1, s.p2), limits_.collapse_pa, t);
  }
  return {};
}

TripEvent Supervisor::limit_command(RigCommand* c, double t_s) noexcept {
  if (!std::isfinite(c->u1)) return event(Trip::command_nan, 1, c->u1, 0.0, t_s);
  if (!std::isfinite(c->u2)) return event(Trip::command_nan, 2, c->u2, 0.0, t_s);
  c->u1 = std::clamp(c->u1, -1.0, 1.0);
  c->u2 = std::clamp(c->u2, -1.0, 1.0);
  if (limits_.command_rate_per_s > 0.0) {
    const double step = limits_.command_rate_per_s * period_s_;
    c->u1 = last_.u1 + std::clamp(c->u1 - last_.u1, -step, step);
    c->u2 = last_.u2 + std::clamp(c->u2 - last_.u2, -step, step);
  }
  last_ = *c;
  return {};
}

bool Supervisor::near_end(double p, int sign) const noexcept {
  return sign > 0 ? p >= limits_.supply_nominal_pa - limits_.valve_check_headroom_pa
                  : p <= limits_.ambient_pa + limits_.valve_check_headroom_pa;
}

TripEvent Supervisor::check_valve(ValveWindow& w, unsigned valve, double u, double p, double t_s) const noexcept {
  if (limits_.valve_check_periods <= 0 || std::abs(u) < limits_.valve_check_command) {
    w.periods = 0;
    return {};
  }
  const int sign = u > 0.0 ? 1 : -1;
  if (w.periods == 0 || sign != w.sign) {
    w = ValveWindow{sign, 1, p};
    return {};
  }
  if (++w.periods < limits_.valve_check_periods) return {};
  const double moved = sign * (p - w.p_start);
  w.periods = 0;  // next window
  if (moved < limits_.valve_check_min_dp_pa && !near_end(p, sign))
    return event(Trip::valve_stuck, valve, moved, limits_.valve_check_min_dp_pa, t_s);
  return {};
}

TripEvent Supervisor::check_valves(const RigSample& s, const RigCommand& written) noexcept {
  if (TripEvent e = check_valve(valve_[0], 1, written.u1, s.p1, s.t)) return e;
  return check_valve(valve_[1], 2, written.u2, s.p2, s.t);
}

TripEvent Supervisor::check_overruns(int consecutive, double t_s) const noexcept {
  if (limits_.max_consecutive_overruns > 0 && consecutive >= limits_.max_consecutive_overruns)
    return event(Trip::overruns, 0, consecutive, limits_.max_consecutive_overruns, t_s);
  return {};
}

}  // namespace pneuforce::rig
