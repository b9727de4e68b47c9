#pragma once
// The identification's TOML configuration (docs/identification.md has a commented example):
//   [parameters]            every plant parameter by name, either a number (fixed at it) or
//   mass_kg = { free = true, start = 0.6, lower = 0.05, upper = 20, scale = "log" }
//   [solver]                stages, iterations, tolerance, segment length, robust loss, ...
// Keys left out keep the defaults of IdentifyOptions; unknown keys and values out of range are
// refused with file, line, column and key (InputError).
#include <string>
#include <string_view>

#include "pneuforce/identify/identify.hpp"

namespace pneuforce::identify {

IdentifyOptions load_identify_config(const std::string& path);
IdentifyOptions identify_config_from_string(std::string_view text, const std::string& source_name);
// The whole configuration, every parameter spelled out, readable by the two functions above.
std::string identify_config_to_toml(const IdentifyOptions& options);

}  // namespace pneuforce::identify
