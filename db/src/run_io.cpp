// Import and export of rig logs, and lineage chains.
#include <charconv>
#include <filesystem>
#include <set>

#include <nlohmann/json.hpp>

#include "pneuforce/core/error.hpp"
#include "pneuforce/db/run_io.hpp"

namespace pneuforce::db {
namespace {

std::optional<std::int64_t> integer_meta(const RigLog& log, const std::string& key) {
  const auto text = log.meta(key);
  if (!text) return std::nullopt;
  std::int64_t value = 0;
  auto [end, ec] = std::from_chars(text->data(), text->data() + text->size(), value);
  if (ec != std::errc() || end != text->data() + text->size()) return std::nullopt;
  return value;
}

}  // namespace

std::string import_rig_log_file(Store& store, const std::string& path) {
  const RigLog log = read_rig_log(path);
  NewRun run;
  run.kind = RunKind::experiment;
  run.name = log.meta("name").value_or(std::filesystem::path(path).stem().string());
  run.seed = integer_meta(log, "seed");
  nlohmann::ordered_json metadata = nlohmann::ordered_json::object();
  for (const auto& [key, value] : log.metadata) metadata[key] = value;
  std::error_code ec;
  const auto absolute = std::filesystem::absolute(path, ec);
  run.config_json = nlohmann::ordered_json{{"source_file", ec ? path : absolute.string()},
                                   {"metadata", metadata},
                                   {"columns", log.columns},
                                   {"rows", log.rows()}}
                        .dump();
  return store.import_rig_log(log, run);
}

void export_run(Store& store, const std::string& id, const std::string& out_path) {
  const auto run = store.find_run(id);
  if (!run) throw InputError("run '" + id + "': no such run in " + store.path());
  const RigLog log = store.samples(run->id);
  if (log.columns.empty()) throw InputError("run " + run->id + ": has no samples to export");
  write_rig_log(log, out_path);
}

std::vector<LineageStep> lineage(Store& store, const std::string& id) {
  const auto start = store.find_run(id);
  if (!start) throw InputError("run '" + id + "': no such run in " + store.path());
  std::vector<LineageStep> steps;
  std::set<std::string> seen;
  // Depth first with an explicit stack, so that a deep chain cannot overflow the call stack.
  std::vector<LineageStep> stack{{*start, "", 0}};
  while (!stack.empty()) {
    LineageStep step = std::move(stack.back());
    stack.pop_back();
    if (!seen.insert(step.run.id).second) continue;
    const auto parents = store.parents(step.run.id);
    for (auto it = parents.rbegin(); it != parents.rend(); ++it)
      if (auto parent = store.find_run(it->parent_id)) stack.push_back({*parent, it->role, step.depth + 1});
    steps.push_back(std::move(step));
  }
  return steps;
}

}  // namespace pneuforce::db
