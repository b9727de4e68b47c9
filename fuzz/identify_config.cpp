// The identification TOML loader (identify/config.hpp) on arbitrary bytes. Accepted options
// are valid, and their own TOML reads back to the same options (compared through the writer,
// which spells out every parameter and solver setting).
#include <cstdint>

#include "fuzz_support.hpp"
#include "pneuforce/identify/config.hpp"

using namespace pneuforce;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  identify::IdentifyOptions options;
  if (!fuzz::loads_or_refuses(
          [&] { options = identify::identify_config_from_string(fuzz::as_text(data, size), "fuzz-identify.toml"); }))
    return 0;
  std::string why;
  fuzz::check(options.IsValid(&why), "accepted identification options are not valid: " + why);
  const std::string text = identify::identify_config_to_toml(options);
  identify::IdentifyOptions again;
  fuzz::check(fuzz::loads_or_refuses([&] { again = identify::identify_config_from_string(text, "rewritten.toml"); }),
              "identify_config_to_toml output is refused:\n" + text);
  fuzz::check(identify::identify_config_to_toml(again) == text,
              "options change through identify_config_to_toml:\n" + text);
  return 0;
}
