#include "pneuforce/identify/config.hpp"

#include <charconv>
#include <cmath>
#include <sstream>

#include "pneuforce/core/error.hpp"
#include "pneuforce/core/toml_reader.hpp"

namespace pneuforce::identify {

namespace {
std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  const auto b = s.find_last_not_of(" \t");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

void read_parameter(TableReader& parent, const std::string& key, const toml::node& node, ParameterConfig* c) {
  if (node.is_number()) {
    c->free = false;
    c->start = node.is_integer() ? static_cast<double>(*node.value<int64_t>()) : *node.value<double>();
    return;
  }
  if (!node.is_table())
    parent.fail(key, "expected a number (fixed value) or a table {free, start, lower, upper, scale}");
  TableReader t(*node.as_table(), parent.source(), parent.path_of(key));
  c->free = t.boolean("free", c->free);
  c->start = t.number("start", c->start);
  c->lower = t.number("lower", c->lower);
  c->upper = t.number("upper", c->upper);
  const std::string scale = t.string("scale", to_string(c->scale));
  if (scale == "log")
    c->scale = Scale::log;
  else if (scale == "linear")
    c->scale = Scale::linear;
  else
    t.fail("scale", "expected \"log\" or \"linear\"");
  t.finish();
}

// A count read as a number: refused unless a whole number an int holds (a cast of 1e55 to int
// is undefined; found by fuzz_identify_config). IsValid checks the range that makes sense.
int whole_number(TableReader& s, std::string_view key, int fallback) {
  return s.whole_number<int>(key, fallback, -1.0e9, 1.0e9 + 1.0, "expected a whole number");
}

void read_solver(TableReader& s, IdentifyOptions* o) {
  if (auto stages = s.optional_string("stages")) {
    o->stages.clear();
    std::stringstream in(*stages);
    std::string item;
    while (std::getline(in, item, ',')) {
      item = trim(item);
      if (item == "mechanics")
        o->stages.push_back(Stage::mechanics);
      else if (item == "valves")
        o->stages.push_back(Stage::valves);
      else if (item == "joint")
        o->stages.push_back(Stage::joint);
      else
        s.fail("stages", "unknown stage '" + item + "' (expected a comma-separated list of mechanics, valves, joint)");
    }
  }
  o->max_iterations = whole_number(s, "max_iterations", o->max_iterations);
  o->function_tolerance = s.number("function_tolerance", o->function_tolerance);
  o->stop_fraction_of_std_error = s.number("stop_fraction_of_std_error", o->stop_fraction_of_std_error);
  o->valves_equation_error = s.boolean("valves_equation_error", o->valves_equation_error);
  o->friction_grid = s.boolean("friction_grid", o->friction_grid);
  o->segment_repair = s.boolean("segment_repair", o->segment_repair);
  o->drop_force_at_rail = s.boolean("drop_force_at_rail", o->drop_force_at_rail);
  o->friction_restart = s.boolean("friction_restart", o->friction_restart);
  o->joint_state_pass = s.boolean("joint_state_pass", o->joint_state_pass);
  o->coarse_segment_stride = whole_number(s, "coarse_segment_stride", o->coarse_segment_stride);
  o->segment_s = s.number("segment_s", o->segment_s);
  o->continuity_weight = s.number("continuity_weight", o->continuity_weight);
  const std::string loss = s.string("loss", to_string(o->loss));
  if (loss == "none")
    o->loss = Loss::none;
  else if (loss == "huber")
    o->loss = Loss::huber;
  else if (loss == "cauchy")
    o->loss = Loss::cauchy;
  else
    s.fail("loss", "expected \"none\", \"huber\" or \"cauchy\"");
  o->loss_scale = s.number("loss_scale", o->loss_scale);
  o->num_threads = whole_number(s, "num_threads", o->num_threads);
  o->integrator_tolerance_scale = s.number("integrator_tolerance_scale", o->integrator_tolerance_scale);
  o->integrator_fixed_step_s = s.number("integrator_fixed_step_s", o->integrator_fixed_step_s);
  o->min_reciprocal_condition_number = s.number("min_reciprocal_condition_number", o->min_reciprocal_condition_number);
  o->geometry_tolerance = s.number("geometry_tolerance", o->geometry_tolerance);
  o->fail_on_undetermined = s.boolean("fail_on_undetermined", o->fail_on_undetermined);
  o->diagnostic_lags = whole_number(s, "diagnostic_lags", o->diagnostic_lags);
  o->diagnostic_decimation_s = s.number("diagnostic_decimation_s", o->diagnostic_decimation_s);
  s.finish();
}

// Puts IsValid's "section.key: why" on the key's line in the file when the key is there.
[[noreturn]] void refuse_invalid(const toml::table& root, const std::string& source, const std::string& why) {
  const auto colon = why.find(':');
  const std::string key = why.substr(0, colon);
  const toml::node_view<const toml::node> node = root.at_path(key);
  if (node && colon != std::string::npos) {
    const auto& where = node.node()->source().begin;
    throw InputError(located(source, static_cast<int>(where.line), static_cast<int>(where.column),
                             "key '" + key + "'" + why.substr(colon)));
  }
  throw InputError(source + ": " + why);
}

IdentifyOptions read(const toml::table& root_table, const std::string& source) {
  IdentifyOptions o;
  TableReader root(root_table, source);
  if (auto params = root.table("parameters")) {
    params->for_each([&](const std::string& key, const toml::node& node) {
      const auto id = plant::find_param(key);
      if (!id) params->fail(key, "unknown plant parameter");
      read_parameter(*params, key, node, &o.parameters[static_cast<int>(*id)]);
    });
  }
  if (auto solver = root.table("solver")) read_solver(*solver, &o);
  root.finish();
  std::string why;
  if (!o.IsValid(&why)) refuse_invalid(root_table, source, why);
  return o;
}

std::string number_text(double v) {
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, end);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}
}  // namespace

