#include "pneuforce/controller/factory.hpp"

#include "pneuforce/controller/config.hpp"
#include "pneuforce/core/error.hpp"

namespace pneuforce::controller {

std::vector<std::string> builtin_controller_names() { return {"pi", "smc", "smfc"}; }

bool is_builtin_controller(const std::string& name) {
  for (const auto& n : builtin_controller_names())
    if (n == name) return true;
  return false;
}

std::unique_ptr<Controller> make_builtin_controller(const std::string& name) {
  return make_controller(builtin_controller_config(name));
}

std::unique_ptr<Controller> make_controller(const std::string& name_or_path) {
  if (is_builtin_controller(name_or_path)) return make_builtin_controller(name_or_path);
  if (name_or_path.size() > 5 && name_or_path.ends_with(".toml"))
    return make_controller(load_controller_config(name_or_path));
  throw InputError("unknown controller '" + name_or_path + "' (expected pi, smc, smfc or a controller TOML file)");
}

}  // namespace pneuforce::controller
