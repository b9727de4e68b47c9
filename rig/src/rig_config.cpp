#include "pneuforce/rig/rig_config.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "pneuforce/core/error.hpp"
#include "pneuforce/core/toml_reader.hpp"

namespace pneuforce::rig {

namespace {
bool refuse(std::string* error, const std::string& why) {
  if (error) *error = why;
  return false;
}

int integer(TableReader& r, std::string_view key, int fallback, int lo, int hi) {
  return r.whole_number<int>(key, fallback, lo, static_cast<double>(hi) + 1.0,
                             "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

int aref_from(TableReader& r) {
  const std::string text = r.string("aref", "ground");
  if (text == "ground") return 0;
  if (text == "common") return 1;
  if (text == "diff") return 2;
  if (text == "other") return 3;
  r.fail("aref", "expected ground, common, diff or other");
}

void read_sensor(TableReader& parent, std::string_view key, SensorChannel* c, bool required, bool is_position = false) {
  auto t = parent.table(key);
  if (!t) {
    if (required) parent.fail(key, "is required: the analog input of this sensor ([comedi." + std::string(key) + "])");
    return;
  }
  c->present = true;
  c->subdevice = integer(*t, "subdevice", 0, 0, 255);
  c->channel = integer(*t, "channel", 0, 0, 65535);
  c->range = integer(*t, "range", 0, 0, 255);
  c->aref = aref_from(*t);
  c->unit_per_volt = t->required_number("unit_per_volt");
  if (c->unit_per_volt == 0.0) t->fail("unit_per_volt", "must not be 0");
  c->offset = t->number("offset", 0.0);
  if (is_position) c->rail_is_fault = t->boolean("rail_is_fault", false);
  t->finish();
}

void read_valve(TableReader& parent, std::string_view key, ValveChannel* c) {
  auto t = parent.table(key);
  if (!t) parent.fail(key, "is required: the analog output of this valve ([comedi." + std::string(key) + "])");
  c->subdevice = integer(*t, "subdevice", 1, 0, 255);
  c->channel = integer(*t, "channel", 0, 0, 65535);
  c->range = integer(*t, "range", 0, 0, 255);
  c->aref = aref_from(*t);
  c->volts_at_minus1 = t->required_number("volts_at_minus1");
  c->volts_at_plus1 = t->required_number("volts_at_plus1");
  if (c->volts_at_minus1 == c->volts_at_plus1) t->fail("volts_at_plus1", "must differ from volts_at_minus1");
  t->finish();
}

void read_limits(TableReader& r, Limits* l) {
  l->force_min_n = r.number("force_min_n", l->force_min_n);
  l->force_max_n = r.number("force_max_n", l->force_max_n);
  l->p1_max_pa = r.number("p1_max_pa", l->p1_max_pa);
  l->p2_max_pa = r.number("p2_max_pa", l->p2_max_pa);
  l->command_rate_per_s = r.number("command_rate_per_s", l->command_rate_per_s);
  l->frozen_periods = integer(r, "frozen_periods", l->frozen_periods, 0, 1000000);
  l->supply_min_pa = r.number("supply_min_pa", l->supply_min_pa);
  l->collapse_pa = r.number("collapse_pa", l->collapse_pa);
  l->collapse_periods = integer(r, "collapse_periods", l->collapse_periods, 0, 1000000);
  l->max_consecutive_overruns = integer(r, "max_consecutive_overruns", l->max_consecutive_overruns, 0, 1000000);
  l->valve_check_command = r.number("valve_check_command", l->valve_check_command);
  l->valve_check_periods = integer(r, "valve_check_periods", l->valve_check_periods, 0, 1000000);
  l->valve_check_min_dp_pa = r.number("valve_check_min_dp_pa", l->valve_check_min_dp_pa);
  l->valve_check_headroom_pa = r.number("valve_check_headroom_pa", l->valve_check_headroom_pa);
  l->supply_nominal_pa = r.number("supply_nominal_pa", l->supply_nominal_pa);
  l->ambient_pa = r.number("ambient_pa", l->ambient_pa);
  l->reference_margin_n = r.number("reference_margin_n", l->reference_margin_n);
  r.finish();
}

// A relative path in a rig file is relative to that file.
std::string beside(const std::string& source, const std::string& path) {
  const std::filesystem::path p(path);
  if (p.is_absolute() || source.empty() || source.front() == '(') return path;
  return (std::filesystem::path(source).parent_path() / p).string();
}
}  // namespace

bool Limits::IsValid(std::string* error) const {
  if (!(force_max_n > force_min_n)) return refuse(error, "limits.force_max_n: must exceed force_min_n");
  if (!(p1_max_pa > 0.0 && p2_max_pa > 0.0)) return refuse(error, "limits.p1_max_pa/p2_max_pa: must be > 0");
  if (!(command_rate_per_s >= 0.0)) return refuse(error, "limits.command_rate_per_s: must be >= 0 (0 = no rate limit)");
  if (frozen_periods == 1) return refuse(error, "limits.frozen_periods: must be 0 (off) or >= 2");
  if (!(supply_min_pa >= 0.0 && collapse_pa >= 0.0)) return refuse(error, "limits.supply_min_pa/collapse_pa: must be >= 0");
  if (!(valve_check_command > 0.0 && valve_check_command <= 1.0)) return refuse(error, "limits.valve_check_command: must be in (0, 1]");
  if (!(valve_check_min_dp_pa >= 0.0 && valve_check_headroom_pa >= 0.0)) return refuse(error, "limits.valve_check_*_pa: must be >= 0");
  if (!(supply_nominal_pa > ambient_pa && ambient_pa > 0.0)) return refuse(error, "limits.supply_nominal_pa: must exceed ambient_pa > 0");
  if (!(reference_margin_n >= 0.0)) return refuse(error, "limits.reference_margin_n: must be >= 0");
  if (!(force_max_n - force_min_n > 2.0 * reference_margin_n)) return refuse(error, "limits.reference_margin_n: leaves no room between force_min_n and force_max_n");
  return true;
}

bool RigConfig::IsValid(std::string* error) const {
  if (name.empty()) return refuse(error, source + ": name: must not be empty");
  if (backend != "sim" && backend != "comedi") return refuse(error, source + ": backend: expected sim or comedi");
  if (!(period_s >= 1.0e-4 && period_s <= 0.1)) return refuse(error, source + ": period_s: must be in [1e-4, 0.1] s");
  if (rt_priority < 1 || rt_priority > 99) return refuse(error, source + ": rt_priority: must be in [1, 99]");
  if (!(std::abs(safe.u1) <= 1.0 && std::abs(safe.u2) <= 1.0)) return refuse(error, source + ": valves.u1_safe/u2_safe: must be in [-1, 1]");
  if (!(ramp_in_s >= 0.0 && ramp_out_s >= 0.0 && ramp_in_s <= 60.0 && ramp_out_s <= 60.0))
    return refuse(error, source + ": ramp.in_s/out_s: must be in [0, 60] s");
  std::string why;
  if (!limits.IsValid(&why)) return refuse(error, source + ": " + why);
  return true;
}

RigConfig default_sim_rig_config() { return RigConfig{}; }

RigConfig rig_config_from_string(const std::string& text, const std::string& source) {
  const toml::table root_table = parse_toml_string(text, source);
  TableReader root(root_table, source);
  RigConfig c;
  c.source = source;
  c.name = root.string("name", c.name);
  c.backend = root.string("backend", c.backend);
  if (c.backend != "sim" && c.backend != "comedi") root.fail("backend", "expected sim or comedi");
  c.period_s = root.number("period_s", c.period_s);
  c.rt_priority = integer(root, "rt_priority", c.rt_priority, 1, 99);
  if (auto v = root.table("valves")) {
    c.safe.u1 = v->number("u1_safe", c.safe.u1);
    c.safe.u2 = v->number("u2_safe", c.safe.u2);
    if (std::abs(c.safe.u1) > 1.0) v->fail("u1_safe", "must be in [-1, 1]");
    if (std::abs(c.safe.u2) > 1.0) v->fail("u2_safe", "must be in [-1, 1]");
    v->finish();
  }
  if (auto r = root.table("ramp")) {
    c.ramp_in_s = r->number("in_s", c.ramp_in_s);
    c.ramp_out_s = r->number("out_s", c.ramp_out_s);
    r->finish();
  }
  if (auto l = root.table("limits")) read_limits(*l, &c.limits);
  if (auto s = root.table("sim")) {
    // 2^64 and above (inf too) do not fit the seed (found by fuzz_rig_config).
    c.sim.seed = s->whole_number<std::uint64_t>("seed", 1, 0.0, 18446744073709551616.0,
                                                "expected a non-negative integer below 2^64");
    c.sim.ideal = s->boolean("ideal", false);
    if (auto plant = s->optional_string("plant")) c.sim.plant_toml = beside(source, *plant);
    c.sim.measure_supply = s->boolean("measure_supply", false);
    s->finish();
  }
  if (auto m = root.table("comedi")) {
    c.comedi.source = source;
    c.comedi.device = m->string("device", c.comedi.device);
    read_sensor(*m, "f", &c.comedi.f, true);
    read_sensor(*m, "p1", &c.comedi.p1, true);
    read_sensor(*m, "p2", &c.comedi.p2, true);
    read_sensor(*m, "x", &c.comedi.x, true, true);
    read_sensor(*m, "ps", &c.comedi.ps, false);
    read_valve(*m, "u1", &c.comedi.u1);
    read_valve(*m, "u2", &c.comedi.u2);
    m->finish();
  } else if (c.backend == "comedi") {
    throw InputError(source + ": backend 'comedi' needs a [comedi] table (device, channel map, calibration)");
  }
  root.finish();
  std::string why;
  if (!c.IsValid(&why)) throw InputError(why);
  return c;
}

RigConfig load_rig_config(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open rig configuration");
  std::ostringstream text;
  text << in.rdbuf();
  return rig_config_from_string(text.str(), path);
}

}  // namespace pneuforce::rig
