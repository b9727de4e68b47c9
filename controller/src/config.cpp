#include "pneuforce/controller/config.hpp"

#include <charconv>
#include <sstream>

#include "equivalent_toml.hpp"
#include "pneuforce/controller/sliding_mode.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/core/toml_reader.hpp"

namespace pneuforce::controller {

namespace {

// Turns a struct's "key: reason" into a located failure on the key of this table.
void check(TableReader& reader, bool ok, const std::string& why) {
  if (ok) return;
  const auto colon = why.find(": ");
  const std::string key = why.substr(0, colon);
  const std::string reason = colon == std::string::npos ? why : why.substr(colon + 2);
  const auto dot = key.find('.');  // a nested struct's message: report it on its first table
  if (dot != std::string::npos) reader.fail(key.substr(0, dot), key.substr(dot + 1) + ": " + reason);
  if (!reader.has(key)) {
    // The faulty key kept its default and conflicts with one the file gives: point at that one.
    for (const auto& [given, value] : reader.raw())
      if (reason.find(given.str()) != std::string::npos)
        reader.fail(given.str(), "conflicts with " + key + " (left at its default), which " + reason);
  }
  reader.fail(key, reason);
}

template <class Config>
void validate(TableReader& reader, const Config& c) {
  std::string why;
  check(reader, c.IsValid(&why), why);
}

void read_switching(TableReader& t, SwitchingMode& mode) {
  if (auto text = t.optional_string("switching")) {
    if (*text == "boundary_layer")
      mode = SwitchingMode::boundary_layer;
    else if (*text == "sign")
      mode = SwitchingMode::sign;
    else
      t.fail("switching", "expected \"boundary_layer\" or \"sign\", got \"" + *text + "\"");
  }
}

void read_fuzzy(TableReader& r, FuzzySystemConfig& f) {
  if (auto name = r.optional_string("input")) {
    const auto input = parse_tuner_input(*name);
    if (!input) r.fail("input", "expected \"paper\" or \"reference_rate\", got \"" + *name + "\"");
    f.input = *input;
  }
  f.input_scale = r.number("input_scale", f.input_scale);
  f.in_b1 = r.number("in_b1", f.in_b1);
  f.in_b2 = r.number("in_b2", f.in_b2);
  f.out_b1 = r.number("out_b1", f.out_b1);
  f.out_b2 = r.number("out_b2", f.out_b2);
  f.gain_min = r.number("gain_min", f.gain_min);
  f.gain_max = r.number("gain_max", f.gain_max);
  r.finish();
  validate(r, f);
}

void read_beta(TableReader& r, BetaConfig& b) {
  if (auto mode = r.optional_string("mode")) {
    if (*mode == "ratio")
      b.mode = BetaMode::ratio;
    else if (*mode == "fixed")
      b.mode = BetaMode::fixed;
    else
      r.fail("mode", "expected \"ratio\" or \"fixed\", got \"" + *mode + "\"");
  }
  b.ratio1 = r.number("ratio1", b.ratio1);
  b.ratio2 = r.number("ratio2", b.ratio2);
  b.value1 = r.number("value1", b.value1);
  b.value2 = r.number("value2", b.value2);
  r.finish();
  validate(r, b);
}

void read_friction(TableReader& r, FrictionCompensationConfig& f) {
  f.enabled = r.boolean("enabled", f.enabled);
  f.coulomb_n = r.number("coulomb_n", f.coulomb_n);
  f.static_n = r.number("static_n", f.static_n);
  f.stribeck_mps = r.number("stribeck_mps", f.stribeck_mps);
  f.smoothing_mps = r.number("smoothing_mps", f.smoothing_mps);
  f.viscous_nspm = r.number("viscous_nspm", f.viscous_nspm);
  f.stiffness_npm = r.number("stiffness_npm", f.stiffness_npm);
  f.force_rate_per_command_nps = r.number("force_rate_per_command_nps", f.force_rate_per_command_nps);
  f.gain = r.number("gain", f.gain);
  if (auto src = r.optional_string("velocity_source")) {
    if (*src == "reference")
      f.velocity_source = VelocitySource::reference;
    else if (*src == "position")
      f.velocity_source = VelocitySource::position;
    else
      r.fail("velocity_source", "expected \"reference\" or \"position\", got \"" + *src + "\"");
  }
  f.velocity_filter_hz = r.number("velocity_filter_hz", f.velocity_filter_hz);
  r.finish();
  validate(r, f);
}

void read_rate_schedule(TableReader& r, RateScheduleConfig& s) {
  s.enabled = r.boolean("enabled", s.enabled);
  s.scale_nps = r.number("scale_nps", s.scale_nps);
  s.filter_s = r.number("filter_s", s.filter_s);
  s.eps_at_rest = r.number("eps_at_rest", s.eps_at_rest);
  s.eps_in_motion = r.number("eps_in_motion", s.eps_in_motion);
  s.damping_at_rest_per_s = r.number("damping_at_rest_per_s", s.damping_at_rest_per_s);
  s.damping_in_motion_per_s = r.number("damping_in_motion_per_s", s.damping_in_motion_per_s);
  r.finish();
  validate(r, s);
}

void read_valve(TableReader& r, ValveTunerConfig& v) {
  if (auto t = r.table("alpha1")) read_fuzzy(*t, v.alpha1);
  if (auto t = r.table("alpha2")) read_fuzzy(*t, v.alpha2);
  if (auto t = r.table("lambda")) read_fuzzy(*t, v.lambda);
  if (auto t = r.table("beta")) read_beta(*t, v.beta);
  r.finish();
}

void read_pi(TableReader& root, PiConfig& c) {
  if (auto t = root.table("pi")) {
    c.kp = t->number("kp", c.kp);
    c.ki = t->number("ki", c.ki);
    t->finish();
    std::string why;
    if (!c.IsValid(&why)) {
      const std::string key = why.substr(0, why.find(':'));
      t->fail(key.substr(key.find('.') + 1), why.substr(why.find(": ") + 2));
    }
  }
}

void read_smc(TableReader& root, SmcConfig& c) {
  if (auto t = root.table("smc")) {
    c.c1 = t->number("c1", c.c1);
    c.alpha1 = t->number("alpha1", c.alpha1);
    c.alpha2 = t->number("alpha2", c.alpha2);
    c.lambda = t->number("lambda", c.lambda);
    c.eps = t->number("eps", c.eps);
    read_switching(*t, c.switching);
    if (auto b = t->table("beta")) read_beta(*b, c.beta);
    t->finish();
    validate(*t, c);
  }
  if (auto f = root.table("friction")) read_friction(*f, c.friction);
}

void read_smfc(TableReader& root, SmfcConfig& c) {
  if (auto t = root.table("smfc")) {
    c.eps = t->number("eps", c.eps);
    read_switching(*t, c.switching);
    c.share_valve_tuners = t->boolean("share_valve_tuners", c.share_valve_tuners);
    if (auto f = t->table("c1")) read_fuzzy(*f, c.c1);
    if (auto v = t->table("valve1")) read_valve(*v, c.valve[0]);
    c.valve[1] = c.valve[0];  // valve 2 starts from valve 1 when it carries its own tuners
    if (t->has("valve2") && c.share_valve_tuners)
      t->fail("valve2", "given while share_valve_tuners = true (set it to false to give valve 2 its own tuners)");
    if (auto v = t->table("valve2")) read_valve(*v, c.valve[1]);
    if (auto s = t->table("rate_schedule")) read_rate_schedule(*s, c.rate_schedule);
    t->finish();
    validate(*t, c);
  }
  if (auto f = root.table("friction")) read_friction(*f, c.friction);
}

ControllerConfig read_document(const toml::table& doc, const std::string& source) {
  TableReader root(doc, source);
  const auto kind = root.optional_string("kind");
  if (!kind) root.fail("kind", "is required (\"pi\", \"smc\" or \"smfc\")");
  if (*kind != "pi" && *kind != "smc" && *kind != "smfc")
    root.fail("kind", "expected \"pi\", \"smc\" or \"smfc\", got \"" + *kind + "\"");
  ControllerConfig c = builtin_controller_config(*kind);
  const double period = root.number("period_s", c.pi.period_s);
  const double filter = root.number("filter_hz", c.pi.filter_hz);
  if (!is_valid_period_s(period)) root.fail("period_s", kPeriodExpectation);
  if (!(filter > 0.0)) root.fail("filter_hz", "must be a finite number > 0");
  c.pi.period_s = c.smc.period_s = c.smfc.period_s = period;
  c.pi.filter_hz = c.smc.filter_hz = c.smfc.filter_hz = filter;
  if (c.kind == ControllerKind::pi) read_pi(root, c.pi);
  if (c.kind == ControllerKind::smc) read_smc(root, c.smc);
  if (c.kind == ControllerKind::smfc) read_smfc(root, c.smfc);
  detail::read_equivalent(root, equivalent_of(c));
  root.finish();
  return c;
}

}  // namespace

const char* kind_name(ControllerKind kind) {
  switch (kind) {
    case ControllerKind::pi:
      return "pi";
    case ControllerKind::smc:
      return "smc";
    case ControllerKind::smfc:
      return "smfc";
  }
  return "?";
}

EquivalentControlConfig& equivalent_of(ControllerConfig& c) {
  if (c.kind == ControllerKind::pi) return c.pi.equivalent;
  if (c.kind == ControllerKind::smc) return c.smc.equivalent;
  return c.smfc.equivalent;
}

const EquivalentControlConfig& equivalent_of(const ControllerConfig& c) {
  return equivalent_of(const_cast<ControllerConfig&>(c));  // the same choice; nothing is written
}

bool ControllerConfig::IsValid(std::string* error) const {
  switch (kind) {
    case ControllerKind::pi:
      return pi.IsValid(error);
    case ControllerKind::smc:
      return smc.IsValid(error);
    case ControllerKind::smfc:
      return smfc.IsValid(error);
  }
  return false;
}

ControllerConfig builtin_controller_config(const std::string& name) {
  ControllerConfig c;
  c.smc = default_smc_config();
  c.smfc = default_smfc_config();
  if (name == "pi")
    c.kind = ControllerKind::pi;
  else if (name == "smc")
    c.kind = ControllerKind::smc;
  else if (name == "smfc")
    c.kind = ControllerKind::smfc;
  else
    throw InputError("unknown controller '" + name + "' (expected pi, smc, smfc or a controller TOML file)");
  return c;
}

ControllerConfig load_controller_config(const std::string& path) { return read_document(parse_toml_file(path), path); }

ControllerConfig parse_controller_config(std::string_view text, const std::string& source_name) {
  return read_document(parse_toml_string(text, source_name), source_name);
}

std::unique_ptr<Controller> make_controller(const ControllerConfig& c) {
  switch (c.kind) {
    case ControllerKind::pi:
      return std::make_unique<PiController>(c.pi);
    case ControllerKind::smc:
      return make_smc(c.smc);
    case ControllerKind::smfc:
      return make_smfc(c.smfc);
  }
  throw InputError("controller: unknown kind");
}

std::string exact_double(double value) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, value);
  std::string s(buf, res.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // "n": inf/nan never reach here
  return s;
}

}  // namespace pneuforce::controller
