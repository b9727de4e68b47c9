// The rig TOML loader (rig/rig_config.hpp) on arbitrary bytes: an accepted configuration is
// one the rig may run (IsValid), everything else is refused with InputError.
#include <cstdint>

#include "fuzz_support.hpp"
#include "pneuforce/rig/rig_config.hpp"

using namespace pneuforce;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  rig::RigConfig config;
  if (!fuzz::loads_or_refuses(
          [&] { config = rig::rig_config_from_string(std::string(fuzz::as_text(data, size)), "fuzz-rig.toml"); }))
    return 0;
  std::string why;
  fuzz::check(config.IsValid(&why), "accepted rig configuration is not valid: " + why);
  return 0;
}
