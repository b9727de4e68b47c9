// The equivalent control: the plant model of plant/model.hpp inverted from the force the
// reference asks for back to the two valve commands (equivalent_control.hpp).
#include "pneuforce/controller/equivalent_control.hpp"

#include <algorithm>
#include <cmath>

#include "pneuforce/controller/force_filter.hpp"
#include "pneuforce/core/error.hpp"

namespace pneuforce::controller {

namespace {

using plant::ParamId;

bool refuse(std::string* error, const std::string& why) {
  if (error) *error = why;
  return false;
}

bool in_range(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

// Stribeck/Coulomb friction of the model (Model::friction_force) and its slope by velocity,
// computed as Model::rates() does: exp(-ratio^2) skipped beyond |ratio| = 6.1 (below 1e-16),
// tanh through one exp.
double friction_with_slope(const plant::Model<double>& m, double v, double* slope) {
  const double fc = m.p[ParamId::coulomb_n];
  const double ratio = v * m.inv_stribeck;
  const double stribeck = ratio * ratio < 37.0 ? (m.p[ParamId::static_n] - fc) * std::exp(-(ratio * ratio)) : 0.0;
  const double twice = 2.0 * v * m.inv_smoothing;
  const double th = twice > 40.0 ? 1.0 : twice < -40.0 ? -1.0 : 1.0 - 2.0 / (std::exp(twice) + 1.0);
  *slope = (fc + stribeck) * (1.0 - th * th) * m.inv_smoothing - 2.0 * stribeck * ratio * m.inv_stribeck * th;
  return (fc + stribeck) * th;
}

double held(double sample, double& last) {
  if (std::isfinite(sample)) last = sample;
  return last;
}

}  // namespace

const char* to_string(DeadbandInverse d) { return d == DeadbandInverse::total ? "total" : "equivalent"; }

std::optional<DeadbandInverse> parse_deadband_inverse(std::string_view name) {
  if (name == "equivalent") return DeadbandInverse::equivalent;
  if (name == "total") return DeadbandInverse::total;
  return std::nullopt;
}

bool EquivalentControlConfig::IsValid(std::string* error) const {
  std::string why;
  if (!plant::is_valid(plant, &why)) {
    // "key 'name': reason" -> "plant.name: reason"
    const auto open = why.find('\'');
    const auto close = why.find('\'', open + 1);
    return refuse(error, "plant." + why.substr(open + 1, close - open - 1) + why.substr(close + 1));
  }
  for (ParamId id : {ParamId::c_fill1, ParamId::c_exh1, ParamId::c_fill2, ParamId::c_exh2})
    if (!(plant[id] > 0.0))
      return refuse(error, "plant." + std::string(plant::param_info(id).name) +
                               ": must be > 0 (the flow law has no inverse at a zero conductance)");
  if (!in_range(gain, 0.0, kMaxEquivalentGain)) return refuse(error, "gain: must lie in [0, 1.5]");
  if (!in_range(preview_s, 0.0, kMaxPreviewS)) return refuse(error, "preview_s: must lie in [0, 0.05] s");
  if (!in_range(friction_share, 0.0, kMaxShare)) return refuse(error, "friction_share: must lie in [0, 1.5]");
  if (!in_range(deadband_share, 0.0, kMaxShare)) return refuse(error, "deadband_share: must lie in [0, 1.5]");
  if (!in_range(damping_per_s, 0.0, kMaxDampingPerS)) return refuse(error, "damping_per_s: must lie in [0, 1000] 1/s");
  if (!(std::isfinite(damping_washout_hz) && damping_washout_hz > 0.0 && damping_washout_hz <= kMaxDampingWashoutHz))
    return refuse(error, "damping_washout_hz: must lie in (0, 100] Hz");
  if (!(deadband_share * plant[ParamId::valve_deadband] < 1.0))
    return refuse(error, "deadband_share: times plant.valve_deadband must stay below 1");
  return true;
}

bool same_geometry(const plant::Params& built_for, const plant::Params& rig, std::string* error) {
  for (ParamId id : {ParamId::bore_m, ParamId::rod_m, ParamId::stroke_m}) {
    const double a = built_for[id], b = rig[id];
    if (std::fabs(a - b) <= 1e-6 * std::max(std::fabs(a), std::fabs(b))) continue;
    return refuse(error, "plant." + std::string(plant::param_info(id).name) + ": the controller was built for " +
                             std::to_string(a) + " m, the rig has " + std::to_string(b) + " m (another cylinder)");
  }
  return true;
}

EquivalentControl::EquivalentControl(const EquivalentControlConfig& config, double filter_hz, double period_s)
    : config_(config), model_(config.plant), period_s_(period_s) {
  std::string why;
  if (!config.IsValid(&why)) throw InputError("equivalent." + why);
  constexpr double kTwoPi = 6.283185307179586;
  // The feedback acts on the filtered force, which lags the contact force by about
  // 1/(2 pi filter_hz): previewing that lag too makes the filtered force follow the reference.
  const double filter_lag_s = filter_hz > 0.0 ? 1.0 / (kTwoPi * filter_hz) : 0.0;
  horizon_s_ = config.plant[ParamId::valve_lag_s] + filter_lag_s + config.preview_s;
  deadband_ = config.deadband_share * config.plant[ParamId::valve_deadband];
  // Reciprocals the step would otherwise divide by every period.
  inv_stiffness_ = 1.0 / config.plant[ParamId::stiffness_npm];
  mass_kg_ = config.plant[ParamId::mass_kg] + config.plant[ParamId::payload_kg];
  half_inv_area1_ = 0.5 / model_.area1;
  half_inv_area2_ = 0.5 / model_.area2;
  flow_scale_ = config.gain / model_.gas_gain;
  washout_alpha_ = first_order_smoothing(config.damping_washout_hz, period_s);
  damping_per_s_ = config.damping_per_s;
}

void EquivalentControl::reset(const Measurement& initial, const Reference& reference) {
  last_f_ = reference.f;
  last_p1_ = initial.p1;
  last_p2_ = initial.p2;
  last_x_ = initial.x;
  last_fm_ = initial.f;
  net_error_low_ = 0.0;
  terms_ = EquivalentControlTerms{};
  terms_.horizon_s = horizon_s_;
}

Command EquivalentControl::combine(const Command& eq, double fb1, double fb2) const {
  if (config_.enabled && config_.deadband_inverse == DeadbandInverse::total) {
    // xi - damping is the feedforward's own opening; the damping joins after the inverse.
    auto total = [this](double xi, double damping, double fb) {
      return std::clamp(deadband_inverse(xi - damping + fb, deadband_) + damping, -1.0, 1.0);
    };
    return Command{total(terms_.xi1, terms_.damping_xi1, fb1), total(terms_.xi2, terms_.damping_xi2, fb2)};
  }
  return Command{std::clamp(eq.u1 + fb1, -1.0, 1.0), std::clamp(eq.u2 + fb2, -1.0, 1.0)};
}

Command EquivalentControl::step(const Measurement& m, const Reference& r) {
  if (!config_.enabled) return Command{};
  const plant::Params& p = model_.p;
  EquivalentControlTerms& t = terms_;
  // A reference without derivatives (a table) gives its rate by difference; its curvature is
  // not known (a piecewise linear reference has none between its points).
  const double df = r.has_derivatives ? r.df : (r.f - last_f_) / period_s_;
  last_f_ = r.f;
  t.reference = r.has_derivatives ? preview_reference(r.f, r.df, r.ddf, r.dddf, horizon_s_)
                                  : preview_reference(r.f, df, 0.0, 0.0, horizon_s_);
  const PreviewedReference& fr = t.reference;

  // Contact F = K (x - xe) + Be v: the motion whose force has the reference's derivatives
  // (exact for Be = 0; with Be > 0 the series truncated after the jerk).
  const double be = p[ParamId::env_damping_nspm];
  t.jerk_mps3 = fr.dddf * inv_stiffness_;
  t.acceleration_mps2 = (fr.ddf - be * t.jerk_mps3) * inv_stiffness_;
  t.velocity_mps = (fr.df - be * t.acceleration_mps2) * inv_stiffness_;

  // Force balance (M + payload) a = Fp - B v - Ff - Fe solved for the pressure force Fp.
  double friction_slope = 0.0;
  const double friction = config_.friction_share * friction_with_slope(model_, t.velocity_mps, &friction_slope);
  friction_slope *= config_.friction_share;
  const double mass = mass_kg_;
  const double viscous = p[ParamId::viscous_nspm];
  t.pressure_force_n = mass * t.acceleration_mps2 + viscous * t.velocity_mps + friction + fr.f;
  t.pressure_force_rate_nps = mass * t.jerk_mps3 + (viscous + friction_slope) * t.acceleration_mps2 + fr.df;

  // dFp = A1 dp1 - A2 dp2, half from each chamber (both valves work alike, as the feedback's
  // u2 = -u1 does).
  t.dp1_paps = t.pressure_force_rate_nps * half_inv_area1_;
  t.dp2_paps = -t.pressure_force_rate_nps * half_inv_area2_;

  // Chamber equations solved for the mass flows, at the measured pressures and volumes.
  const double p1 = held(m.p1, last_p1_), p2 = held(m.p2, last_p2_), x = held(m.x, last_x_);
  const double n = p[ParamId::polytropic_n];
  const double v = t.velocity_mps;
  const double v1 = model_.volume1(x), v2 = model_.volume2(x);
  t.mdot1_kgps = flow_scale_ * (v1 * t.dp1_paps + n * p1 * model_.area1 * v);
  t.mdot2_kgps = flow_scale_ * (v2 * t.dp2_paps - n * p2 * model_.area2 * v);
  const double xi1 = spool_for_mass_flow(model_, t.mdot1_kgps, p1, p[ParamId::c_fill1], p[ParamId::c_exh1]);
  const double xi2 = spool_for_mass_flow(model_, t.mdot2_kgps, p2, p[ParamId::c_fill2], p[ParamId::c_exh2]);
  t.u1 = deadband_inverse(xi1, deadband_);
  t.u2 = deadband_inverse(xi2, deadband_);
  t.xi1 = xi1;
  t.xi2 = xi2;
  if (damping_scheduled_ || damping_per_s_ > 0.0) add_damping(held(m.f, last_fm_), v1, v2, p1, p2);
  return Command{t.u1, t.u2};
}

// The payload on the contact spring is a lightly damped mode (12.6 Hz at 1.5 kg on the lab rig)
// that friction excites and a feedforward cannot damp. The net force on the piston,
// Fp - F = (M + payload) a + B v + Ff, is measured without differentiating anything; its error fed
// back into the pressure force rate is acceleration feedback, i.e. a damping force.
double EquivalentControl::damping_rate(double f_measured, double p1, double p2) {
  EquivalentControlTerms& t = terms_;
  const double pa = model_.p[ParamId::ambient_pa];
  const double net_measured = model_.area1 * (p1 - pa) - model_.area2 * (p2 - pa) - f_measured;
  t.net_force_error_n = (t.pressure_force_n - t.reference.f) - net_measured;
  // Washed out below the tracking band: at low frequency the error is the friction and payload
  // the model gets wrong, which the force feedback, not this loop, must settle.
  net_error_low_ += washout_alpha_ * (t.net_force_error_n - net_error_low_);
  return damping_per_s_ * (t.net_force_error_n - net_error_low_);
}

// The damping's opening joins after the deadband inverse, like a feedback command: a correction
// that flips sign with the sensor noise must not open the valve by the whole deadband each time.
// On entry terms_.xi1, xi2 are the feedforward's own openings; chamber volumes v1, v2 and
// pressures p1, p2 as the step used them.
void EquivalentControl::add_damping(double f_measured, double v1, double v2, double p1, double p2) {
  EquivalentControlTerms& t = terms_;
  const plant::Params& p = model_.p;
  t.damping_rate_nps = damping_rate(f_measured, p1, p2);
  if (damping_per_s_ == 0.0) {
    // A scheduled gain of 0: the washout has run (it must be current when the gain returns), the
    // command is the feedforward's alone, as without damping.
    t.damping_xi1 = t.damping_xi2 = 0.0;
    return;
  }
  const double md1 = flow_scale_ * v1 * t.damping_rate_nps * half_inv_area1_;
  const double md2 = -flow_scale_ * v2 * t.damping_rate_nps * half_inv_area2_;
  const double xi1 = spool_for_mass_flow(model_, t.mdot1_kgps + md1, p1, p[ParamId::c_fill1], p[ParamId::c_exh1]);
  const double xi2 = spool_for_mass_flow(model_, t.mdot2_kgps + md2, p2, p[ParamId::c_fill2], p[ParamId::c_exh2]);
  t.damping_xi1 = xi1 - t.xi1;
  t.damping_xi2 = xi2 - t.xi2;
  t.xi1 = xi1;
  t.xi2 = xi2;
  t.u1 = std::clamp(t.u1 + t.damping_xi1, -1.0, 1.0);
  t.u2 = std::clamp(t.u2 + t.damping_xi2, -1.0, 1.0);
}

}  // namespace pneuforce::controller
