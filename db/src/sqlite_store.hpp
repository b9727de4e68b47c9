#pragma once
// The SQLite implementation of Store (store.hpp). One connection, used from the thread that
// owns the Store; a heartbeat thread with its own connection keeps this process's running
// runs alive, and each SampleWriter has its own connection on its writer thread.
#include <condition_variable>
#include <mutex>
#include <set>
#include <thread>

#include "pneuforce/db/store.hpp"
#include "sqlite.hpp"

namespace pneuforce::db {

// Keeps heartbeat_at fresh for the runs this process has open, so that another process can
// tell a live run from one whose owner died.
class Heartbeat {
 public:
  explicit Heartbeat(std::string path);
  ~Heartbeat();
  void add(const std::string& id);
  void remove(const std::string& id);
  std::vector<std::string> ids() const;

 private:
  void loop();
  std::string path_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::set<std::string> ids_;
  bool stop_ = false;
  std::thread thread_;
};

class SqliteStore final : public Store {
 public:
  explicit SqliteStore(const std::string& path);
  ~SqliteStore() override;

  std::string create_run(const NewRun& run) override;
  void finish_run(const std::string& id, RunStatus status, const std::string& reason) override;
  void heartbeat(const std::string& id) override;

  void add_parameters(const std::string& id, const std::vector<ParameterRecord>& params) override;
  void add_metrics(const std::string& id, const std::vector<MetricRecord>& metrics) override;
  void add_artifact(const std::string& id, const ArtifactRecord& artifact) override;
  void add_lineage(const std::string& id, const std::vector<LineageRecord>& parents) override;
  void set_tag(const std::string& id, const std::string& key, const std::string& value) override;

  void add_samples(const std::string& id, const RigLog& log) override;
  std::unique_ptr<SampleWriter> open_sample_writer(const std::string& id, const std::vector<std::string>& columns,
                                                   std::size_t ring_rows) override;
  using Store::import_rig_log;
  std::string import_rig_log(const RigLog& log, const NewRun& run, const std::vector<MetricRecord>& metrics,
                             const std::vector<ArtifactRecord>& artifacts) override;

  std::optional<RunInfo> find_run(const std::string& id_or_prefix) override;
  std::vector<RunInfo> list_runs(const RunFilter& filter) override;
  std::vector<ParameterRecord> parameters(const std::string& id) override;
  std::vector<MetricRecord> metrics(const std::string& id) override;
  std::vector<ArtifactRecord> artifacts(const std::string& id) override;
  std::optional<ArtifactRecord> artifact(const std::string& id, const std::string& name) override;
  std::vector<LineageRecord> parents(const std::string& id) override;
  std::vector<std::string> children(const std::string& id) override;
  std::vector<std::pair<std::string, std::string>> tags(const std::string& id) override;
  RigLog samples(const std::string& id) override;
  std::int64_t sample_count(const std::string& id) override;
  void delete_run(const std::string& id, bool force) override;
  int recover_dead_runs() override;
  const std::string& path() const override { return db_.path(); }

 private:
  // Inside an open transaction.
  std::string insert_run(const NewRun& run);
  void insert_samples(std::int64_t run_no, const std::string& id, const RigLog& log);
  void insert_metrics(const std::string& id, const std::vector<MetricRecord>& metrics);
  void insert_artifact(const std::string& id, const ArtifactRecord& artifact);
  std::int64_t run_no(const std::string& id);  // throws InputError for an unknown id
  std::string resolve(const std::string& id_or_prefix);

  sql::Connection db_;
  std::unique_ptr<Heartbeat> heartbeat_;
};

// Shared by the store and its writers.
std::string utc_now_iso();
std::string this_host();
// Registers the columns of a run's samples (channels table), in order; their samples are
// stored in sample_blocks under each column's position.
void register_channels(sql::Connection& db, std::int64_t run_no, const std::string& id,
                       const std::vector<std::string>& columns);
std::unique_ptr<SampleWriter> make_sample_writer(const std::string& path, std::int64_t run_no,
                                                 const std::vector<std::string>& columns, std::size_t ring_rows);

}  // namespace pneuforce::db
