// pneuforce report: one self-contained HTML page on one or more runs of the database
// (docs/reports.md), opening offline in any browser.
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <memory>

#include <nlohmann/json.hpp>

#include "command.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/reports/report.hpp"
#include "pneuforce/reports/store_reader.hpp"

namespace pneuforce::app {
namespace {

struct ReportCommandOptions {
  std::vector<std::string> ids;
  std::string out, db_path, title;
  std::size_t max_points = reports::ReportOptions{}.max_points_per_trace;
  bool json = false, quiet = false;
};

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

void run(const ReportCommandOptions& o) {
  if (o.out.empty()) throw InputError("--out: required (the HTML file to write)");
  // Opening a missing database would create an empty one; a report never creates anything.
  if (!std::filesystem::exists(o.db_path)) throw InputError("--db " + o.db_path + ": no such database");
  reports::ReportOptions options;
  options.title = o.title;
  options.generated_at = utc_now();
  options.max_points_per_trace = o.max_points;
  std::string error;
  if (!options.IsValid(&error)) throw InputError("--max-points: " + error);

  auto store = db::Store::open(o.db_path);
  std::vector<reports::RunData> runs;
  for (const auto& id : o.ids) {
    reports::RunData run = reports::load_run_data(*store, id);
    bool seen = false;
    for (const auto& r : runs) seen = seen || r.info.id == run.info.id;
    if (seen) continue;
    if (!o.quiet)
      std::fprintf(stderr, "report: read %s (%s, %zu samples, %zu metrics, %zu artifacts)\n", run.info.id.c_str(),
                   db::to_string(run.info.kind), run.samples.rows(), run.metrics.size(), run.artifacts.size());
    runs.push_back(std::move(run));
  }
  const reports::ReportSummary summary = reports::write_html_report(runs, options, o.out);
  if (!o.quiet)
    for (const auto& note : summary.notes) std::fprintf(stderr, "report: missing: %s\n", note.c_str());
  if (o.json) {
    nlohmann::json ids = nlohmann::json::array();
    for (const auto& r : runs) ids.push_back(r.info.id);
    std::cout << nlohmann::json{{"out", o.out},
                                {"runs", ids},
                                {"charts", summary.charts},
                                {"heat_maps", summary.heat_maps},
                                {"bytes", summary.bytes},
                                {"missing", summary.notes}}
                     .dump(2)
              << "\n";
  } else {
    std::printf("wrote %s: %s\n", o.out.c_str(), summary.brief().c_str());
  }
}

void setup(CLI::App& root) {
  auto o = std::make_shared<ReportCommandOptions>();
  CLI::App* cmd = root.add_subcommand(
      "report", "Write one self-contained HTML report (charts, tables, comparison) on one or more runs");
  cmd->add_option("RUN_ID", o->ids, "Runs by id or unique id prefix; several are also compared side by side")
      ->required();
  cmd->add_option("--out,-o", o->out, "The HTML file to write")->required();
  cmd->add_option("--title", o->title, "Page title (default: the run ids)");
  cmd->add_option("--max-points", o->max_points, "Points per trace above which traces are thinned")
      ->capture_default_str();
  add_db_option(cmd, &o->db_path);
  add_json_option(cmd, &o->json);
  add_quiet_option(cmd, &o->quiet);
  cmd->callback([o] { run(*o); });
}

const bool registered = register_command("report", setup);

}  // namespace
}  // namespace pneuforce::app