IdentifyOptions load_identify_config(const std::string& path) { return read(parse_toml_file(path), path); }

IdentifyOptions identify_config_from_string(std::string_view text, const std::string& source_name) {
  return read(parse_toml_string(text, source_name), source_name);
}

std::string identify_config_to_toml(const IdentifyOptions& o) {
  std::ostringstream out;
  out << "[solver]\nstages = \"";
  for (std::size_t i = 0; i < o.stages.size(); ++i) out << (i ? ", " : "") << to_string(o.stages[i]);
  out << "\"\nmax_iterations = " << o.max_iterations << "\nfunction_tolerance = " << number_text(o.function_tolerance)
      << "\nstop_fraction_of_std_error = " << number_text(o.stop_fraction_of_std_error)
      << "\nvalves_equation_error = " << (o.valves_equation_error ? "true" : "false")
      << "\nfriction_grid = " << (o.friction_grid ? "true" : "false")
      << "\nsegment_repair = " << (o.segment_repair ? "true" : "false")
      << "\ndrop_force_at_rail = " << (o.drop_force_at_rail ? "true" : "false")
      << "\nfriction_restart = " << (o.friction_restart ? "true" : "false")
      << "\njoint_state_pass = " << (o.joint_state_pass ? "true" : "false")
      << "\ncoarse_segment_stride = " << o.coarse_segment_stride << "\nsegment_s = " << number_text(o.segment_s)
      << "\ncontinuity_weight = " << number_text(o.continuity_weight) << "\nloss = \"" << to_string(o.loss)
      << "\"\nloss_scale = " << number_text(o.loss_scale) << "\nnum_threads = " << o.num_threads
      << "\nintegrator_fixed_step_s = " << number_text(o.integrator_fixed_step_s)
      << "\nintegrator_tolerance_scale = " << number_text(o.integrator_tolerance_scale)
      << "\nmin_reciprocal_condition_number = " << number_text(o.min_reciprocal_condition_number)
      << "\ngeometry_tolerance = " << number_text(o.geometry_tolerance)
      << "\nfail_on_undetermined = " << (o.fail_on_undetermined ? "true" : "false")
      << "\ndiagnostic_lags = " << o.diagnostic_lags
      << "\ndiagnostic_decimation_s = " << number_text(o.diagnostic_decimation_s) << "\n\n[parameters]\n";
  for (const auto& row : plant::param_table()) {
    const ParameterConfig& c = o.parameters[static_cast<int>(row.id)];
    out << row.name << " = { free = " << (c.free ? "true" : "false") << ", start = " << number_text(c.start)
        << ", lower = " << number_text(c.lower) << ", upper = " << number_text(c.upper) << ", scale = \""
        << to_string(c.scale) << "\" }  # " << row.unit << "\n";
  }
  return out.str();
}

}  // namespace pneuforce::identify
