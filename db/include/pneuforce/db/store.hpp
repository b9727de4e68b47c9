#pragma once
// The run database: one SQLite file holding every run of the workbench (experiments,
// identifications, tunings, deployments, simulations) with its parameters, metrics, samples,
// artifacts and lineage. docs/schema.md documents the tables.
//
// This header is the contract the other stages code against; db/src implements it.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "pneuforce/db/rig_log.hpp"

namespace pneuforce::db {

enum class RunKind { experiment, identification, tuning, deployment, simulation };
enum class RunStatus { running, finished, aborted, failed };
const char* to_string(RunKind kind);
const char* to_string(RunStatus status);
std::optional<RunKind> run_kind_from_string(const std::string& text);
std::optional<RunStatus> run_status_from_string(const std::string& text);

struct NewRun {
  RunKind kind = RunKind::simulation;
  std::string name;
  std::string config_json = "{}";  // the run's whole configuration
  std::optional<std::int64_t> seed;
  std::string notes;
};

struct RunInfo {
  std::string id;  // short and stable: 8 lower-case base32 characters, e.g. "k7m2q9xz"
  RunKind kind{};
  std::string name;
  RunStatus status{};
  std::string status_reason;
  std::string started_at, ended_at;  // ISO 8601 UTC
  std::string software_version, git_commit, host;
  std::optional<std::int64_t> seed;
  std::string config_json;
  std::string notes;
  std::string heartbeat_at;  // ISO 8601 UTC, refreshed every second while the owner lives
  std::int64_t pid = 0;      // the owner process on `host`
};

// A running run whose owner stopped beating for this long (or whose owner pid is gone on this
// host) is marked aborted by the next Store::open.
inline constexpr double kHeartbeatPeriod_s = 1.0;
inline constexpr double kStaleHeartbeat_s = 10.0;

struct ParameterRecord {
  std::string name;
  double value = 0.0;
  std::optional<double> lower, upper, std_error;
  bool fixed = false;
  std::string unit;
};

struct MetricRecord {
  std::string scenario;  // "" for a run-wide metric
  std::string key;
  double value = 0.0;
};

struct ArtifactRecord {
  std::string name;        // e.g. "controller.toml", "ceres-summary.txt", "report.html"
  std::string media_type;  // e.g. "application/toml", "text/plain", "text/html"
  std::string content;
};

struct LineageRecord {
  std::string parent_id;
  std::string role;  // e.g. "estimation", "validation", "plant", "controller"
};

struct RunFilter {
  std::optional<RunKind> kind;
  std::optional<RunStatus> status;
  std::string name_contains;
  int limit = 100;
};

// Samples of one run, written off the caller's thread: push() copies a row into a
// preallocated ring and never blocks on the disk (it returns false when the ring is full,
// which the caller counts as a lost sample); a writer thread commits at least every 100 ms.
class SampleWriter {
 public:
  virtual ~SampleWriter() = default;
  // Columns are fixed when the writer is opened; `values` has one value per column.
  virtual bool push(const double* values) noexcept = 0;
  // Blocks until every pushed row is committed.
  virtual void flush() = 0;
  virtual std::uint64_t rows_committed() const = 0;
  virtual std::uint64_t rows_dropped() const = 0;
};

// A Store (one SQLite connection) belongs to the thread that opened it; open one per thread or
// per process as needed: any number of processes may write the same file at once (WAL, busy
// timeout, IMMEDIATE transactions). While a run it created is running, the Store refreshes that
// run's heartbeat every kHeartbeatPeriod_s from a thread of its own; a run still running when
// the Store is destroyed is marked aborted.
class Store {
 public:
  // Opens (creating and migrating when needed) the database at path. A file that is not a
  // database, or a newer schema than this build knows, is refused with a clear InputError and
  // left untouched. Runs left "running" by a dead process are marked aborted on open.
  static std::unique_ptr<Store> open(const std::string& path);
  virtual ~Store() = default;

  virtual std::string create_run(const NewRun& run) = 0;  // status running; returns the id
  virtual void finish_run(const std::string& id, RunStatus status, const std::string& reason = "") = 0;
  virtual void heartbeat(const std::string& id) = 0;

  virtual void add_parameters(const std::string& id, const std::vector<ParameterRecord>& params) = 0;
  virtual void add_metrics(const std::string& id, const std::vector<MetricRecord>& metrics) = 0;
  virtual void add_artifact(const std::string& id, const ArtifactRecord& artifact) = 0;
  virtual void add_lineage(const std::string& id, const std::vector<LineageRecord>& parents) = 0;
  virtual void set_tag(const std::string& id, const std::string& key, const std::string& value) = 0;

  // Samples: either a whole log at once (one transaction) or streamed through a writer.
  virtual void add_samples(const std::string& id, const RigLog& log) = 0;
  virtual std::unique_ptr<SampleWriter> open_sample_writer(const std::string& id,
                                                           const std::vector<std::string>& columns,
                                                           std::size_t ring_rows = 1 << 16) = 0;

  // An id or a unique prefix of one; nullopt when none matches, InputError when ambiguous.
  virtual std::optional<RunInfo> find_run(const std::string& id_or_prefix) = 0;
  virtual std::vector<RunInfo> list_runs(const RunFilter& filter) = 0;
  virtual std::vector<ParameterRecord> parameters(const std::string& id) = 0;
  virtual std::vector<MetricRecord> metrics(const std::string& id) = 0;
  virtual std::vector<ArtifactRecord> artifacts(const std::string& id) = 0;
  virtual std::optional<ArtifactRecord> artifact(const std::string& id, const std::string& name) = 0;
  virtual std::vector<LineageRecord> parents(const std::string& id) = 0;
  virtual std::vector<std::string> children(const std::string& id) = 0;
  // The samples of a run as a rig log (metadata restored from the run's stored metadata).
  virtual RigLog samples(const std::string& id) = 0;

  // A rig log as one finished experiment run (metadata, channels, samples, and the metrics and
  // artifacts given) in one transaction: either all of it is stored or none. Returns the new
  // run's id.
  virtual std::string import_rig_log(const RigLog& log, const NewRun& run, const std::vector<MetricRecord>& metrics,
                                     const std::vector<ArtifactRecord>& artifacts) = 0;
  std::string import_rig_log(const RigLog& log, const NewRun& run) { return import_rig_log(log, run, {}, {}); }
  virtual std::vector<std::pair<std::string, std::string>> tags(const std::string& id) = 0;
  virtual std::int64_t sample_count(const std::string& id) = 0;
  // Marks aborted the running runs whose owner died; Store::open calls it. Returns how many.
  virtual int recover_dead_runs() = 0;
  virtual const std::string& path() const = 0;

  // Deletes a run and what it owns; refuses (InputError) while other runs derive from it
  // unless `force`.
  virtual void delete_run(const std::string& id, bool force) = 0;
};

}  // namespace pneuforce::db
