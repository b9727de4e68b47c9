#pragma once
// Wraps any backend and injects one fault from a given time on, so that the supervisor's
// trips can be proven on the simulated rig as well as on scripts. Faults change what the
// loop reads (frozen, NaN, spike, over-pressure, supply loss), what the valves do (stuck) or
// how the backend answers (read/write error, a slow period that makes the loop overrun).
#include <string>

#include "pneuforce/rig/backend.hpp"

namespace pneuforce::rig {

enum class FaultKind {
  none,
  frozen_force,    // the force reading stays at its value at start_s
  nan_force,       // the force reads NaN
  force_spike,     // the force reads `value` N for duration_s
  pressure_over,   // p1 reads `value` Pa
  supply_loss,     // ps (when measured) drops to ambient; p1, p2 decay to ambient (20 ms)
  stuck_valve,     // valve 1 stays at `value` whatever it is told
  read_error,      // read() answers error
  write_error,     // write() answers error
  compute_delay,   // each period from start_s for duration_s takes `value` s longer
};

struct Fault {
  FaultKind kind = FaultKind::none;
  double start_s = 0.0;
  double duration_s = 1.0e9;
  double value = 0.0;
};

// "frozen-force", "nan-force", ... (the names tests and docs use).
const char* fault_name(FaultKind kind);

class FaultInjector final : public Backend {
 public:
  FaultInjector(Backend& inner, const Fault& fault) : inner_(inner), fault_(fault) {}
  const char* name() const noexcept override { return inner_.name(); }
  void configure() override { inner_.configure(); }
  void activate() override;
  IoStatus read(double t_s, RigSample* sample) noexcept override;
  IoStatus write(double t_s, const RigCommand& command) noexcept override;
  bool deactivate() noexcept override { return inner_.deactivate(); }
  bool measures_supply() const noexcept override { return inner_.measures_supply(); }
  double air_used_kg() const noexcept override { return inner_.air_used_kg(); }
  const char* last_error() const noexcept override;

  // The first period (its t) in which the fault acted; NaN before.
  double fault_started_s() const { return started_s_; }

 private:
  bool active(double t_s) const { return t_s >= fault_.start_s && t_s < fault_.start_s + fault_.duration_s; }
  Backend& inner_;
  Fault fault_;
  double frozen_f_ = 0.0, started_s_ = 0.0;
  double decay_ = 1.0;
  bool started_ = false, error_injected_ = false;
};

}  // namespace pneuforce::rig
