// pneuforce controller: export a controller (a built-in or a TOML file) as TOML, or its fuzzy
// tuners as fuzzylite FLL / MATLAB FIS; check a controller file.
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "pneuforce/controller/config.hpp"
#include "pneuforce/controller/export.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/workflow/sources.hpp"

namespace pneuforce::app {
namespace {

struct ExportOptions {
  std::string controller, format = "toml", out;
  int resolution = 10000;
  bool quiet = false;
};

controller::ControllerConfig config_of(const std::string& name_or_path) {
  return workflow::resolve_controller(name_or_path, nullptr, "controller").config;
}

void write_file(const std::string& path, const std::string& text, bool quiet) {
  std::ofstream f(path);
  if (!f) throw InputError("--out: cannot write '" + path + "'");
  f << text;
  if (!f) throw InputError("--out: failed writing '" + path + "'");
  if (!quiet) std::fprintf(stderr, "controller export: wrote %s\n", path.c_str());
}

// PATH "dir/tuned.fll" and system "c1" give "dir/tuned_c1.fll".
std::string system_path(const std::string& out, const std::string& name, const std::string& ext) {
  const auto slash = out.find_last_of('/');
  const auto dot = out.find_last_of('.');
  const std::string stem =
      dot != std::string::npos && (slash == std::string::npos || dot > slash) ? out.substr(0, dot) : out;
  return stem + "_" + name + "." + ext;
}

void run_export(const ExportOptions& o) {
  const auto config = config_of(o.controller);
  if (o.format == "toml") {
    const std::string text = controller::controller_config_to_toml(config);
    if (o.out.empty())
      std::cout << text;
    else
      write_file(o.out, text, o.quiet);
    return;
  }
  if (o.resolution < 1) throw InputError("--resolution: must be >= 1");
  const auto systems = controller::fuzzy_systems(config);
  if (systems.empty())
    throw InputError("--format " + o.format + ": controller '" + o.controller + "' (" +
                     controller::kind_name(config.kind) + ") has no fuzzy systems; only smfc does");
  for (const auto& s : systems) {
    const std::string text = o.format == "fll" ? controller::to_fll(s, o.resolution) : controller::to_fis(s);
    if (o.out.empty()) {
      std::cout << "# ==== pneuforce fuzzy system " << s.name << " (" << s.name << "." << o.format << ") ====\n"
                << text;
    } else {
      write_file(system_path(o.out, s.name, o.format), text, o.quiet);
    }
  }
}

void run_check(const std::string& path, bool json) {
  const auto config = controller::load_controller_config(path);  // InputError names file:line:col
  const auto systems = controller::fuzzy_systems(config);
  const bool shared = config.kind == controller::ControllerKind::smfc && config.smfc.share_valve_tuners;
  if (json) {
    nlohmann::json doc{
        {"file", path}, {"ok", true}, {"kind", controller::kind_name(config.kind)}, {"fuzzy_systems", systems.size()}};
    if (config.kind == controller::ControllerKind::smfc) doc["share_valve_tuners"] = shared;
    std::cout << doc.dump(2) << "\n";
    return;
  }
  std::printf("%s: ok (%s", path.c_str(), controller::kind_name(config.kind));
  if (config.kind == controller::ControllerKind::smfc)
    std::printf(", %zu fuzzy systems, valve tuners %s", systems.size(), shared ? "shared" : "separate");
  std::printf(")\n");
}

void setup(CLI::App& root) {
  CLI::App* cmd = root.add_subcommand("controller", "Export or check a controller configuration");
  cmd->require_subcommand(1);

  auto e = std::make_shared<ExportOptions>();
  CLI::App* ex = cmd->add_subcommand(
      "export",
      "Write a controller as TOML, or its fuzzy tuners as fuzzylite FLL or MATLAB FIS (one file per "
      "system, PATH_<system>.<format>, with --out; all to stdout, each after a '# ==== ...' line, without)");
  ex->add_option("controller", e->controller, "pi, smc, smfc or a controller TOML file")->required();
  ex->add_option("--format", e->format, "toml, fll or fis")
      ->check(CLI::IsMember({"toml", "fll", "fis"}))
      ->capture_default_str();
  ex->add_option("--out", e->out, "Output file (fll/fis: the stem of one file per fuzzy system)");
  ex->add_option("--resolution", e->resolution, "FLL centroid resolution (fuzzylite samples)")->capture_default_str();
  add_quiet_option(ex, &e->quiet);
  ex->callback([e] { run_export(*e); });

  auto path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  CLI::App* ck = cmd->add_subcommand("check", "Validate a controller TOML file (exit 0 when valid)");
  ck->add_option("file", *path, "Controller TOML file")->required();
  add_json_option(ck, json.get());
  ck->callback([path, json] { run_check(*path, *json); });
}

const bool registered = register_command("controller", setup);

}  // namespace
}  // namespace pneuforce::app
