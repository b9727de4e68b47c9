#pragma once
// TuneOptions as a TOML file (docs/tuning.md, "Configuration file") and as JSON for the run
// database. Sections [search], [objective], [parameters] (with [parameters.c1|alpha1|alpha2|
// lambda] and [parameters.bounds]), [robust], [holdout] and [validation]; keys left out keep the values of `base`.
// Unknown keys, wrong types and invalid values are refused as FILE:LINE:COL: key '...': why.
#include <string>
#include <string_view>

#include "pneuforce/tune/tune.hpp"

namespace pneuforce::tune {

TuneOptions load_tune_options(const std::string& path, const TuneOptions& base);
TuneOptions parse_tune_options(std::string_view text, const std::string& source_name, const TuneOptions& base);
// Everything that defines the tuning (not the callbacks), as a JSON object.
std::string tune_options_to_json(const TuneOptions& options);

}  // namespace pneuforce::tune
