// pneuforce import: rig logs (rig-log.md) into the run database, one experiment run per file.
#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/run_io.hpp"
#include "pneuforce/db/store.hpp"

namespace pneuforce::app {
namespace {

struct ImportOptions {
  std::vector<std::string> logs;
  std::string db_path, profile;
  bool json = false, quiet = false;
};

void run(const ImportOptions& o) {
  auto store = db::Store::open(o.db_path);
  const std::optional<db::LogProfile> profile = o.profile.empty() ? std::nullopt : std::optional(db::load_log_profile(o.profile));
  nlohmann::json out = nlohmann::json::array();
  std::size_t refused = 0;
  for (const auto& path : o.logs) {
    // Each file is one transaction: a refused file leaves nothing behind, and the others
    // are still imported.
    try {
      for (const auto& [id, rows, timing] : db::import_log_file(*store, path, profile ? &*profile : nullptr)) {
        if (o.json) out.push_back({{"file", path}, {"id", id}, {"rows", rows}, {"timing", timing}});
        else std::printf("%s  %s  (%zu rows)\n", id.c_str(), path.c_str(), rows);
        if (!o.quiet) std::fprintf(stderr, "import: %s -> run %s%s%s\n", path.c_str(), id.c_str(), timing.empty() ? "" : ": ", timing.c_str());
      }
    } catch (const InputError& e) {
      ++refused;
      std::fprintf(stderr, "pneuforce: error: %s\n", e.what());
      if (o.json) out.push_back({{"file", path}, {"error", e.what()}});
    }
  }
  if (o.json) std::cout << out.dump(2) << "\n";
  if (refused > 0)
    throw CommandFailed(1, "import: " + std::to_string(refused) + " of " + std::to_string(o.logs.size()) +
                               " log(s) refused and not stored" + (refused < o.logs.size() ? "; the others were imported" : ""));
}

void setup(CLI::App& root) {
  auto o = std::make_shared<ImportOptions>();
  CLI::App* cmd = root.add_subcommand("import", "Import rig logs (CSV, rig-log.md) as experiment runs; a bad file is refused whole");
  cmd->add_option("logs", o->logs, "Rig log files (or plain CSV / .mat files with --profile)")->required()->check(CLI::ExistingFile);
  cmd->add_option("--profile", o->profile, "Log profile (TOML, docs/log-profiles.md) mapping the files' columns and units")->check(CLI::ExistingFile);
  add_db_option(cmd, &o->db_path);
  add_json_option(cmd, &o->json);
  add_quiet_option(cmd, &o->quiet);
  cmd->callback([o] { run(*o); });
}

const bool registered = register_command("import", setup);

}  // namespace
}  // namespace pneuforce::app
