#pragma once
// Self-contained HTML reports on runs of the workbench (docs/reports.md). The builder takes plain
// data (a RunData per run); store_reader.hpp fills those from the run database. The page holds
// everything it needs (uPlot, its script, the data), so it opens offline from disk.
#include <optional>
#include <string>
#include <vector>

#include "pneuforce/db/rig_log.hpp"
#include "pneuforce/db/store.hpp"

namespace pneuforce::reports {

// What the report knows of one run; any part may be empty, and the section then says so.
struct RunData {
  db::RunInfo info;
  std::vector<db::ParameterRecord> parameters;
  std::vector<db::MetricRecord> metrics;
  std::vector<db::ArtifactRecord> artifacts;
  std::vector<db::LineageRecord> parents;
  db::RigLog samples;  // no rows when the run has none
};

struct ReportOptions {
  std::string title;            // default: "pneuforce report: <ids>"
  std::string generated_at;     // shown in the header, e.g. ISO 8601 UTC; empty = not shown
  // Traces longer than this are drawn as the minimum and maximum of max_points/2 buckets of
  // consecutive samples (peaks survive; docs/reports.md), so that a page of many runs stays a
  // few MB. 2400 points are 1200 buckets, one per pixel of the widest chart (1200 px plot area
  // at the page's 1320 px). Every sample stays in the database and in `pneuforce runs export`.
  std::size_t max_points_per_trace = 2400;
  // Significant digits of sample values in the page (t always gets 10). Five resolve force to
  // 0.01 N at 100 N, pressure to 10 Pa at 300 kPa and position to 1 um at 45 mm: 20 times finer
  // than the simulated rig's 12-bit converters, so the plots lose nothing.
  int significant_digits = 5;
  bool IsValid(std::string* error) const;
};

// Counts of what a report holds, for the CLI's summary and the tests.
struct ReportSummary {
  std::size_t runs = 0;
  std::size_t charts = 0;         // uPlot charts the page draws
  std::size_t heat_maps = 0;      // correlation tables
  std::size_t bytes = 0;
  std::vector<std::string> notes; // what was missing ("r1: no samples"), one line each
  std::string brief() const;      // one line
  std::string full() const;       // the line plus the notes
};

// The whole HTML page. Throws InputError when the options are invalid or `runs` is empty.
std::string build_html_report(const std::vector<RunData>& runs, const ReportOptions& options,
                              ReportSummary* summary = nullptr);

// Builds the page and writes it to `path` (InputError naming the path when it cannot).
ReportSummary write_html_report(const std::vector<RunData>& runs, const ReportOptions& options,
                                const std::string& path);

}  // namespace pneuforce::reports
