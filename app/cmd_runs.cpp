// pneuforce runs: list, show, compare, export, trace and delete the runs of the database.
#include <charconv>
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

struct RunsOptions {
  std::string db_path;
  bool json = false, quiet = false;
  std::string kind, status, name;
  int limit = 100;
  std::vector<std::string> ids;
  bool only_diff = false, force = false;
  std::string out, format = "csv";
};

nlohmann::json run_json(const db::RunInfo& r) {
  auto config = nlohmann::json::parse(r.config_json, nullptr, false);
  return {{"id", r.id}, {"kind", db::to_string(r.kind)}, {"name", r.name}, {"status", db::to_string(r.status)},
          {"status_reason", r.status_reason}, {"started_at", r.started_at}, {"ended_at", r.ended_at},
          {"software_version", r.software_version}, {"git_commit", r.git_commit}, {"host", r.host},
          {"pid", r.pid}, {"seed", r.seed ? nlohmann::json(*r.seed) : nlohmann::json()},
          {"config", config.is_discarded() ? nlohmann::json(r.config_json) : config}, {"notes", r.notes}};
}

db::RunInfo require_run(db::Store& store, const std::string& id) {
  auto run = store.find_run(id);
  if (!run) throw InputError("run '" + id + "': no such run in " + store.path());
  return *run;
}

void list(const RunsOptions& o) {
  db::RunFilter filter;
  if (!o.kind.empty()) {
    filter.kind = db::run_kind_from_string(o.kind);
    if (!filter.kind) throw InputError("--kind: unknown kind '" + o.kind + "' (expected experiment, identification, tuning, deployment or simulation)");
  }
  if (!o.status.empty()) {
    filter.status = db::run_status_from_string(o.status);
    if (!filter.status) throw InputError("--status: unknown status '" + o.status + "' (expected running, finished, aborted or failed)");
  }
  filter.name_contains = o.name;
  filter.limit = o.limit;
  auto store = db::Store::open(o.db_path);
  const auto runs = store->list_runs(filter);
  if (o.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& r : runs) out.push_back(run_json(r));
    std::cout << out.dump(2) << "\n";
    return;
  }
  std::printf("%-8s  %-14s  %-8s  %-24s  %s\n", "id", "kind", "status", "started_at", "name");
  for (const auto& r : runs)
    std::printf("%-8s  %-14s  %-8s  %-24s  %s\n", r.id.c_str(), db::to_string(r.kind), db::to_string(r.status),
                r.started_at.c_str(), r.name.c_str());
}

