#include "pneuforce/controller/friction_compensation.hpp"

#include <cmath>

#include "pneuforce/controller/force_filter.hpp"

namespace pneuforce::controller {

double predicted_friction_n(const FrictionCompensationConfig& c, double v) {
  const double r = v / c.stribeck_mps;
  return (c.coulomb_n + (c.static_n - c.coulomb_n) * std::exp(-r * r)) * std::tanh(v / c.smoothing_mps) +
         c.viscous_nspm * v;
}

FrictionCompensator::FrictionCompensator(const FrictionCompensationConfig& config, double period_s)
    : config_(config), period_s_(period_s) {
  smoothing_ = first_order_smoothing(config.velocity_filter_hz, period_s);
}

double FrictionCompensator::reference_velocity(const Reference& r) {
  // Quasi-static contact, F = K*(x - xe): the piston moves at dFr/dt / K when F follows Fr.
  const double rate = r.has_derivatives ? r.df : (r.f - last_fr_) / period_s_;
  last_fr_ = r.f;
  return rate / config_.stiffness_npm;
}

void FrictionCompensator::reset(const Measurement& initial, const Reference& reference) {
  last_x_ = initial.x;
  last_fr_ = reference.f;
  // The piston starts at rest in a static balance, where the friction is zero: the first
  // step then supplies the break-away force the first motion needs.
  velocity_ = 0.0;
  last_friction_ = 0.0;
}

double FrictionCompensator::step(const Measurement& m, const Reference& r) {
  if (!config_.enabled) return 0.0;
  if (config_.velocity_source == VelocitySource::reference) {
    velocity_ = reference_velocity(r);
  } else {
    // A non-finite position sample is held (no motion seen), as the force filter holds one.
    const double x = std::isfinite(m.x) ? m.x : last_x_;
    velocity_ += smoothing_ * ((x - last_x_) / period_s_ - velocity_);
    last_x_ = x;
  }
  const double friction = predicted_friction_n(config_, velocity_);
  const double u = config_.gain * (friction - last_friction_) / (config_.force_rate_per_command_nps * period_s_);
  last_friction_ = friction;
  return u;
}

}  // namespace pneuforce::controller
