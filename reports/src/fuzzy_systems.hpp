#pragma once
// The fuzzy gain tuners of a controller TOML as the report draws them (docs/controller.md,
// "The control law", "SMFC: fuzzy gain tuning"), read by the controller's own reader
// (controller::parse_controller_config): every fuzzy system of the controller, named by its
// table ("smfc.c1", "smfc.valve1.alpha1").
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

// Systems in the controller's order (none for PI and SMC); `error` gets the reader's message
// when the text is not a valid controller configuration.
std::vector<FuzzySystemView> fuzzy_systems_from_toml(const std::string& text, std::string* error);

// Membership of z in Zero, Small, Medium, Large for the partition (b1, b2):
// Zero = (0, 0, b1), Small = (0, b1, b2), Medium = (b1, b2, 1), Large = (b2, 1, 1).
std::array<double, 4> memberships(double b1, double b2, double z);

}  // namespace pneuforce::reports
