// Presets for a fair comparison, warm-start embeddings, and the terms of a controller.
#include "pneuforce/tune/presets.hpp"

#include <algorithm>
#include <cstdio>

namespace pneuforce::tune {

using controller::ControllerConfig;
using controller::ControllerKind;
using controller::EquivalentControlConfig;
using controller::FuzzySystemConfig;

const char* to_string(Preset preset) {
  switch (preset) {
    case Preset::pi:
      return "pi";
    case Preset::smc:
      return "smc";
    case Preset::model_based_smc:
      return "model-based-smc";
    case Preset::smfc:
      return "smfc";
    case Preset::smfc_fixed_gains:
      return "smfc-fixed-gains";
  }
  return "?";
}

std::optional<Preset> parse_preset(std::string_view name) {
  for (Preset p : {Preset::pi, Preset::smc, Preset::model_based_smc, Preset::smfc, Preset::smfc_fixed_gains})
    if (name == to_string(p)) return p;
  return std::nullopt;
}

namespace {

void fix(FuzzySystemConfig& f, double gain) { f.gain_min = f.gain_max = gain; }

// The SMC law that is exactly the PI: alpha1 = ki, alpha2 = kp, lambda = 0 and beta = +alpha on
// both terms (phi*x = alpha*x, no switching), so u = ki*IdF + kp*dF. c1 = ki/kp (it does not
// change the law then; `base`'s when kp = 0); the PI's filter, period and equivalent control; the
// rest (eps, switching, friction) is `base`'s.
controller::SmcConfig pi_as_smc(const controller::PiConfig& p, controller::SmcConfig base) {
  base.alpha1 = p.ki;
  base.alpha2 = p.kp;
  base.c1 = p.kp > 0.0 ? p.ki / p.kp : base.c1;
  base.lambda = 0.0;
  base.beta = controller::BetaConfig{};  // mode ratio
  base.beta.ratio1 = base.beta.ratio2 = 1.0;
  base.filter_hz = p.filter_hz;
  base.period_s = p.period_s;
  base.equivalent = p.equivalent;
  return base;
}

std::string format(const char* fmt, auto... args) {
  char buffer[256];
  std::snprintf(buffer, sizeof buffer, fmt, args...);
  return buffer;
}

}  // namespace

TunePreset make_preset(Preset preset, const plant::Params& plant, bool equivalent) {
  TunePreset out;
  out.preset = preset;
  switch (preset) {
    case Preset::pi:
      out.start = controller::builtin_controller_config("pi");
      break;
    case Preset::smc:
      out.start = controller::builtin_controller_config("smc");
      break;
    case Preset::model_based_smc:
      out.start = controller::builtin_controller_config("smc");
      out.start.smc.alpha1 = out.start.smc.alpha2 = 0.0;
      out.parameters.smc_alpha = false;
      equivalent = true;  // the model is what makes it model-based
      break;
    case Preset::smfc:
      out.start = controller::builtin_controller_config("smfc");
      break;
    case Preset::smfc_fixed_gains:
      out.start = controller::builtin_controller_config("smfc");
      out.parameters.fixed_gains = true;
      break;
  }
  EquivalentControlConfig& eq = equivalent_of(out.start);
  eq.enabled = equivalent;
  eq.plant = plant;
  out.parameters.equivalent = equivalent;
  return out;
}

ControllerConfig with_constant_rate_schedule(ControllerConfig smfc, const controller::RateScheduleConfig& schedule) {
  controller::SmfcConfig& f = smfc.smfc;
  f.rate_schedule = schedule;
  f.rate_schedule.enabled = true;
  f.rate_schedule.eps_at_rest = f.rate_schedule.eps_in_motion = f.eps;
  f.rate_schedule.damping_at_rest_per_s = f.rate_schedule.damping_in_motion_per_s = f.equivalent.damping_per_s;
  return smfc;
}

std::optional<ControllerConfig> embed_controller(const ControllerConfig& from, const ControllerConfig& into) {
  const bool scheduled = controller::rate_scheduled(into);
  if (from.kind == into.kind)
    return scheduled && !controller::rate_scheduled(from) ? with_constant_rate_schedule(from, into.smfc.rate_schedule)
                                                          : from;
  ControllerConfig out = into;
  if (into.kind == ControllerKind::smfc && (from.kind == ControllerKind::smc || from.kind == ControllerKind::pi)) {
    controller::SmfcConfig& f = out.smfc;
    // A PI goes in as the SMC that is exactly it; what a PI does not set is the SMFC's own.
    controller::SmcConfig own;
    own.c1 = f.c1.gain_max;
    own.eps = f.eps;
    own.switching = f.switching;
    own.friction = f.friction;
    const controller::SmcConfig s = from.kind == ControllerKind::smc ? from.smc : pi_as_smc(from.pi, own);
    f.share_valve_tuners = true;
    fix(f.c1, s.c1);
    fix(f.valve[0].alpha1, s.alpha1);
    fix(f.valve[0].alpha2, s.alpha2);
    fix(f.valve[0].lambda, s.lambda);
    f.valve[0].beta = s.beta;
    f.eps = s.eps;
    f.switching = s.switching;
    f.filter_hz = s.filter_hz;
    f.period_s = s.period_s;
    f.friction = s.friction;
    f.valve[1] = f.valve[0];
    f.equivalent = s.equivalent;
    return scheduled ? with_constant_rate_schedule(out, into.smfc.rate_schedule) : out;
  }
  if (into.kind == ControllerKind::smc && from.kind == ControllerKind::pi) {
    out.smc = pi_as_smc(from.pi, out.smc);
    return out;
  }
  return std::nullopt;
}

std::string controller_terms(const ControllerConfig& c) {
  std::string out;
  switch (c.kind) {
    case ControllerKind::pi:
      out = "PI";
      break;
    case ControllerKind::smc:
      out = c.smc.alpha1 == 0.0 && c.smc.alpha2 == 0.0 ? "SMC (pure switching: lambda*sat(s/eps))"
                                                       : "SMC (alpha, beta, lambda*sat(s/eps))";
      break;
    case ControllerKind::smfc: {
      bool fixed = true;
      const controller::SmfcConfig& f = c.smfc;
      for (const FuzzySystemConfig* s : {&f.c1, &f.valve[0].alpha1, &f.valve[0].alpha2, &f.valve[0].lambda,
                                         &f.valve[1].alpha1, &f.valve[1].alpha2, &f.valve[1].lambda})
        fixed = fixed && s->gain_min == s->gain_max;
      out = fixed ? "SMFC, fixed gains (no fuzzy adaptation)" : "SMFC (fuzzy c1, alpha, lambda)";
      if (const controller::RateScheduleConfig& r = f.rate_schedule; r.enabled)
        out += format(
            " + rate schedule (eps %.3g -> %.3g, damping %.3g -> %.3g 1/s at rest -> above %.3g N/s, filter %.3g s)",
            r.eps_at_rest, r.eps_in_motion, r.damping_at_rest_per_s, r.damping_in_motion_per_s, r.scale_nps,
            r.filter_s);
      break;
    }
  }
  const EquivalentControlConfig& eq = equivalent_of(c);
  if (!eq.enabled) {
    out += ", feedback only";
  } else {
    out += format(" + equivalent control (gain %.3g, preview %.3g ms, friction %.3g, deadband %.3g)", eq.gain,
                  1e3 * eq.preview_s, eq.friction_share, eq.deadband_share);
    if (eq.damping_per_s > 0.0 && !controller::rate_scheduled(c))
      out += format(" + active damping (%.3g 1/s above %.3g Hz)", eq.damping_per_s, eq.damping_washout_hz);
  }
  const bool friction = (c.kind == ControllerKind::smc && c.smc.friction.enabled) ||
                        (c.kind == ControllerKind::smfc && c.smfc.friction.enabled);
  if (friction) out += " + friction compensation";
  return out;
}

}  // namespace pneuforce::tune
