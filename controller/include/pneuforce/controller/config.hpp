#pragma once
// A controller as a TOML document (docs/controller.md): `kind = "pi" | "smc" | "smfc"`, the
// shared `period_s` and `filter_hz`, and the kind's sections ([pi]; [smc], [smc.beta];
// [smfc], [smfc.c1], [smfc.valve1.alpha1|alpha2|lambda|beta], [smfc.valve2.*]; [friction]).
// Keys left out take the built-in defaults of that kind. Loading refuses unknown keys, wrong
// types and invalid values with FILE:LINE:COL and the key (InputError); saving writes every
// value with the shortest decimal that reads back to the same double, so load(save(c)) == c.
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "pneuforce/controller/controller.hpp"
#include "pneuforce/controller/pi.hpp"
#include "pneuforce/controller/smfc.hpp"

namespace pneuforce::controller {

enum class ControllerKind { pi, smc, smfc };
const char* kind_name(ControllerKind kind);

struct ControllerConfig {
  ControllerKind kind = ControllerKind::pi;
  PiConfig pi;      // used when kind == pi
  SmcConfig smc;    // kind == smc
  SmfcConfig smfc;  // kind == smfc (valve[1] == valve[0] when the tuners are shared)
  bool IsValid(std::string* error) const;
  friend bool operator==(const ControllerConfig&, const ControllerConfig&) = default;
};

// The equivalent control of the configured kind (c.pi's, c.smc's or c.smfc's).
EquivalentControlConfig& equivalent_of(ControllerConfig& c);
const EquivalentControlConfig& equivalent_of(const ControllerConfig& c);
// An SMFC whose eps and damping follow its rate schedule (they replace eps and damping_per_s).
inline bool rate_scheduled(const ControllerConfig& c) {
  return c.kind == ControllerKind::smfc && c.smfc.rate_schedule.enabled;
}

// The built-in "pi", "smc", "smfc" with their documented defaults (InputError otherwise).
ControllerConfig builtin_controller_config(const std::string& name);
ControllerConfig load_controller_config(const std::string& path);
ControllerConfig parse_controller_config(std::string_view text, const std::string& source_name);
std::string controller_config_to_toml(const ControllerConfig& config);
std::unique_ptr<Controller> make_controller(const ControllerConfig& config);

// Shortest decimal text that parses back to exactly `value`, always with a '.' or an exponent
// so that TOML reads it as a float.
std::string exact_double(double value);

}  // namespace pneuforce::controller
