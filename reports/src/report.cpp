#include "pneuforce/reports/report.hpp"

#include <fstream>

#include "html.hpp"
#include "page.hpp"
#include "pneuforce/core/error.hpp"
#include "sections.hpp"

namespace pneuforce::reports {
namespace {

void add_run(Page& page, const RunData& run) {
  page.body() += "<section class=\"pf-run\" id=\"run-" + escape_html(run.info.id) + "\">\n";
  add_run_header(page, run);
  switch (run.info.kind) {
    case db::RunKind::identification:
      add_identification(page, run);
      add_metrics_table(page, run);
      break;
    case db::RunKind::tuning:
      add_tuning(page, run);
      add_metrics_table(page, run);
      break;
    case db::RunKind::experiment:
      add_time_series(page, run);
      if (!run.metrics.empty()) add_metrics_table(page, run);
      add_parameter_table(page, run);
      break;
    case db::RunKind::deployment:
    case db::RunKind::simulation:
      add_metrics_table(page, run);
      add_time_series(page, run);
      add_deployed_controller(page, run);
      add_parameter_table(page, run);
      break;
  }
  page.body() += "</section>\n";
}

void add_contents(Page& page, const std::vector<RunData>& runs) {
  auto& b = page.body();
  b += "<details class=\"pf-contents\"><summary>The " + std::to_string(runs.size()) + " runs of this report</summary>\n<nav><table><tr><th class=\"pf-text\">run</th><th class=\"pf-text\">kind</th><th class=\"pf-text\">status</th>"
       "<th class=\"pf-text\">started</th></tr>\n";
  for (const auto& r : runs)
    b += "<tr><td class=\"pf-text\"><a href=\"#run-" + escape_html(r.info.id) + "\">" + escape_html(run_label(r)) +
         "</a></td><td class=\"pf-text\">" + db::to_string(r.info.kind) + "</td><td class=\"pf-text\">" +
         db::to_string(r.info.status) + "</td><td class=\"pf-text\">" + escape_html(r.info.started_at) + "</td></tr>\n";
  b += "</table></nav>\n</details>\n";
}

std::string default_title(const std::vector<RunData>& runs) {
  std::string title = "pneuforce report:";
  for (std::size_t i = 0; i < runs.size() && i < 6; ++i) title += " " + runs[i].info.id;
  if (runs.size() > 6) title += " and " + std::to_string(runs.size() - 6) + " more";
  return title;
}

}  // namespace

bool ReportOptions::IsValid(std::string* error) const {
  auto fail = [&](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (max_points_per_trace < 2) return fail("max_points_per_trace: must be at least 2");
  if (significant_digits < 3 || significant_digits > 17) return fail("significant_digits: must be in [3, 17]");
  return true;
}

std::string ReportSummary::brief() const {
  return std::to_string(runs) + " run(s), " + std::to_string(charts) + " chart(s), " + std::to_string(heat_maps) +
         " heat map(s), " + std::to_string(bytes / 1024) + " KiB, " + std::to_string(notes.size()) + " note(s)";
}

std::string ReportSummary::full() const {
  std::string out = brief() + "\n";
  for (const auto& n : notes) out += "  missing: " + n + "\n";
  return out;
}

std::string build_html_report(const std::vector<RunData>& runs, const ReportOptions& options, ReportSummary* summary) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("report options: " + error);
  if (runs.empty()) throw InputError("report: no runs given");
  Page page(options);
  page.set_runs(runs);
  if (runs.size() > 1) {
    add_summary(page, runs);
    add_contents(page, runs);
    add_comparison(page, runs);
  }
  for (const auto& run : runs) add_run(page, run);
  std::string html = page.finish(options.title.empty() ? default_title(runs) : options.title, summary);
  if (summary) summary->runs = runs.size();
  return html;
}

ReportSummary write_html_report(const std::vector<RunData>& runs, const ReportOptions& options, const std::string& path) {
  ReportSummary summary;
  const std::string html = build_html_report(runs, options, &summary);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw InputError(path + ": cannot open for writing");
  out.write(html.data(), static_cast<std::streamsize>(html.size()));
  out.close();
  if (!out) throw InputError(path + ": write failed");
  return summary;
}

}  // namespace pneuforce::reports
