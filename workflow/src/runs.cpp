#include "pneuforce/workflow/runs.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

#include "pneuforce/core/error.hpp"
#include "pneuforce/db/run_io.hpp"

namespace pneuforce::workflow {

namespace {
std::string format(const char* fmt, auto... args) {
  std::string text(static_cast<std::size_t>(std::snprintf(nullptr, 0, fmt, args...)), '\0');
  std::snprintf(text.data(), text.size() + 1, fmt, args...);
  return text;
}

// Numbers shortened for the eye; the comparison itself is on the exact text.
std::string cell(const std::optional<std::string>& value) {
  if (!value) return "-";
  double v = 0.0;
  auto [end, ec] = std::from_chars(value->data(), value->data() + value->size(), v);
  if (ec == std::errc() && end == value->data() + value->size()) return format("%.6g", v);
  return value->size() > 28 ? value->substr(0, 25) + "..." : *value;
}

std::string text_of(const nlohmann::json& j, const char* key) {
  return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : "";
}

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
      throw InputError("--kind: unknown kind '" + kind +
                       "' (expected experiment, identification, tuning, deployment or simulation)");
  }
  if (!status.empty()) {
    filter.status = db::run_status_from_string(status);
    if (!filter.status)
      throw InputError("--status: unknown status '" + status + "' (expected running, finished, aborted or failed)");
  }
  filter.name_contains = name;
  filter.limit = limit;
  return filter;
}

nlohmann::json run_json(const db::RunInfo& r) {
  auto config = nlohmann::json::parse(r.config_json, nullptr, false);
  return {{"id", r.id},
          {"kind", db::to_string(r.kind)},
          {"name", r.name},
          {"status", db::to_string(r.status)},
          {"status_reason", r.status_reason},
          {"started_at", r.started_at},
          {"ended_at", r.ended_at},
          {"software_version", r.software_version},
          {"git_commit", r.git_commit},
          {"host", r.host},
          {"pid", r.pid},
          {"seed", r.seed ? nlohmann::json(*r.seed) : nlohmann::json()},
          {"config", config.is_discarded() ? nlohmann::json(r.config_json) : config},
          {"notes", r.notes}};
}

nlohmann::json run_details_json(db::Store& store, const db::RunInfo& r) {
  nlohmann::json doc = run_json(r);
  doc["tags"] = nlohmann::json::object();
  for (const auto& [k, v] : store.tags(r.id)) doc["tags"][k] = v;
  doc["parameters"] = nlohmann::json::array();
  for (const auto& p : store.parameters(r.id))
    doc["parameters"].push_back({{"name", p.name},
                                 {"value", p.value},
                                 {"lower", optional(p.lower)},
                                 {"upper", optional(p.upper)},
                                 {"std_error", optional(p.std_error)},
                                 {"fixed", p.fixed},
                                 {"unit", p.unit}});
  doc["metrics"] = nlohmann::json::array();
  for (const auto& m : store.metrics(r.id))
    doc["metrics"].push_back({{"scenario", m.scenario}, {"key", m.key}, {"value", m.value}});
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
    out.push_back({{"id", s.run.id},
                   {"kind", db::to_string(s.run.kind)},
                   {"name", s.run.name},
                   {"status", db::to_string(s.run.status)},
                   {"role", s.role},
                   {"depth", s.depth}});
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

std::string run_report(const db::RunInfo& run, const nlohmann::json& d) {
  const std::string reason = text_of(d, "status_reason"), ended = text_of(d, "ended_at"), notes = text_of(d, "notes");
  std::string r =
      format("run %s  %s  %s\n", text_of(d, "id").c_str(), text_of(d, "kind").c_str(), text_of(d, "name").c_str());
  r += format("  status      %s%s%s\n", text_of(d, "status").c_str(), reason.empty() ? "" : ": ", reason.c_str());
  r += format("  started     %s\n  ended       %s\n", text_of(d, "started_at").c_str(),
              ended.empty() ? "-" : ended.c_str());
  r += format("  software    %s (%s) on %s, pid %lld\n", text_of(d, "software_version").c_str(),
              text_of(d, "git_commit").c_str(), text_of(d, "host").c_str(), d.value("pid", 0LL));
  if (d["seed"].is_number()) r += format("  seed        %lld\n", d["seed"].get<long long>());
  if (!notes.empty()) r += format("  notes       %s\n", notes.c_str());
  r += "  config      " + run.config_json + "\n";
  r += format("  samples     %lld rows\n", d.value("samples", 0LL));
  for (const auto& [k, v] : d["tags"].items())
    r += format("  tag         %s = %s\n", k.c_str(), v.get<std::string>().c_str());
  for (const auto& p : d["parameters"]) {
    r += format("  parameter   %-20s %.8g %s", text_of(p, "name").c_str(), p["value"].get<double>(),
                text_of(p, "unit").c_str());
    if (p["std_error"].is_number()) r += format("  +- %.3g", p["std_error"].get<double>());
    if (p["lower"].is_number() || p["upper"].is_number())
      r += format("  in [%.6g, %.6g]", p["lower"].is_number() ? p["lower"].get<double>() : -HUGE_VAL,
                  p["upper"].is_number() ? p["upper"].get<double>() : HUGE_VAL);
    r += p["fixed"].get<bool>() ? "  (fixed)\n" : "\n";
  }
  for (const auto& m : d["metrics"]) {
    const std::string scenario = text_of(m, "scenario"), key = text_of(m, "key");
    r += format("  metric      %-28s %.6g\n", (scenario.empty() ? key : scenario + "/" + key).c_str(),
                m["value"].get<double>());
  }
  for (const auto& a : d["artifacts"])
    r += format("  artifact    %s (%s, %zu bytes)\n", text_of(a, "name").c_str(), text_of(a, "media_type").c_str(),
                a["bytes"].get<std::size_t>());
  for (const auto& p : d["parents"])
    r += format("  parent      %s (%s)\n", text_of(p, "id").c_str(), text_of(p, "role").c_str());
  for (const auto& c : d["children"]) r += format("  child       %s\n", c.get<std::string>().c_str());
  return r;
}

std::string compare_report(db::Store& store, const std::vector<std::string>& ids, bool only_diff) {
  const auto table = db::compare_runs(store, ids);
  std::string r = format("%-10s %-30s", "section", "key");
  for (const auto& run : table.runs) r += format(" %-28s", run.id.c_str());
  r += "\n";
  for (const auto& row : table.rows) {
    if (only_diff && !row.differs) continue;
    r += format("%-10s %-30s", row.section.c_str(), row.key.c_str());
    for (const auto& v : row.values) r += format(" %-28s", cell(v).c_str());
    r += row.differs ? "  *\n" : "\n";
  }
  return r;
}

}  // namespace pneuforce::workflow
