// The streaming sample writer: the caller's thread pushes rows into a lock-free ring; one
// writer thread with its own connection drains it in transactions that commit at least every
// 100 ms, so a rig loop never waits on the disk.
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "sample_ring.hpp"
#include "sample_rows.hpp"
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
      : ring_(columns.size(), ring_rows), db_(path), run_no_(run_no) {
    db_.apply_policy();
    // A bulk writer: a larger page cache, and checkpoints (the only fsyncs in WAL with
    // synchronous=NORMAL) every 32 MB of log rather than every 4 MB.
    db_.exec("PRAGMA cache_size=-16384");
    db_.exec("PRAGMA wal_autocheckpoint=8192");
    inserter_ = std::make_unique<SampleRowInserter>(db_, run_no, columns);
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
          const double* block[SampleRowInserter::kBlockRows];
          for (; head - tail >= SampleRowInserter::kBlockRows; tail += SampleRowInserter::kBlockRows) {
            for (int r = 0; r < SampleRowInserter::kBlockRows; ++r)
              block[r] = ring_.row(tail + static_cast<std::uint64_t>(r));
            inserter_->insert_block(next_k_, block);
            next_k_ += SampleRowInserter::kBlockRows;
          }
          for (; tail != head; ++tail) inserter_->insert(next_k_++, ring_.row(tail));
          ring_.consume(tail);
        } while (ring_.head() != tail && Clock::now() - start < kMaxTransaction);
        record_drops();
        commit_->run();
        committed_rows_ = static_cast<std::uint64_t>(next_k_);
      }
    } catch (const std::exception& e) {
      rollback_->run();
      failed_ = true;
      next_k_ = static_cast<std::int64_t>(committed_rows_);
      ring_.consume(ring_.head());
      std::lock_guard lock(mutex_);
      error_ = std::string("sample writer: ") + e.what();
    }
    return committed_rows_;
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
  std::unique_ptr<SampleRowInserter> inserter_;
  std::unique_ptr<sql::Statement> begin_, commit_, rollback_, dropped_tag_;

  // Writer-thread state.
  std::int64_t next_k_ = 0;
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
