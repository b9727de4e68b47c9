// Reading and writing the [equivalent] table of a controller file.
#include "equivalent_toml.hpp"

#include <filesystem>
#include <sstream>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/core/error.hpp"

namespace pneuforce::controller::detail {

namespace {

// The plant parameters of [equivalent.plant] over `base`; every key must be a parameter name.
plant::Params read_plant_table(TableReader& t, plant::Params p) {
  t.for_each([&](const std::string& key, const toml::node& value) {
    const auto id = plant::find_param(key);
    if (!id) t.fail(key, "unknown plant parameter (see docs/plant.md for the names)");
    const auto number = value.is_integer() ? std::optional<double>(static_cast<double>(*value.value<int64_t>()))
                                           : value.value_exact<double>();
    if (!number) t.fail(key, "expected a number");
    p[*id] = *number;
  });
  return p;
}

// `plant = "file.toml"`: relative to the directory of the controller file.
plant::Params read_plant_file(TableReader& t, const std::string& file) {
  std::filesystem::path path(file);
  if (path.is_relative()) path = std::filesystem::path(t.source()).parent_path() / path;
  plant::Params p;
  try {
    p = plant::load_params_toml(path.string(), plant::simulated_rig_params());
  } catch (const InputError& e) {
    t.fail("plant", std::string("the plant file is refused: ") + e.what());
  }
  return p;
}

}  // namespace

void read_equivalent(TableReader& root, EquivalentControlConfig& e) {
  auto t = root.table("equivalent");
  if (!t) return;
  e.enabled = t->boolean("enabled", e.enabled);
  e.gain = t->number("gain", e.gain);
  e.preview_s = t->number("preview_s", e.preview_s);
  e.friction_share = t->number("friction_share", e.friction_share);
  e.deadband_share = t->number("deadband_share", e.deadband_share);
  e.damping_per_s = t->number("damping_per_s", e.damping_per_s);
  e.damping_washout_hz = t->number("damping_washout_hz", e.damping_washout_hz);
  if (t->has("deadband_inverse")) {
    const std::string name = t->string("deadband_inverse", "");
    const auto mode = parse_deadband_inverse(name);
    if (!mode) t->fail("deadband_inverse", "expected \"equivalent\" or \"total\", got \"" + name + "\"");
    e.deadband_inverse = *mode;
  }
  std::optional<TableReader> plant_table;
  if (t->has("plant")) {
    if (t->raw().get("plant")->is_string()) {
      e.plant = read_plant_file(*t, t->string("plant", ""));
    } else if (t->raw().get("plant")->is_table()) {
      plant_table = t->table("plant");
      e.plant = read_plant_table(*plant_table, plant::simulated_rig_params());
    } else {
      t->fail("plant", "expected a table [equivalent.plant] or a file name (plant = \"plant.toml\")");
    }
  }
  t->finish();
  std::string why;
  if (e.IsValid(&why)) return;
  const std::string key = why.substr(0, why.find(": "));
  const std::string reason = why.substr(why.find(": ") + 2);
  if (key.starts_with("plant.")) {
    const std::string name = key.substr(6);
    if (plant_table && plant_table->has(name)) plant_table->fail(name, reason);
    if (t->has("plant")) t->fail("plant", name + ": " + reason);
  }
  if (t->has(key)) t->fail(key, reason);
  root.fail("equivalent", key + ": " + reason);
}

std::string equivalent_to_toml(const EquivalentControlConfig& e) {
  std::ostringstream out;
  out << "\n[equivalent]\n"
      << "enabled = " << (e.enabled ? "true" : "false") << "\n"
      << "gain = " << exact_double(e.gain) << "  # share of the feedforward mass flows\n"
      << "preview_s = " << exact_double(e.preview_s) << "  # s, beyond the valve lag and the force filter's lag\n"
      << "friction_share = " << exact_double(e.friction_share) << "\n"
      << "deadband_share = " << exact_double(e.deadband_share) << "\n"
      << "damping_per_s = " << exact_double(e.damping_per_s) << "  # 1/s, active damping (0: off)\n"
      << "damping_washout_hz = " << exact_double(e.damping_washout_hz) << "  # Hz, the damping ignores slower errors\n"
      << "deadband_inverse = \"" << to_string(e.deadband_inverse)
      << "\"  # of the feedforward opening alone (equivalent) or of it plus the feedback (total)\n"
      << "\n[equivalent.plant]  # the plant the equivalent control was built for\n";
  for (const plant::ParamInfo& row : plant::param_table())
    out << row.name << " = " << exact_double(e.plant[row.id]) << "  # " << row.unit << "\n";
  return out.str();
}

}  // namespace pneuforce::controller::detail
