#include "fuzzy_systems.hpp"

#include "pneuforce/controller/config.hpp"
#include "pneuforce/controller/export.hpp"
#include "pneuforce/core/error.hpp"

namespace pneuforce::reports {
namespace {

// "alpha1_2" -> "smfc.valve2.alpha1", "c1" -> "smfc.c1": the system's table in the TOML.
std::string table_of(const std::string& name) {
  const auto underscore = name.rfind('_');
  if (underscore == std::string::npos) return "smfc." + name;
  return "smfc.valve" + name.substr(underscore + 1) + "." + name.substr(0, underscore);
}

// Rising from `foot` to `peak` then falling to `end`; a zero-width side is a vertical edge.
double triangle(double foot, double peak, double end, double z) {
  if (z == peak) return 1.0;
  if (z < peak) return z <= foot ? 0.0 : (z - foot) / (peak - foot);
  return z >= end ? 0.0 : (end - z) / (end - peak);
}

}  // namespace

std::vector<FuzzySystemView> fuzzy_systems_from_toml(const std::string& text, std::string* error) {
  std::vector<FuzzySystemView> out;
  try {
    // The controller's own reader: its defaults, its validation, its layout.
    const auto config = controller::parse_controller_config(text, "controller TOML");
    for (const auto& system : controller::fuzzy_systems(config)) {
      const controller::FuzzySystemConfig& c = system.config;
      out.push_back(
          {table_of(system.name), c.input_scale, c.in_b1, c.in_b2, c.out_b1, c.out_b2, c.gain_min, c.gain_max});
    }
  } catch (const InputError& e) {
    if (error) *error = e.what();
  }
  return out;
}

std::array<double, 4> memberships(double b1, double b2, double z) {
  return {triangle(0.0, 0.0, b1, z), triangle(0.0, b1, b2, z), triangle(b1, b2, 1.0, z), triangle(b2, 1.0, 1.0, z)};
}

}  // namespace pneuforce::reports
