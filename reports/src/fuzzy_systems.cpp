#include "fuzzy_systems.hpp"

#include <algorithm>

#include <toml++/toml.h>

namespace pneuforce::reports {
namespace {

const char* const kSystemKeys[] = {"in_b1", "in_b2", "out_b1", "out_b2", "input_scale", "gain_min", "gain_max"};

bool is_system(const toml::table& t) {
  return std::any_of(std::begin(kSystemKeys), std::end(kSystemKeys), [&](const char* k) {
    const auto* node = t.get(k);
    return node && (node->is_floating_point() || node->is_integer());
  });
}

void read_value(const toml::table& t, const char* key, double& out) {
  if (auto v = t[key].value<double>()) out = *v;
}

void collect(const toml::table& table, const std::string& prefix, std::vector<FuzzySystemView>& out) {
  if (is_system(table)) {
    FuzzySystemView s;
    s.name = prefix.empty() ? "(top level)" : prefix;
    read_value(table, "input_scale", s.input_scale);
    read_value(table, "in_b1", s.in_b1);
    read_value(table, "in_b2", s.in_b2);
    read_value(table, "out_b1", s.out_b1);
    read_value(table, "out_b2", s.out_b2);
    read_value(table, "gain_min", s.gain_min);
    read_value(table, "gain_max", s.gain_max);
    out.push_back(s);
  }
  for (const auto& [key, node] : table) {
    const std::string path = prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
    if (const auto* sub = node.as_table()) collect(*sub, path, out);
  }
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
    const toml::table doc = toml::parse(text);
    collect(doc, "", out);
  } catch (const toml::parse_error& e) {
    if (error) *error = std::string(e.description());
  }
  return out;
}

std::array<double, 4> memberships(double b1, double b2, double z) {
  return {triangle(0.0, 0.0, b1, z), triangle(0.0, b1, b2, z), triangle(b1, b2, 1.0, z), triangle(b2, 1.0, 1.0, z)};
}

}  // namespace pneuforce::reports
