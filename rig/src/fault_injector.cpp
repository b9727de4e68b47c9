#include "pneuforce/rig/fault_injector.hpp"

#include <cmath>
#include <ctime>

namespace pneuforce::rig {

namespace {
constexpr double kAmbientPa = 101325.0;

// A busy wait, not a sleep: an overrunning computation keeps its CPU.
void spin_for(double seconds) noexcept {
  timespec start{};
  clock_gettime(CLOCK_MONOTONIC, &start);
  for (;;) {
    timespec now{};
    clock_gettime(CLOCK_MONOTONIC, &now);
    const double elapsed =
        static_cast<double>(now.tv_sec - start.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec - start.tv_nsec);
    if (elapsed >= seconds) return;
  }
}
}  // namespace

const char* fault_name(FaultKind kind) {
  switch (kind) {
    case FaultKind::none:
      return "none";
    case FaultKind::frozen_force:
      return "frozen-force";
    case FaultKind::nan_force:
      return "nan-force";
    case FaultKind::force_spike:
      return "force-spike";
    case FaultKind::pressure_over:
      return "pressure-over";
    case FaultKind::supply_loss:
      return "supply-loss";
    case FaultKind::stuck_valve:
      return "stuck-valve";
    case FaultKind::read_error:
      return "read-error";
    case FaultKind::write_error:
      return "write-error";
    case FaultKind::compute_delay:
      return "compute-delay";
  }
  return "?";
}

void FaultInjector::activate() {
  inner_.activate();
  started_ = false;
  error_injected_ = false;
  started_s_ = std::nan("");
  decay_ = 1.0;
}

const char* FaultInjector::last_error() const noexcept {
  return error_injected_ ? "injected I/O error" : inner_.last_error();
}

IoStatus FaultInjector::read(double t_s, RigSample* s) noexcept {
  const IoStatus status = inner_.read(t_s, s);
  if (status != IoStatus::ok || !active(t_s)) return status;
  if (!started_) {
    started_ = true;
    started_s_ = t_s;
    frozen_f_ = s->f;
  }
  switch (fault_.kind) {
    case FaultKind::frozen_force:
      s->f = frozen_f_;
      break;
    case FaultKind::nan_force:
      s->f = std::nan("");
      break;
    case FaultKind::force_spike:
      s->f = fault_.value;
      break;
    case FaultKind::pressure_over:
      s->p1 = fault_.value;
      break;
    case FaultKind::supply_loss: {
      decay_ = std::exp(-(t_s - started_s_) / 0.02);
      if (!std::isnan(s->ps)) s->ps = kAmbientPa;
      s->p1 = kAmbientPa + (s->p1 - kAmbientPa) * decay_;
      s->p2 = kAmbientPa + (s->p2 - kAmbientPa) * decay_;
      break;
    }
    case FaultKind::read_error:
      error_injected_ = true;
      return IoStatus::error;
    case FaultKind::compute_delay:
      spin_for(fault_.value);
      break;
    default:
      break;
  }
  return IoStatus::ok;
}

IoStatus FaultInjector::write(double t_s, const RigCommand& command) noexcept {
  if (!active(t_s)) return inner_.write(t_s, command);
  if (fault_.kind == FaultKind::write_error) {
    error_injected_ = true;
    return IoStatus::error;
  }
  if (fault_.kind == FaultKind::stuck_valve) {
    RigCommand stuck = command;
    stuck.u1 = fault_.value;
    return inner_.write(t_s, stuck);
  }
  return inner_.write(t_s, command);
}

}  // namespace pneuforce::rig
