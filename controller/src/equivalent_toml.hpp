#pragma once
// The [equivalent] table of a controller file (docs/controller.md, "Equivalent control"):
// private to the controller's loader and writer.
#include <string>

#include "pneuforce/controller/equivalent_control.hpp"
#include "pneuforce/core/toml_reader.hpp"

namespace pneuforce::controller::detail {

// Reads [equivalent] from the controller document's root over `e`. The plant is either the
// table [equivalent.plant] (names of plant/params.hpp, over simulated_rig_params()) or
// `plant = "file.toml"` relative to the controller file (plant::load_params_toml).
void read_equivalent(TableReader& root, EquivalentControlConfig& e);

// [equivalent] and [equivalent.plant] with every parameter embedded, exactly round-trippable.
std::string equivalent_to_toml(const EquivalentControlConfig& e);

}  // namespace pneuforce::controller::detail
