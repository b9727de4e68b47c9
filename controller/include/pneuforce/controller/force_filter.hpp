#pragma once
// First-order low-pass on the measured force and the trapezoidal force-error integral kept as
// the difference of the integrated reference and the integrated filtered force (docs/controller.md,
// "Signals"). Shared by every controller so that all of them see the same signals.
#include <cmath>

namespace pneuforce::controller {

// The factor of y += a (x - y), the exact discretisation of 1/(tau s + 1) under a held input, for
// a corner at `corner_hz` sampled every `period_s`.
inline double first_order_smoothing(double corner_hz, double period_s) {
  constexpr double kTwoPi = 6.283185307179586;
  return 1.0 - std::exp(-kTwoPi * corner_hz * period_s);
}

// The same for a time constant `tau_s` given directly.
inline double first_order_smoothing_tau(double tau_s, double period_s) { return 1.0 - std::exp(-period_s / tau_s); }

class ForceSignals {
 public:
  ForceSignals() = default;
  ForceSignals(double filter_hz, double period_s) { configure(filter_hz, period_s); }

  void configure(double filter_hz, double period_s) {
    period_s_ = period_s;
    smoothing_ = filter_hz > 0.0 ? first_order_smoothing(filter_hz, period_s) : 1.0;
  }

  void reset(double measured_force, double reference_force) {
    filtered_ = measured_force;
    integral_reference_ = 0.0;
    integral_force_ = 0.0;
    last_reference_ = reference_force;
    last_filtered_ = measured_force;
    first_ = true;
  }

  // Updates with this period's measurement and reference.
  void update(double measured_force, double reference_force) {
    // A non-finite sample (dropped, or a saturated converter) is held like a missed one: let
    // through, it would make every later command NaN (docs/reliability.md).
    if (!std::isfinite(measured_force)) measured_force = filtered_;
    if (first_) {
      first_ = false;
    } else {
      filtered_ += smoothing_ * (measured_force - filtered_);
      integral_reference_ += 0.5 * period_s_ * (reference_force + last_reference_);
      integral_force_ += 0.5 * period_s_ * (filtered_ + last_filtered_);
    }
    last_reference_ = reference_force;
    last_filtered_ = filtered_;
  }

  double filtered() const { return filtered_; }
  double error() const { return last_reference_ - filtered_; }
  double integral_error() const { return integral_reference_ - integral_force_; }

 private:
  double period_s_ = 1.0e-3;
  double smoothing_ = 1.0;
  double filtered_ = 0.0;
  double integral_reference_ = 0.0, integral_force_ = 0.0;
  double last_reference_ = 0.0, last_filtered_ = 0.0;
  bool first_ = true;
};

}  // namespace pneuforce::controller
