#pragma once
// Controllers by name ("pi", "smc", "smfc": the built-in defaults) or from a TOML file.
#include <memory>
#include <string>
#include <vector>

#include "pneuforce/controller/controller.hpp"

namespace pneuforce::controller {

// The built-in names, in the order the documentation lists them.
std::vector<std::string> builtin_controller_names();
bool is_builtin_controller(const std::string& name);
// A built-in controller with its documented defaults; throws InputError for an unknown name.
std::unique_ptr<Controller> make_builtin_controller(const std::string& name);
// A built-in name or a controller TOML file (InputError with file, line and key when invalid).
std::unique_ptr<Controller> make_controller(const std::string& name_or_path);

}  // namespace pneuforce::controller
