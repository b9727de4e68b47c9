#include "pneuforce/controller/sliding_mode.hpp"

#include <algorithm>
#include <cmath>

#include "pneuforce/core/error.hpp"

namespace pneuforce::controller {

namespace {

constexpr double kSigma[2] = {+1.0, -1.0};  // filling chamber 2 lowers the force

template <class Config>
const Config& checked(const Config& config, const char* kind) {
  std::string why;
  if (!config.IsValid(&why)) throw InputError(std::string(kind) + "." + why);
  return config;
}

void fill_signals(const ForceSignals& signals, Internals& in) {
  in.f_filt = signals.filtered();
  in.df = signals.error();
  in.idf = signals.integral_error();
}

}  // namespace

SmcController::SmcController(const SmcConfig& config)
    : config_(checked(config, "smc")),
      signals_(config.filter_hz, config.period_s),
      friction_(config.friction, config.period_s),
      equivalent_(config.equivalent, config.filter_hz, config.period_s) {
  gains_.alpha1 = config.alpha1;
  gains_.alpha2 = config.alpha2;
  gains_.lambda = config.lambda;
  apply_beta(config.beta, gains_);
}

void SmcController::reset(const Measurement& initial, const Reference& reference) {
  signals_.reset(initial.f, reference.f);
  friction_.reset(initial, reference);
  equivalent_.reset(initial, reference);
  internals_ = Internals{};
  internals_.f_filt = initial.f;
  internals_.c1 = config_.c1;
}

Command SmcController::step(const Measurement& measurement, const Reference& reference) {
  signals_.update(measurement.f, reference.f);
  fill_signals(signals_, internals_);
  const double idf = internals_.idf, df = internals_.df;
  const double s = config_.c1 * idf + df;
  internals_.s = s;
  const double u =
      sliding_law(gains_, idf, df, s, config_.eps, config_.switching) + friction_.step(measurement, reference);
  const Command eq = equivalent_.step(measurement, reference);
  for (int i = 0; i < 2; ++i) {
    internals_.alpha1[i] = gains_.alpha1;
    internals_.alpha2[i] = gains_.alpha2;
    internals_.lambda[i] = gains_.lambda;
  }
  internals_.u_eq[0] = eq.u1;
  internals_.u_eq[1] = eq.u2;
  return equivalent_.combine(eq, kSigma[0] * u, kSigma[1] * u);
}

std::unique_ptr<Controller> SmcController::clone() const { return std::make_unique<SmcController>(*this); }

SmfcController::SmfcController(const SmfcConfig& config)
    : config_(checked(config, "smfc")),
      c1_(config.c1),
      signals_(config.filter_hz, config.period_s),
      friction_(config.friction, config.period_s),
      equivalent_(config.equivalent, config.filter_hz, config.period_s) {
  const int valves = config.share_valve_tuners ? 1 : 2;
  for (int i = 0; i < valves; ++i) {
    const ValveTunerConfig& v = config.valve[i];
    valves_[i] = ValveTuners{FuzzyGainTuner(v.alpha1), FuzzyGainTuner(v.alpha2), FuzzyGainTuner(v.lambda), v.beta};
  }
  if (config.share_valve_tuners) {
    valves_[1] = valves_[0];
    config_.valve[1] = config_.valve[0];
  }
  const RateScheduleConfig& r = config.rate_schedule;
  rate_alpha_ = first_order_smoothing_tau(r.filter_s, config.period_s);
  inv_schedule_scale_ = 1.0 / r.scale_nps;
}

void SmfcController::reset(const Measurement& initial, const Reference& reference) {
  signals_.reset(initial.f, reference.f);
  friction_.reset(initial, reference);
  equivalent_.reset(initial, reference);
  internals_ = Internals{};
  internals_.f_filt = initial.f;
  last_reference_f_ = reference.f;
  filtered_rate_nps_ = 0.0;
}

double SmfcController::scheduled_eps(double rate) {
  const RateScheduleConfig& r = config_.rate_schedule;
  if (!r.enabled) return config_.eps;
  filtered_rate_nps_ += rate_alpha_ * (std::fabs(rate) - filtered_rate_nps_);
  const double w = std::min(filtered_rate_nps_ * inv_schedule_scale_, 1.0);
  equivalent_.set_damping_per_s(r.damping_at_rest_per_s + w * (r.damping_in_motion_per_s - r.damping_at_rest_per_s));
  return r.eps_at_rest + w * (r.eps_in_motion - r.eps_at_rest);
}

double SmfcController::reference_rate(const Reference& reference) {
  const double rate = reference.has_derivatives ? reference.df : (reference.f - last_reference_f_) / config_.period_s;
  last_reference_f_ = reference.f;
  return rate;
}

ValveGains SmfcController::tuned_gains(int valve, double idf, double df, double s, double rate) const {
  const ValveTuners& t = valves_[valve];
  ValveGains g;
  g.alpha1 = t.alpha1.scheduled_gain(idf, rate);
  g.alpha2 = t.alpha2.scheduled_gain(df, rate);
  g.lambda = t.lambda.scheduled_gain(s, rate);
  apply_beta(t.beta, g);
  return g;
}

Command SmfcController::step(const Measurement& measurement, const Reference& reference) {
  signals_.update(measurement.f, reference.f);
  fill_signals(signals_, internals_);
  const double idf = internals_.idf, df = internals_.df;
  const double rate = reference_rate(reference);
  const double c1 = c1_.scheduled_gain(idf, rate);
  const double s = c1 * idf + df;
  internals_.c1 = c1;
  internals_.s = s;
  const double u_fc = friction_.step(measurement, reference);
  const double eps = scheduled_eps(rate);
  const Command eq = equivalent_.step(measurement, reference);
  internals_.u_eq[0] = eq.u1;
  internals_.u_eq[1] = eq.u2;
  double fb[2];
  // One relay and, with shared tuners, one law for both valves (only sigma_i differs).
  const double sw = relay(s, eps);
  ValveGains g = tuned_gains(0, idf, df, s, rate);
  double law = sliding_law_with_relay(g, idf, df, s, sw, eps, config_.switching);
  for (int i = 0; i < 2; ++i) {
    if (i == 1 && !config_.share_valve_tuners) {
      g = tuned_gains(1, idf, df, s, rate);
      law = sliding_law_with_relay(g, idf, df, s, sw, eps, config_.switching);
    }
    internals_.alpha1[i] = g.alpha1;
    internals_.alpha2[i] = g.alpha2;
    internals_.lambda[i] = g.lambda;
    fb[i] = kSigma[i] * (law + u_fc);
  }
  return equivalent_.combine(eq, fb[0], fb[1]);
}

std::unique_ptr<Controller> SmfcController::clone() const { return std::make_unique<SmfcController>(*this); }

std::unique_ptr<Controller> make_smc(const SmcConfig& config) { return std::make_unique<SmcController>(config); }
std::unique_ptr<Controller> make_smfc(const SmfcConfig& config) { return std::make_unique<SmfcController>(config); }

}  // namespace pneuforce::controller
