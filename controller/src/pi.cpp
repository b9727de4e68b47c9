#include "pneuforce/controller/pi.hpp"

#include <algorithm>
#include <cmath>

namespace pneuforce::controller {

bool PiConfig::IsValid(std::string* error) const {
  auto refuse = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(std::isfinite(kp) && kp >= 0.0)) return refuse("pi.kp: must be a finite number >= 0");
  if (!(std::isfinite(ki) && ki >= 0.0)) return refuse("pi.ki: must be a finite number >= 0");
  if (!(std::isfinite(filter_hz) && filter_hz > 0.0)) return refuse("filter_hz: must be > 0");
  if (!is_valid_period_s(period_s)) return refuse(std::string("period_s: ") + kPeriodExpectation);
  if (!equivalent.IsValid(error)) {
    if (error) *error = "equivalent." + *error;
    return false;
  }
  return true;
}

PiController::PiController(const PiConfig& config)
    : config_(config),
      signals_(config.filter_hz, config.period_s),
      equivalent_(config.equivalent, config.filter_hz, config.period_s) {}

void PiController::reset(const Measurement& initial, const Reference& reference) {
  signals_.reset(initial.f, reference.f);
  equivalent_.reset(initial, reference);
  internals_ = Internals{};
  internals_.f_filt = initial.f;
}

Command PiController::step(const Measurement& measurement, const Reference& reference) {
  signals_.update(measurement.f, reference.f);
  internals_.f_filt = signals_.filtered();
  internals_.df = signals_.error();
  internals_.idf = signals_.integral_error();
  const double u = config_.kp * internals_.df + config_.ki * internals_.idf;
  const Command eq = equivalent_.step(measurement, reference);
  internals_.u_eq[0] = eq.u1;
  internals_.u_eq[1] = eq.u2;
  return equivalent_.combine(eq, u, -u);
}

std::unique_ptr<Controller> PiController::clone() const { return std::make_unique<PiController>(*this); }

}  // namespace pneuforce::controller
