// pneuforce runs: list, show, compare, export, trace and delete the runs of the database.
#include <cstdio>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/run_io.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/workflow/runs.hpp"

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

using workflow::require_run;

void list(const RunsOptions& o) {
  const db::RunFilter filter = workflow::run_filter(o.kind, o.status, o.name, o.limit);
  auto store = db::Store::open(o.db_path);
  const auto runs = store->list_runs(filter);
  if (o.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& r : runs) out.push_back(workflow::run_json(r));
    std::cout << out.dump(2) << "\n";
    return;
  }
  std::printf("%-8s  %-14s  %-8s  %-24s  %s\n", "id", "kind", "status", "started_at", "name");
  for (const auto& r : runs)
    std::printf("%-8s  %-14s  %-8s  %-24s  %s\n", r.id.c_str(), db::to_string(r.kind), db::to_string(r.status),
                r.started_at.c_str(), r.name.c_str());
}

void show(const RunsOptions& o) {
  auto store = db::Store::open(o.db_path);
  const auto r = require_run(*store, o.ids.front());
  const nlohmann::json doc = workflow::run_details_json(*store, r);
  if (o.json) {
    std::cout << doc.dump(2) << "\n";
    return;
  }
  std::cout << workflow::run_report(r, doc);
}

void compare(const RunsOptions& o) {
  if (o.ids.size() < 2) throw InputError("runs compare: give at least two run ids");
  auto store = db::Store::open(o.db_path);
  if (o.json) {
    std::cout << workflow::compare_json(*store, o.ids, o.only_diff).dump(2) << "\n";
    return;
  }
  std::cout << workflow::compare_report(*store, o.ids, o.only_diff);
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
  if (o.json) {
    std::cout << workflow::lineage_json(*store, o.ids.front()).dump(2) << "\n";
    return;
  }
  for (const auto& s : db::lineage(*store, o.ids.front()))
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
