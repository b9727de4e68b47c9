#include "pneuforce/workflow/runs.hpp"

#include "pneuforce/core/error.hpp"
#include "pneuforce/db/run_io.hpp"

namespace pneuforce::workflow {

namespace {
nlohmann::json optional(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }
}  // namespace

db::RunInfo require_run(db::Store& store, const std::string& id) {
  auto run = store.find_run(id);
  if (!run) throw InputError("run '" + id + "': no such run in " + store.path());
  return *run;
}

db::RunFilter run_filter(const std::string& kind, const std::string& status, const std::string& name, int limit) {
  db::RunFilter filter;
  if (!kind.empty()) {
    filter.kind = db::run_kind_from_string(kind);
    if (!filter.kind)
      throw InputError("--kind: unknown kind '" + kind + "' (expected experiment, identification, tuning, deployment or simulation)");
  }
  if (!status.empty()) {
    filter.status = db::run_status_from_string(status);
    if (!filter.status) throw InputError("--status: unknown status '" + status + "' (expected running, finished, aborted or failed)");
  }
  filter.name_contains = name;
  filter.limit = limit;
  return filter;
}

nlohmann::json run_json(const db::RunInfo& r) {
  auto config = nlohmann::json::parse(r.config_json, nullptr, false);
  return {{"id", r.id}, {"kind", db::to_string(r.kind)}, {"name", r.name}, {"status", db::to_string(r.status)},
          {"status_reason", r.status_reason}, {"started_at", r.started_at}, {"ended_at", r.ended_at},
          {"software_version", r.software_version}, {"git_commit", r.git_commit}, {"host", r.host},
          {"pid", r.pid}, {"seed", r.seed ? nlohmann::json(*r.seed) : nlohmann::json()},
          {"config", config.is_discarded() ? nlohmann::json(r.config_json) : config}, {"notes", r.notes}};
}

nlohmann::json run_details_json(db::Store& store, const db::RunInfo& r) {
  nlohmann::json doc = run_json(r);
  doc["tags"] = nlohmann::json::object();
  for (const auto& [k, v] : store.tags(r.id)) doc["tags"][k] = v;
  doc["parameters"] = nlohmann::json::array();
  for (const auto& p : store.parameters(r.id))
    doc["parameters"].push_back({{"name", p.name}, {"value", p.value}, {"lower", optional(p.lower)},
                                 {"upper", optional(p.upper)}, {"std_error", optional(p.std_error)},
                                 {"fixed", p.fixed}, {"unit", p.unit}});
  doc["metrics"] = nlohmann::json::array();
  for (const auto& m : store.metrics(r.id)) doc["metrics"].push_back({{"scenario", m.scenario}, {"key", m.key}, {"value", m.value}});
  doc["artifacts"] = nlohmann::json::array();
  for (const auto& a : store.artifacts(r.id))
    doc["artifacts"].push_back({{"name", a.name}, {"media_type", a.media_type}, {"bytes", a.content.size()}});
  doc["parents"] = nlohmann::json::array();
  for (const auto& p : store.parents(r.id)) doc["parents"].push_back({{"id", p.parent_id}, {"role", p.role}});
  doc["children"] = store.children(r.id);
  doc["samples"] = store.sample_count(r.id);
  return doc;
}

nlohmann::json lineage_json(db::Store& store, const std::string& id) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& s : db::lineage(store, id))
    out.push_back({{"id", s.run.id}, {"kind", db::to_string(s.run.kind)}, {"name", s.run.name},
                   {"status", db::to_string(s.run.status)}, {"role", s.role}, {"depth", s.depth}});
  return out;
}

nlohmann::json compare_json(db::Store& store, const std::vector<std::string>& ids, bool only_diff) {
  const auto table = db::compare_runs(store, ids);
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& row : table.rows) {
    if (only_diff && !row.differs) continue;
    nlohmann::json values = nlohmann::json::array();
    for (const auto& v : row.values) values.push_back(v ? nlohmann::json(*v) : nlohmann::json());
    rows.push_back({{"section", row.section}, {"key", row.key}, {"values", values}, {"differs", row.differs}});
  }
  nlohmann::json run_ids = nlohmann::json::array();
  for (const auto& r : table.runs) run_ids.push_back(r.id);
  return {{"runs", run_ids}, {"rows", rows}};
}

}  // namespace pneuforce::workflow
