#pragma once
// The model behind a report's summary (summary_section.cpp): deployment runs grouped by their
// controller's lineage, and the headline figures per group over the reference cases and the
// held-out cases. Plain functions on RunData, so that tests can check them without HTML.
#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "pneuforce/reports/report.hpp"

namespace pneuforce::reports {

// The six reference cases of docs/scenarios.md (what tuning optimises: in sample).
bool is_reference_case(const std::string& scenario);
std::optional<double> metric_of(const RunData& run, const std::string& scenario, const std::string& key);

// The runs of one controller: a tuned controller is its tuning run (the deployments' parent
// with role "controller"); an untuned one is its source ("smfc", "pi", a file).
struct ControllerGroup {
  std::string key;
  std::string kind;             // "smfc", "smc", "pi" (or "" when unknown)
  std::string label;            // "SMFC tuned in kjt6fa31", "SMFC hand-set default"
  std::string tuning_run_id;    // "" when not tuned
  bool hand_set_default = false;  // the built-in SMFC: tuning's usual start
  std::map<std::string, const RunData*> runs;  // scenario -> run
};
// Deployment and simulation runs in order of first appearance; other kinds are skipped.
std::vector<ControllerGroup> controller_groups(const std::vector<RunData>& runs);

struct Aggregate {
  double value = 0.0;
  std::size_t cases = 0;
};

struct HeadlineRow {
  const ControllerGroup* group = nullptr;
  std::optional<Aggregate> reference_iae, reference_rmse, held_out_iae, held_out_rmse;
  std::optional<double> improvement_pct;  // tuned against its start, IAE
  std::string improvement_html;           // the cell: figure and basis, or why there is none
};

struct CaseLoss {
  std::string scenario, winner;  // a reference case the best did not win, and who did
};

struct Headline {
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);
  std::vector<HeadlineRow> rows;
  std::size_t reference_cases = 0, held_out_cases = 0;
  std::size_t best_reference_iae = npos, best_reference_rmse = npos, best_held_out_iae = npos, best_held_out_rmse = npos;
  std::vector<CaseLoss> lost;  // where the best on the reference cases lost
};
Headline headline(const std::vector<ControllerGroup>& groups, const std::vector<RunData>& runs);
// One or two sentences (HTML-escaped): what won, by how much, where it lost, held out or not.
std::string verdict(const Headline& h);

}  // namespace pneuforce::reports
