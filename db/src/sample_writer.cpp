// The streaming sample writer: the caller's thread pushes rows into a lock-free ring; one
// writer thread with its own connection drains it in transactions that commit at least every
// 100 ms, so a rig loop never waits on the disk.
//
// Rows gather per channel in an open block of kBlockRows. Each commit stores what the open
// block gained since the last commit as small blocks; when the block is full, the small ones are
// replaced by one full block in the same transaction. So a committed row is in the file within
// one commit, and a long run still ends up in full blocks.
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "sample_ring.hpp"
#include "sample_blocks.hpp"
#include "sqlite_store.hpp"

namespace pneuforce::db {
namespace {

using Clock = std::chrono::steady_clock;
// The writer wakes this often to look for rows, and closes a transaction after at most this
// long, so that a committed row is never more than about 70 ms old.
constexpr auto kPollPeriod = std::chrono::milliseconds(20);
constexpr auto kMaxTransaction = std::chrono::milliseconds(50);

class RingSampleWriter final : public SampleWriter {
 public:
  RingSampleWriter(const std::string& path, std::int64_t run_no, const std::vector<std::string>& columns,
                   std::size_t ring_rows)
      : ring_(columns.size(), ring_rows),
        db_(path),
        run_no_(run_no),
        width_(columns.size()),
        open_(columns.size() * kBlockRows) {
    db_.apply_policy();
    // A bulk writer: a larger page cache, and checkpoints (the only fsyncs in WAL with
    // synchronous=NORMAL) every 32 MB of log rather than every 4 MB.
    db_.exec("PRAGMA cache_size=-16384");
    db_.exec("PRAGMA wal_autocheckpoint=8192");
    blocks_ = std::make_unique<BlockInserter>(db_, run_no);
    begin_ = std::make_unique<sql::Statement>(db_.raw(), "BEGIN IMMEDIATE");
    commit_ = std::make_unique<sql::Statement>(db_.raw(), "COMMIT");
    rollback_ = std::make_unique<sql::Statement>(db_.raw(), "ROLLBACK");
    dropped_tag_ = std::make_unique<sql::Statement>(
        db_.raw(),
        "INSERT INTO tags (run_id, key, value) SELECT id, 'samples_dropped', ? FROM runs WHERE run_no = ? "
        "ON CONFLICT (run_id, key) DO UPDATE SET value = excluded.value");
    thread_ = std::thread([this] { loop(); });
  }

  ~RingSampleWriter() override {
    try {
      flush();
    } catch (const std::exception&) {
      // The error was already reported by the flush() the owner called, or is lost with it.
    }
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }

  bool push(const double* values) noexcept override { return ring_.push(values); }

  void flush() override {
    const std::uint64_t target = ring_.head();
    std::unique_lock lock(mutex_);
    flush_target_ = std::max(flush_target_, target);
    wake_.notify_all();
    done_.wait(lock, [&] { return committed_ >= target || !error_.empty(); });
    if (!error_.empty()) throw std::runtime_error(error_);
  }

  std::uint64_t rows_committed() const override {
    std::lock_guard lock(mutex_);
    return committed_;
  }
  std::uint64_t rows_dropped() const override { return ring_.dropped(); }

 private:
  void loop() {
    std::unique_lock lock(mutex_);
    while (true) {
      wake_.wait_for(lock, kPollPeriod, [this] { return stop_ || (flush_target_ > committed_ && error_.empty()); });
      const bool stopping = stop_;
      lock.unlock();
      const std::uint64_t done = drain();
      lock.lock();
      committed_ = done;
      done_.notify_all();
      if (stopping && ring_.head() == ring_.tail()) return;
    }
  }

  // Writes what the ring holds, committing every kMaxTransaction; returns the rows committed
  // so far. After a failure the rows are discarded (the ring must keep moving for the
  // producer) and the first error is kept for flush() to report.
  std::uint64_t drain() {
    std::uint64_t tail = ring_.tail();
    if (ring_.head() == tail) return committed_rows_;
    if (failed_) {
      ring_.consume(ring_.head());
      return committed_rows_;
    }
    try {
      while (ring_.head() != tail) {
        begin_->run();
        const auto start = Clock::now();
        do {
          const std::uint64_t head = ring_.head();
          for (; tail != head; ++tail) {
            const double* row = ring_.row(tail);
            for (std::size_t c = 0; c < width_; ++c) open_[c * kBlockRows + open_rows_] = row[c];
            if (++open_rows_ == kBlockRows) close_block();
          }
          ring_.consume(tail);
        } while (ring_.head() != tail && Clock::now() - start < kMaxTransaction);
        store_open_block();
        record_drops();
        commit_->run();
        committed_rows_ = static_cast<std::uint64_t>(open_k0_) + open_rows_;
      }
    } catch (const std::exception& e) {
      rollback_->run();
      failed_ = true;
      ring_.consume(ring_.head());
      std::lock_guard lock(mutex_);
      error_ = std::string("sample writer: ") + e.what();
    }
    return committed_rows_;
  }

  // The open block is full: one block per channel in place of the small ones stored so far.
  void close_block() {
    for (std::size_t c = 0; c < width_; ++c) {
      const auto position = static_cast<std::int64_t>(c);
      if (open_stored_ > 0) blocks_->erase(position, open_k0_, open_k0_ + static_cast<std::int64_t>(kBlockRows));
      blocks_->insert(position, open_k0_, &open_[c * kBlockRows], kBlockRows);
    }
    open_k0_ += static_cast<std::int64_t>(kBlockRows);
    open_rows_ = 0;
    open_stored_ = 0;
  }

  // The rows of the open block not yet in the file, as one small block per channel.
  void store_open_block() {
    if (open_rows_ == open_stored_) return;
    for (std::size_t c = 0; c < width_; ++c)
      blocks_->insert(static_cast<std::int64_t>(c), open_k0_ + static_cast<std::int64_t>(open_stored_),
                      &open_[c * kBlockRows + open_stored_], open_rows_ - open_stored_);
    open_stored_ = open_rows_;
  }

  void record_drops() {
    const std::uint64_t dropped = ring_.dropped();
    if (dropped == dropped_recorded_) return;
    dropped_tag_->bind(1, std::to_string(dropped)).bind(2, run_no_).run();
    dropped_recorded_ = dropped;
  }

  SampleRing ring_;
  sql::Connection db_;
  std::int64_t run_no_;
  std::size_t width_;
  std::unique_ptr<BlockInserter> blocks_;
  std::unique_ptr<sql::Statement> begin_, commit_, rollback_, dropped_tag_;

  // Writer-thread state: the open block (channel c's rows at open_[c * kBlockRows ...]) starts
  // at row open_k0_, holds open_rows_ rows, of which open_stored_ are in the file as small blocks.
  std::vector<double> open_;
  std::int64_t open_k0_ = 0;
  std::size_t open_rows_ = 0;
  std::size_t open_stored_ = 0;
  std::uint64_t committed_rows_ = 0;
  std::uint64_t dropped_recorded_ = 0;
  bool failed_ = false;

  // Shared with flush() callers; never touched by push().
  mutable std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::uint64_t committed_ = 0;
  std::uint64_t flush_target_ = 0;
  std::string error_;
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace

std::unique_ptr<SampleWriter> make_sample_writer(const std::string& path, std::int64_t run_no,
                                                 const std::vector<std::string>& columns, std::size_t ring_rows) {
  return std::make_unique<RingSampleWriter>(path, run_no, columns, ring_rows == 0 ? 1 : ring_rows);
}

}  // namespace pneuforce::db