nlohmann::json details_json(db::Store& store, const db::RunInfo& r) {
  nlohmann::json doc = run_json(r);
  doc["tags"] = nlohmann::json::object();
  for (const auto& [k, v] : store.tags(r.id)) doc["tags"][k] = v;
  doc["parameters"] = nlohmann::json::array();
  for (const auto& p : store.parameters(r.id))
    doc["parameters"].push_back({{"name", p.name}, {"value", p.value}, {"lower", p.lower ? nlohmann::json(*p.lower) : nlohmann::json()},
                                 {"upper", p.upper ? nlohmann::json(*p.upper) : nlohmann::json()},
                                 {"std_error", p.std_error ? nlohmann::json(*p.std_error) : nlohmann::json()},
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

void show(const RunsOptions& o) {
  auto store = db::Store::open(o.db_path);
  const auto r = require_run(*store, o.ids.front());
  const nlohmann::json doc = details_json(*store, r);
  if (o.json) {
    std::cout << doc.dump(2) << "\n";
    return;
  }
  std::printf("run %s  %s  %s\n", r.id.c_str(), db::to_string(r.kind), r.name.c_str());
  std::printf("  status      %s%s%s\n", db::to_string(r.status), r.status_reason.empty() ? "" : ": ", r.status_reason.c_str());
  std::printf("  started     %s\n  ended       %s\n", r.started_at.c_str(), r.ended_at.empty() ? "-" : r.ended_at.c_str());
  std::printf("  software    %s (%s) on %s, pid %lld\n", r.software_version.c_str(), r.git_commit.c_str(), r.host.c_str(),
              static_cast<long long>(r.pid));
  if (r.seed) std::printf("  seed        %lld\n", static_cast<long long>(*r.seed));
  if (!r.notes.empty()) std::printf("  notes       %s\n", r.notes.c_str());
  std::printf("  config      %s\n", r.config_json.c_str());
  std::printf("  samples     %lld rows\n", static_cast<long long>(doc["samples"].get<std::int64_t>()));
  for (const auto& [k, v] : doc["tags"].items()) std::printf("  tag         %s = %s\n", k.c_str(), v.get<std::string>().c_str());
  for (const auto& p : store->parameters(r.id)) {
    std::printf("  parameter   %-20s %.8g %s", p.name.c_str(), p.value, p.unit.c_str());
    if (p.std_error) std::printf("  +- %.3g", *p.std_error);
    if (p.lower || p.upper) std::printf("  in [%.6g, %.6g]", p.lower.value_or(-HUGE_VAL), p.upper.value_or(HUGE_VAL));
    std::printf("%s\n", p.fixed ? "  (fixed)" : "");
  }
  for (const auto& m : store->metrics(r.id))
    std::printf("  metric      %-28s %.6g\n", (m.scenario.empty() ? m.key : m.scenario + "/" + m.key).c_str(), m.value);
  for (const auto& a : doc["artifacts"])
    std::printf("  artifact    %s (%s, %zu bytes)\n", a["name"].get<std::string>().c_str(), a["media_type"].get<std::string>().c_str(),
                a["bytes"].get<std::size_t>());
  for (const auto& p : store->parents(r.id)) std::printf("  parent      %s (%s)\n", p.parent_id.c_str(), p.role.c_str());
  for (const auto& c : store->children(r.id)) std::printf("  child       %s\n", c.c_str());
}

// Numbers shortened for the eye; the comparison itself is on the exact text.
std::string cell(const std::optional<std::string>& value) {
  if (!value) return "-";
  double v = 0.0;
  auto [end, ec] = std::from_chars(value->data(), value->data() + value->size(), v);
  if (ec == std::errc() && end == value->data() + value->size()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
  }
  return value->size() > 28 ? value->substr(0, 25) + "..." : *value;
}

void compare(const RunsOptions& o) {
  if (o.ids.size() < 2) throw InputError("runs compare: give at least two run ids");
  auto store = db::Store::open(o.db_path);
  const auto table = db::compare_runs(*store, o.ids);
  if (o.json) {
    nlohmann::json rows = nlohmann::json::array();
    for (const auto& row : table.rows) {
      if (o.only_diff && !row.differs) continue;
      nlohmann::json values = nlohmann::json::array();
      for (const auto& v : row.values) values.push_back(v ? nlohmann::json(*v) : nlohmann::json());
      rows.push_back({{"section", row.section}, {"key", row.key}, {"values", values}, {"differs", row.differs}});
    }
    nlohmann::json ids = nlohmann::json::array();
    for (const auto& r : table.runs) ids.push_back(r.id);
    std::cout << nlohmann::json{{"runs", ids}, {"rows", rows}}.dump(2) << "\n";
    return;
  }
  std::printf("%-10s %-30s", "section", "key");
  for (const auto& r : table.runs) std::printf(" %-28s", r.id.c_str());
  std::printf("\n");
  for (const auto& row : table.rows) {
    if (o.only_diff && !row.differs) continue;
    std::printf("%-10s %-30s", row.section.c_str(), row.key.c_str());
    for (const auto& v : row.values) std::printf(" %-28s", cell(v).c_str());
    std::printf("%s\n", row.differs ? "  *" : "");
  }
}

void export_csv(const RunsOptions& o) {
  auto store = db::Store::open(o.db_path);
  const auto r = require_run(*store, o.ids.front());
  const auto format = db::export_format_from_string(o.format);
  if (!format) throw InputError("--format: unknown format '" + o.format + "' (expected csv, mat or mat73)");
  db::export_run(*store, r.id, o.out, *format);
  if (!o.quiet) std::fprintf(stderr, "runs export: run %s -> %s (%lld rows)\n", r.id.c_str(), o.out.c_str(),
                             static_cast<long long>(store->sample_count(r.id)));
}

void show_lineage(const RunsOptions& o) {
  auto store = db::Store::open(o.db_path);
  const auto steps = db::lineage(*store, o.ids.front());
  if (o.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& s : steps)
      out.push_back({{"id", s.run.id}, {"kind", db::to_string(s.run.kind)}, {"name", s.run.name},
                     {"status", db::to_string(s.run.status)}, {"role", s.role}, {"depth", s.depth}});
    std::cout << out.dump(2) << "\n";
    return;
  }
  for (const auto& s : steps)
    std::printf("%*s%s  %-14s %s%s%s\n", 2 * s.depth, "", s.run.id.c_str(), db::to_string(s.run.kind), s.run.name.c_str(),
                s.role.empty() ? "" : "  as ", s.role.c_str());
}

void remove(const RunsOptions& o) {
  auto store = db::Store::open(o.db_path);
  const auto r = require_run(*store, o.ids.front());
  store->delete_run(r.id, o.force);
  if (o.json) std::cout << nlohmann::json{{"deleted", r.id}}.dump() << "\n";
  else std::printf("deleted %s\n", r.id.c_str());
}

CLI::App* sub(CLI::App* runs, const char* name, const char* help, const std::shared_ptr<RunsOptions>& o, void (*fn)(const RunsOptions&)) {
  CLI::App* cmd = runs->add_subcommand(name, help);
  add_db_option(cmd, &o->db_path);
  add_json_option(cmd, &o->json);
  add_quiet_option(cmd, &o->quiet);
  cmd->callback([o, fn] { fn(*o); });
  return cmd;
}

void setup(CLI::App& root) {
  auto o = std::make_shared<RunsOptions>();
  CLI::App* runs = root.add_subcommand("runs", "List, show, compare, export, trace and delete stored runs");
  runs->require_subcommand(1);
  CLI::App* l = sub(runs, "list", "Runs, newest first", o, list);
  l->add_option("--kind", o->kind, "experiment, identification, tuning, deployment or simulation");
  l->add_option("--status", o->status, "running, finished, aborted or failed");
  l->add_option("--name", o->name, "Only runs whose name contains this text");
  l->add_option("--limit", o->limit, "At most this many runs (0: all)")->capture_default_str();
  sub(runs, "show", "Everything about one run", o, show)->add_option("id", o->ids, "Run id or unique prefix")->required()->expected(1);
  CLI::App* c = sub(runs, "compare", "Configuration, parameters and metrics side by side", o, compare);
  c->add_option("ids", o->ids, "Two or more run ids")->required();
  c->add_flag("--only-diff", o->only_diff, "Only the rows that differ between the runs");
  CLI::App* e = sub(runs, "export", "Write a run's samples as a rig log (CSV) or a MATLAB .mat file", o, export_csv);
  e->add_option("id", o->ids, "Run id or unique prefix")->required()->expected(1);
  e->add_option("--out", o->out, "Output file")->required();
  e->add_option("--format", o->format, "csv (rig-log.md), mat (MATLAB v5) or mat73 (MATLAB v7.3)")->capture_default_str();
  sub(runs, "lineage", "The chain from a run back to its experiments", o, show_lineage)
      ->add_option("id", o->ids, "Run id or unique prefix")->required()->expected(1);
  CLI::App* d = sub(runs, "delete", "Delete a run and what it owns (refused while runs derive from it)", o, remove);
  d->add_option("id", o->ids, "Run id or unique prefix")->required()->expected(1);
  d->add_flag("--force", o->force, "Delete even if runs derive from it (their link is dropped) or it is running");
}

const bool registered = register_command("runs", setup);

}  // namespace
}  // namespace pneuforce::app
