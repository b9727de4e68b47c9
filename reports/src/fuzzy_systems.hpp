#pragma once
// The fuzzy gain tuners of a controller TOML as the report draws them (docs/controller.md,
// "The control law", "SMFC: fuzzy gain tuning"): any table holding a system's keys (in_b1,
// in_b2, out_b1, out_b2, input_scale, gain_min, gain_max) is one system, named by its dotted path.
#include <array>
#include <string>
#include <vector>

namespace pneuforce::reports {

struct FuzzySystemView {
  std::string name;  // e.g. "c1", "valve1.alpha1"
  double input_scale = 1.0;
  double in_b1 = 1.0 / 3.0, in_b2 = 2.0 / 3.0;
  double out_b1 = 1.0 / 3.0, out_b2 = 2.0 / 3.0;
  double gain_min = 0.0, gain_max = 1.0;
};

// Systems in file order; `error` gets the TOML parser's message when the text does not parse.
std::vector<FuzzySystemView> fuzzy_systems_from_toml(const std::string& text, std::string* error);

// Membership of z in Zero, Small, Medium, Large for the partition (b1, b2):
// Zero = (0, 0, b1), Small = (0, b1, b2), Medium = (b1, b2, 1), Large = (b2, 1, 1).
std::array<double, 4> memberships(double b1, double b2, double z);

}  // namespace pneuforce::reports
