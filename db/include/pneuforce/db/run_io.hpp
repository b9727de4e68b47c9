#pragma once
// Rig logs in and out of the run database, and the views over runs that the CLI shows:
// comparisons side by side and lineage chains.
#include <optional>
#include <string>
#include <vector>

#include "pneuforce/db/log_profile.hpp"
#include "pneuforce/db/mat_file.hpp"
#include "pneuforce/db/store.hpp"

namespace pneuforce::db {

// Reads a log strictly (docs/rig-log.md) and stores it as one finished experiment run in one
// transaction: a bad file raises InputError with its position and leaves the database as it
// was. The run is named after the file (or its "name" metadata key); its configuration JSON
// holds the source path, the metadata and the columns.
std::string import_rig_log_file(Store& store, const std::string& path);
// One stored run of an import: a file becomes one run, or one per segment when its profile
// splits at gaps.
struct ImportedRun {
  std::string id;
  std::size_t rows = 0;
  std::string timing;  // TimingReport::BriefReport() ("" for a rig log read as it is)
};

// Imports one file: through `profile` when given (plain CSV or .mat, docs/log-profiles.md),
// else a rig log (docs/rig-log.md) or, for a name ending in .mat, pneuforce's own .mat layout.
// Each run stores the profile's metadata, the timing report as metrics of the scenario
// "import" (jitter_mean_step_s, jitter_std_s, jitter_worst_step_s, resampled, and per measured
// channel change_max_CH, change_rms_CH, interp_error_bound_CH) and, when the rows were
// resampled, the file's own timestamps as the artifact "raw-times.csv". The file is read
// whole before anything is stored: a refused file leaves the database as it was; each run
// (with its samples, metrics and artifact) is stored in one transaction.
std::vector<ImportedRun> import_log_file(Store& store, const std::string& path, const LogProfile* profile);

enum class ExportFormat { csv, mat, mat73 };
// "csv", "mat" (v5) or "mat73"; nullopt for anything else.
std::optional<ExportFormat> export_format_from_string(const std::string& text);

// Writes a run's samples back as a rig log (or a .mat file, mat_file.hpp, with the run's id and
// name added to its metadata); InputError when the run has none.
void export_run(Store& store, const std::string& id, const std::string& out_path,
                ExportFormat format = ExportFormat::csv);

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
