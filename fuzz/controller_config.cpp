// The controller TOML loader (controller/config.hpp) on arbitrary bytes. An accepted
// configuration is valid, reads back equal from controller_config_to_toml, builds a
// controller, and that controller commands finite values in [-1, 1] for a few periods.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "fuzz_support.hpp"
#include "pneuforce/controller/config.hpp"

using namespace pneuforce;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  controller::ControllerConfig config;
  if (!fuzz::loads_or_refuses(
          [&] { config = controller::parse_controller_config(fuzz::as_text(data, size), "fuzz.toml"); }))
    return 0;
  std::string why;
  fuzz::check(config.IsValid(&why), "accepted configuration is not valid: " + why);
  const std::string text = controller::controller_config_to_toml(config);
  controller::ControllerConfig again;
  fuzz::check(fuzz::loads_or_refuses([&] { again = controller::parse_controller_config(text, "rewritten.toml"); }),
              "controller_config_to_toml output is refused:\n" + text);
  fuzz::check(again == config, "configuration changes through controller_config_to_toml:\n" + text);
  std::unique_ptr<controller::Controller> ctl;
  fuzz::check(fuzz::loads_or_refuses([&] { ctl = controller::make_controller(config); }),
              "a valid configuration does not build a controller");
  // Every accepted period lies in [1e-6, 1] s since finding F5 (docs/reliability.md: 1e308
  // overflowed the force integral and the command turned NaN), so every one is stepped here.
  ctl->reset({0.0, 40.0, 3e5, 3e5, 0.05}, {50.0});
  const double forces[] = {40.0, 45.0, 400.0, -50.0, 60.0, 0.0, 1e6, 50.0};
  double t = 0.0;
  for (double f : forces) {
    t += ctl->period_s();
    const controller::Command u =
        ctl->step({t, f, 3e5, 3e5, 0.05}, {50.0 + 100.0 * std::min(t, 1.0), 100.0, 0.0, true});
    fuzz::check(u.u1 >= -1.0 && u.u1 <= 1.0 && u.u2 >= -1.0 && u.u2 <= 1.0, "command outside [-1, 1] or NaN");
  }
  return 0;
}
