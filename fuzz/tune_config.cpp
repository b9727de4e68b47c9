// The tuning TOML loader (tune/config.hpp) on arbitrary bytes. Accepted options are valid, and
// the JSON the run database records for them is well formed.
#include <cstdint>

#include <nlohmann/json.hpp>

#include "fuzz_support.hpp"
#include "pneuforce/tune/config.hpp"

using namespace pneuforce;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const tune::TuneOptions base;
  tune::TuneOptions options;
  if (!fuzz::loads_or_refuses(
          [&] { options = tune::parse_tune_options(fuzz::as_text(data, size), "fuzz-tune.toml", base); }))
    return 0;
  std::string why;
  fuzz::check(options.IsValid(&why), "accepted tuning options are not valid: " + why);
  const std::string json = tune::tune_options_to_json(options);
  fuzz::check(nlohmann::json::accept(json), "tune_options_to_json wrote JSON that does not parse:\n" + json);
  return 0;
}
