#include "pneuforce/controller/factory.hpp"

#include "pneuforce/controller/pi.hpp"
#include "pneuforce/core/error.hpp"

namespace pneuforce::controller {

std::vector<std::string> builtin_controller_names() { return {"pi"}; }

bool is_builtin_controller(const std::string& name) {
  for (const auto& n : builtin_controller_names())
    if (n == name) return true;
  return false;
}

std::unique_ptr<Controller> make_builtin_controller(const std::string& name) {
  if (name == "pi") return std::make_unique<PiController>(PiConfig{});
  throw InputError("unknown controller '" + name + "' (expected pi or a controller TOML file)");
}

std::unique_ptr<Controller> make_controller(const std::string& name_or_path) {
  return make_builtin_controller(name_or_path);
}

}  // namespace pneuforce::controller
