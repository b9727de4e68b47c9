// Samples of a run as a whole log: stored in one transaction (add_samples, import_rig_log) as
// blocks of each column, and read back as a rig log with the columns and metadata in their
// original order.
#include "pneuforce/core/error.hpp"
#include "sample_blocks.hpp"
#include "sqlite_store.hpp"

namespace pneuforce::db {

void SqliteStore::insert_samples(std::int64_t run, const std::string& id, const RigLog& log) {
  for (const auto& column : log.data)
    if (column.size() != log.rows()) throw InputError("run " + id + ": the log's columns have different lengths");
  register_channels(db_, run, id, log.columns);
  auto& meta = db_.prepare("INSERT INTO log_metadata (run_id, position, key, value) VALUES (?, ?, ?, ?)");
  for (std::size_t i = 0; i < log.metadata.size(); ++i)
    meta.bind(1, id)
        .bind(2, static_cast<std::int64_t>(i))
        .bind(3, log.metadata[i].first)
        .bind(4, log.metadata[i].second)
        .run();
  BlockInserter blocks(db_, run);
  insert_sample_columns(blocks, log.data, log.rows());
}

void SqliteStore::add_samples(const std::string& id, const RigLog& log) {
  const std::string full = resolve(id);
  const std::int64_t run = run_no(full);
  sql::Transaction tx(db_);
  insert_samples(run, full, log);
  tx.commit();
}

std::string SqliteStore::import_rig_log(const RigLog& log, const NewRun& run, const std::vector<MetricRecord>& metrics,
                                        const std::vector<ArtifactRecord>& artifacts) {
  sql::Transaction tx(db_);
  std::string id = insert_run(run);
  insert_samples(run_no(id), id, log);
  insert_metrics(id, metrics);
  for (const auto& artifact : artifacts) insert_artifact(id, artifact);
  const std::string now = utc_now_iso();
  db_.prepare("UPDATE runs SET status = 'finished', ended_at = ?, heartbeat_at = ? WHERE id = ?")
      .bind(1, now)
      .bind(2, now)
      .bind(3, id)
      .run();
  tx.commit();
  return id;
}

std::unique_ptr<SampleWriter> SqliteStore::open_sample_writer(const std::string& id,
                                                              const std::vector<std::string>& columns,
                                                              std::size_t ring_rows) {
  const std::string full = resolve(id);
  const std::int64_t run = run_no(full);
  sql::Transaction tx(db_);
  register_channels(db_, run, full, columns);
  tx.commit();
  return make_sample_writer(db_.path(), run, columns, ring_rows);
}

std::int64_t SqliteStore::sample_count(const std::string& id) { return stored_rows(db_, run_no(id)); }

RigLog SqliteStore::samples(const std::string& id) {
  const std::string full = resolve(id);
  const std::int64_t run = run_no(full);
  RigLog log;
  // One read transaction, so that a writer committing meanwhile cannot tear the columns apart.
  db_.exec("BEGIN");
  try {
    auto& meta = db_.prepare("SELECT key, value FROM log_metadata WHERE run_id = ? ORDER BY position");
    meta.bind(1, full);
    while (meta.step()) log.metadata.emplace_back(meta.text(0), meta.text(1));
    meta.reset();
    auto& channels = db_.prepare("SELECT name FROM channels WHERE run_no = ? ORDER BY position");
    channels.bind(1, run);
    while (channels.step()) log.add_column(channels.text(0));
    channels.reset();
    log.data = read_sample_columns(db_, run, full, log.columns);
    db_.exec("COMMIT");
  } catch (...) {
    db_.exec("ROLLBACK");
    throw;
  }
  return log;
}

}  // namespace pneuforce::db
