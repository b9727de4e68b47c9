// Samples of a run as a whole log: stored in one transaction (add_samples, import_rig_log) and
// read back as a rig log with the columns and metadata in their original order.
#include <limits>

#include "pneuforce/core/error.hpp"
#include "sample_rows.hpp"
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
  SampleRowInserter rows(db_, run, log.columns);
  // Rows are gathered from the log's columns in blocks of the inserter's size.
  constexpr std::size_t kBlock = SampleRowInserter::kBlockRows;
  const std::size_t width = log.columns.size();
  std::vector<double> buffer(kBlock * width);
  const double* block[kBlock];
  for (std::size_t r = 0; r < kBlock; ++r) block[r] = &buffer[r * width];
  std::size_t k = 0;
  for (; k + kBlock <= log.rows(); k += kBlock) {
    for (std::size_t r = 0; r < kBlock; ++r)
      for (std::size_t c = 0; c < width; ++c) buffer[r * width + c] = log.data[c][k + r];
    rows.insert_block(static_cast<std::int64_t>(k), block);
  }
  for (; k < log.rows(); ++k) {
    for (std::size_t c = 0; c < width; ++c) buffer[c] = log.data[c][k];
    rows.insert(static_cast<std::int64_t>(k), buffer.data());
  }
}

void SqliteStore::add_samples(const std::string& id, const RigLog& log) {
  const std::string full = resolve(id);
  const std::int64_t run = run_no(full);
  sql::Transaction tx(db_);
  insert_samples(run, full, log);
  tx.commit();
}

std::string SqliteStore::import_rig_log(const RigLog& log, const NewRun& run) {
  sql::Transaction tx(db_);
  std::string id = insert_run(run);
  insert_samples(run_no(id), id, log);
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

std::int64_t SqliteStore::sample_count(const std::string& id) {
  return db_.scalar_integer("SELECT count(*) FROM samples WHERE run_no = " + std::to_string(run_no(id)));
}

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

    std::string names = "k";
    std::vector<std::size_t> standard;
    for (const auto& channel : standard_channels())
      if (auto c = log.column_index(channel)) {
        names += ", " + channel;
        standard.push_back(*c);
      }
    auto& rows = db_.prepare("SELECT " + names + " FROM samples WHERE run_no = ? ORDER BY k");
    rows.bind(1, run);
    while (rows.step())
      for (std::size_t i = 0; i < standard.size(); ++i)
        log.data[standard[i]].push_back(rows.real(static_cast<int>(i) + 1));
    rows.reset();
    const std::size_t n =
        standard.empty() ? static_cast<std::size_t>(db_.scalar_integer(
                               "SELECT count(DISTINCT k) FROM sample_extras WHERE run_no = " + std::to_string(run)))
                         : log.data[standard.front()].size();
    auto& extra = db_.prepare("SELECT k, value FROM sample_extras WHERE run_no = ? AND channel = ? ORDER BY k");
    for (std::size_t c = 0; c < log.columns.size(); ++c) {
      if (is_standard_channel(log.columns[c])) continue;
      log.data[c].assign(n, std::numeric_limits<double>::quiet_NaN());
      extra.bind(1, run).bind(2, static_cast<std::int64_t>(c));
      while (extra.step()) {
        const auto k = static_cast<std::size_t>(extra.integer(0));
        if (k < n) log.data[c][k] = extra.real(1);
      }
      extra.reset();
    }
    db_.exec("COMMIT");
  } catch (...) {
    db_.exec("ROLLBACK");
    throw;
  }
  return log;
}

}  // namespace pneuforce::db
