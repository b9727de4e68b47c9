#pragma once
// The sections of a report, one function per kind of content. Each writes into the page and,
// when the run lacks what it shows, says so in the page instead of failing.
#include <map>
#include <optional>
#include <utility>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "page.hpp"
#include "pneuforce/reports/report.hpp"

namespace pneuforce::reports {

// "r7k2m9 (name)" for headings and notes.
std::string run_label(const RunData& run);

// Identity, provenance, lineage and the list of artifacts.
void add_run_header(Page& page, const RunData& run);
// The run's metrics: a row per scenario, a column per key.
void add_metrics_table(Page& page, const RunData& run);
// What an identification knows of a parameter beyond its record.
struct ParameterExtra {
  std::optional<double> start;
  std::optional<std::pair<double, double>> ci95;  // the identification's own interval
  bool undetermined = false;
};
// The run's parameters with bounds, standard errors and 95 % intervals.
void add_parameter_table(Page& page, const RunData& run, const std::map<std::string, ParameterExtra>* extras = nullptr);
// Reference and measured force, error, valve commands, sliding variable, adapted gains.
void add_time_series(Page& page, const RunData& run);
// Measured against simulated channels per log, residuals, correlation heat map.
void add_identification(Page& page, const RunData& run);
// Best cost against evaluations, membership functions and gain ranges before and after.
void add_tuning(Page& page, const RunData& run);
// The fuzzy tuners of the run's controller.toml, when it has any (deployments, simulations).
void add_deployed_controller(Page& page, const RunData& run);
// Several runs: metrics side by side with the best per row marked, bars per scenario.
void add_comparison(Page& page, const std::vector<RunData>& runs);
// Several runs: the first screen (chain, headline table per controller, verdict, the paper's
// figures for the best controller against the hand-set default).
void add_summary(Page& page, const std::vector<RunData>& runs);

// Keys whose value equals an earlier key's at every (scenario, run) where either is stored
// (rmse_pct repeats rmse_n when every reference spans 100 N): key -> the key it repeats.
std::map<std::string, std::string> repeated_keys(const std::vector<const RunData*>& runs, const std::vector<std::string>& keys);
// One line naming the repeated keys left out, and why ("" when none).
std::string repeated_note(const std::map<std::string, std::string>& repeated);

// The artifact called `name`, or nullptr.
const db::ArtifactRecord* find_artifact(const RunData& run, const std::string& name);
// The artifact parsed as JSON; nullopt (and a note on the page) when absent or malformed.
std::optional<nlohmann::json> json_artifact(Page& page, const RunData& run, const std::string& name);

// Metric keys in the order of scenarios.md, then any others in order of appearance.
std::vector<std::string> ordered_metric_keys(const std::vector<db::MetricRecord>& metrics);
// The metrics of scenarios.md (rmse_n ... air_g): the ones compared with bar charts.
bool is_tracking_metric(const std::string& key);
// Scenario names in order of appearance ("" = run-wide).
std::vector<std::string> ordered_scenarios(const std::vector<db::MetricRecord>& metrics);

}  // namespace pneuforce::reports
