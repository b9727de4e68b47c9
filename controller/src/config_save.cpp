// Writing a controller configuration as TOML: every field, each number in its shortest exact
// decimal, so that loading the text gives back the same struct.
#include <sstream>

#include "equivalent_toml.hpp"
#include "pneuforce/controller/config.hpp"

namespace pneuforce::controller {

namespace {

class Writer {
 public:
  void comment(const std::string& text) { out_ << "# " << text << "\n"; }
  void section(const std::string& name) { out_ << "\n[" << name << "]\n"; }
  void number(const char* key, double v, const char* unit = nullptr) {
    out_ << key << " = " << exact_double(v);
    if (unit) out_ << "  # " << unit;
    out_ << "\n";
  }
  void boolean(const char* key, bool v) { out_ << key << " = " << (v ? "true" : "false") << "\n"; }
  void string(const char* key, const char* v) { out_ << key << " = \"" << v << "\"\n"; }
  void raw(const std::string& text) { out_ << text; }
  std::string text() const { return out_.str(); }

 private:
  std::ostringstream out_;
};

const char* switching_name(SwitchingMode mode) {
  return mode == SwitchingMode::boundary_layer ? "boundary_layer" : "sign";
}

void write_fuzzy(Writer& w, const std::string& name, const FuzzySystemConfig& f, const char* input_unit,
                 const char* gain_unit) {
  w.section(name);
  w.string("input", tuner_input_name(f.input));
  w.number("input_scale", f.input_scale, f.input == TunerInput::paper ? input_unit : kReferenceRateUnit);
  w.number("in_b1", f.in_b1);
  w.number("in_b2", f.in_b2);
  w.number("out_b1", f.out_b1);
  w.number("out_b2", f.out_b2);
  w.number("gain_min", f.gain_min, gain_unit);
  w.number("gain_max", f.gain_max, gain_unit);
}

void write_beta(Writer& w, const std::string& name, const BetaConfig& b) {
  w.section(name);
  w.string("mode", b.mode == BetaMode::ratio ? "ratio" : "fixed");
  w.number("ratio1", b.ratio1, "beta_i1 = ratio1*alpha_i1 (mode ratio)");
  w.number("ratio2", b.ratio2, "beta_i2 = ratio2*alpha_i2 (mode ratio)");
  w.number("value1", b.value1, "beta_i1, 1/(N s) (mode fixed)");
  w.number("value2", b.value2, "beta_i2, 1/N (mode fixed)");
}

void write_friction(Writer& w, const FrictionCompensationConfig& f) {
  w.section("friction");
  w.boolean("enabled", f.enabled);
  w.number("coulomb_n", f.coulomb_n, "N");
  w.number("static_n", f.static_n, "N");
  w.number("stribeck_mps", f.stribeck_mps, "m/s");
  w.number("smoothing_mps", f.smoothing_mps, "m/s");
  w.number("viscous_nspm", f.viscous_nspm, "N s/m");
  w.number("stiffness_npm", f.stiffness_npm, "N/m");
  w.number("force_rate_per_command_nps", f.force_rate_per_command_nps, "N/s per unit command");
  w.number("gain", f.gain);
  w.string("velocity_source", f.velocity_source == VelocitySource::reference ? "reference" : "position");
  w.number("velocity_filter_hz", f.velocity_filter_hz, "Hz");
}

// Written only when enabled, so that every other controller file reads as before.
void write_rate_schedule(Writer& w, const RateScheduleConfig& s) {
  w.section("smfc.rate_schedule");
  w.boolean("enabled", s.enabled);
  w.number("scale_nps", s.scale_nps, "N/s (filtered |dFr/dt| at which the values in motion hold)");
  w.number("filter_s", s.filter_s, "s");
  w.number("eps_at_rest", s.eps_at_rest, "N");
  w.number("eps_in_motion", s.eps_in_motion, "N");
  w.number("damping_at_rest_per_s", s.damping_at_rest_per_s, "1/s");
  w.number("damping_in_motion_per_s", s.damping_in_motion_per_s, "1/s");
}

void write_valve(Writer& w, const std::string& prefix, const ValveTunerConfig& v) {
  write_fuzzy(w, prefix + ".alpha1", v.alpha1, "N s (|IdF|)", "1/(N s)");
  write_fuzzy(w, prefix + ".alpha2", v.alpha2, "N (|dF|)", "1/N");
  write_fuzzy(w, prefix + ".lambda", v.lambda, "N (|s|)", "-");
  write_beta(w, prefix + ".beta", v.beta);
}

}  // namespace

std::string controller_config_to_toml(const ControllerConfig& c) {
  Writer w;
  w.comment("pneuforce controller configuration (docs/controller.md)");
  w.string("kind", kind_name(c.kind));
  switch (c.kind) {
    case ControllerKind::pi:
      w.number("period_s", c.pi.period_s, "s");
      w.number("filter_hz", c.pi.filter_hz, "Hz");
      w.section("pi");
      w.number("kp", c.pi.kp, "1/N");
      w.number("ki", c.pi.ki, "1/(N s)");
      w.raw(detail::equivalent_to_toml(c.pi.equivalent));
      break;
    case ControllerKind::smc:
      w.number("period_s", c.smc.period_s, "s");
      w.number("filter_hz", c.smc.filter_hz, "Hz");
      w.section("smc");
      w.number("c1", c.smc.c1, "1/s");
      w.number("alpha1", c.smc.alpha1, "1/(N s)");
      w.number("alpha2", c.smc.alpha2, "1/N");
      w.number("lambda", c.smc.lambda, "-");
      w.number("eps", c.smc.eps, "N (boundary layer on s; 0 = sgn)");
      w.string("switching", switching_name(c.smc.switching));
      write_beta(w, "smc.beta", c.smc.beta);
      write_friction(w, c.smc.friction);
      w.raw(detail::equivalent_to_toml(c.smc.equivalent));
      break;
    case ControllerKind::smfc:
      w.number("period_s", c.smfc.period_s, "s");
      w.number("filter_hz", c.smfc.filter_hz, "Hz");
      w.section("smfc");
      w.number("eps", c.smfc.eps, "N (boundary layer on s; 0 = sgn)");
      w.string("switching", switching_name(c.smfc.switching));
      w.boolean("share_valve_tuners", c.smfc.share_valve_tuners);
      write_fuzzy(w, "smfc.c1", c.smfc.c1, "N s (|IdF|)", "1/s");
      write_valve(w, "smfc.valve1", c.smfc.valve[0]);
      if (!c.smfc.share_valve_tuners) write_valve(w, "smfc.valve2", c.smfc.valve[1]);
      if (c.smfc.rate_schedule.enabled) write_rate_schedule(w, c.smfc.rate_schedule);
      write_friction(w, c.smfc.friction);
      w.raw(detail::equivalent_to_toml(c.smfc.equivalent));
      break;
  }
  return w.text();
}

}  // namespace pneuforce::controller
