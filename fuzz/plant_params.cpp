// The plant parameter TOML loader (plant/params.hpp) on arbitrary bytes. Accepted parameters
// are physically valid and survive params_to_toml exactly (over a different base, so that
// every value comes from the text).
#include <cstdint>

#include "fuzz_support.hpp"
#include "pneuforce/plant/params.hpp"

using namespace pneuforce;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  plant::Params p;
  if (!fuzz::loads_or_refuses([&] {
        p = plant::params_from_toml_string(fuzz::as_text(data, size), "fuzz.toml", plant::reference_params());
      }))
    return 0;
  std::string why;
  fuzz::check(plant::is_valid(p, &why), "accepted parameters are not valid: " + why);
  const std::string text = plant::params_to_toml(p);
  plant::Params again;
  fuzz::check(fuzz::loads_or_refuses([&] {
                again = plant::params_from_toml_string(text, "rewritten.toml", plant::simulated_rig_params());
              }),
              "params_to_toml output is refused");
  fuzz::check(again.values == p.values, "parameters change through params_to_toml");
  return 0;
}
