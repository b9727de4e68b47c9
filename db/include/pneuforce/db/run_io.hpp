#pragma once
// Rig logs in and out of the run database, and the views over runs that the CLI shows:
// comparisons side by side and lineage chains.
#include <optional>
#include <string>
#include <vector>

#include "pneuforce/db/store.hpp"

namespace pneuforce::db {

// Reads a log strictly (rig-log.md) and stores it as one finished experiment run in one
// transaction: a bad file raises InputError with its position and leaves the database as it
// was. The run is named after the file (or its "name" metadata key); its configuration JSON
// holds the source path, the metadata and the columns.
std::string import_rig_log_file(Store& store, const std::string& path);
// Writes a run's samples back as a rig log; InputError when the run has none.
void export_run(Store& store, const std::string& id, const std::string& out_path);

// One line of a comparison: a section ("run", "config", "parameter", "metric"), a key, and
// each run's value as text (shortest round-trip for numbers; nullopt when the run lacks it).
struct ComparisonRow {
  std::string section;
  std::string key;
  std::vector<std::optional<std::string>> values;
  bool differs = false;
};

struct RunComparison {
  std::vector<RunInfo> runs;
  std::vector<ComparisonRow> rows;
};

// Configuration (flattened to dotted keys), parameters and metrics side by side. The runs may
// be of different kinds; a key one run lacks is shown empty and counts as a difference.
RunComparison compare_runs(Store& store, const std::vector<std::string>& ids);

struct LineageStep {
  RunInfo run;
  std::string role;  // the role in which this run fed its child ("" for the start)
  int depth = 0;     // 0 for the start, 1 for its parents, ...
};

// The chain from a run back to its experiments, depth first (a run reached twice is listed
// once, at its first place).
std::vector<LineageStep> lineage(Store& store, const std::string& id);

}  // namespace pneuforce::db
