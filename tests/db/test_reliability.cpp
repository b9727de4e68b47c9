// The database under the failures a lab meets: two writers at once, a writer killed with
// SIGKILL, a run stopped by SIGINT/SIGTERM, a file that is not ours, a bad log on import.
// Writers run in child processes (fork), so that a kill is a real kill.
#include <signal.h>

#include <chrono>
#include <thread>

#include <gtest/gtest.h>
#include <sqlite3.h>

#include "db_test_util.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/run_io.hpp"
#include "pneuforce/db/stop_signal.hpp"
#include "pneuforce/db/store.hpp"
#include "rig_log_samples.hpp"

namespace pneuforce::db {
namespace {

using testing_support::Child;
using testing_support::file_bytes;
using testing_support::TempDir;
using testing_support::write_line;

const std::vector<std::string> kChannels = {"t", "u1", "u2", "p1", "p2", "x", "f", "f_ref"};

void fill_row(double* row, std::uint64_t k) {
  const double t = static_cast<double>(k) * 1e-3;
  const double values[] = {t, 0.1, -0.1, 3e5 + static_cast<double>(k), 2e5, 0.04, 50.0, 50.0};
  std::copy(values, values + 8, row);
}

std::string integrity(const std::string& path) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(db, "PRAGMA integrity_check", -1, &s, nullptr);
  std::string result =
      sqlite3_step(s) == SQLITE_ROW ? reinterpret_cast<const char*>(sqlite3_column_text(s, 0)) : "no answer";
  sqlite3_finalize(s);
  sqlite3_close(db);
  return result;
}

// Rows k = 0..n-1 with nothing missing in between: max(k) + 1 == count.
bool contiguous(const std::string& path, const std::string& id) {
  auto store = Store::open(path);
  const RigLog log = store->samples(id);
  const auto& t = log.column("p1");
  for (std::size_t k = 0; k < t.size(); ++k)
    if (t[k] != 3e5 + static_cast<double>(k)) return false;
  return true;
}

TEST(Reliability, TwoProcessesWritingAtOnceBothSucceedAndLoseNothing) {
  TempDir dir;
  const std::string path = dir.file("shared.db");  // fresh: both children also race to create it
  constexpr int kRuns = 6, kRows = 3000;
  auto writer = [&](int out, int in) {
    testing_support::read_char(in);  // start together
    auto store = Store::open(path);
    for (int r = 0; r < kRuns; ++r) {
      NewRun run;
      run.name = "proc" + std::to_string(getpid()) + "-" + std::to_string(r);
      const std::string id = store->create_run(run);
      store->add_parameters(id, {{"kp", 0.001 * r, {}, {}, {}, false, "1/N"}});
      store->add_metrics(id, {{"cycloid", "rmse_n", 1.0 + r}});
      auto samples = store->open_sample_writer(id, kChannels);
      double row[8];
      for (int k = 0; k < kRows; ++k) {
        fill_row(row, static_cast<std::uint64_t>(k));
        while (!samples->push(row)) std::this_thread::yield();
      }
      samples->flush();
      store->finish_run(id, RunStatus::finished);
    }
    write_line(out, "done");
    return 0;
  };
  Child a = Child::start(writer), b = Child::start(writer);
  a.send("g");
  b.send("g");
  EXPECT_EQ(a.read_line(), "done");
  EXPECT_EQ(b.read_line(), "done");
  EXPECT_EQ(a.wait(), 0);
  EXPECT_EQ(b.wait(), 0);

  auto store = Store::open(path);
  RunFilter all;
  all.limit = 0;
  const auto runs = store->list_runs(all);
  ASSERT_EQ(runs.size(), 2u * kRuns);
  for (const auto& r : runs) {
    EXPECT_EQ(r.status, RunStatus::finished) << r.id;
    EXPECT_EQ(store->sample_count(r.id), kRows) << r.id;
    EXPECT_EQ(store->metrics(r.id).size(), 1u);
    EXPECT_EQ(store->parameters(r.id).size(), 1u);
  }
  EXPECT_EQ(integrity(path), "ok");
}

TEST(Reliability, SigkillMidRunKeepsEveryCommittedBatchAndTheRunBecomesAborted) {
  TempDir dir;
  const std::string path = dir.file("killed.db");
  Child child = Child::start([&](int out, int) -> int {
    auto store = Store::open(path);
    const std::string id = store->create_run({RunKind::deployment, "killed", "{}", {}, ""});
    write_line(out, id);
    auto samples = store->open_sample_writer(id, kChannels);
    double row[8];
    std::uint64_t reported = 0;
    for (std::uint64_t k = 0;; ++k) {  // a rig at ~10 kHz: until killed
      fill_row(row, k);
      samples->push(row);
      if (k % 10 == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
      const auto committed = samples->rows_committed();
      if (committed != reported) write_line(out, std::to_string(reported = committed));
    }
  });
  const std::string id = child.read_line();
  std::uint64_t committed = 0;
  while (committed < 2000) committed = std::stoull(child.read_line());
  kill(child.pid, SIGKILL);
  EXPECT_EQ(child.wait(), 128 + SIGKILL);

  EXPECT_EQ(integrity(path), "ok");
  auto store = Store::open(path);
  const auto run = store->find_run(id).value();
  EXPECT_EQ(run.status, RunStatus::aborted);
  EXPECT_NE(run.status_reason.find("ended without finishing"), std::string::npos) << run.status_reason;
  EXPECT_GE(store->sample_count(id), static_cast<std::int64_t>(committed));
  store.reset();
  EXPECT_TRUE(contiguous(path, id));
}

void stop_by_signal(int signal_number, const std::string& reason) {
  TempDir dir;
  const std::string path = dir.file("stopped.db");
  Child child = Child::start([&](int out, int) {
    install_stop_handlers();
    auto store = Store::open(path);
    const std::string id = store->create_run({RunKind::deployment, "stopped", "{}", {}, ""});
    auto samples = store->open_sample_writer(id, kChannels);
    write_line(out, id);
    double row[8];
    std::uint64_t pushed = 0;
    while (!stop_requested()) {
      fill_row(row, pushed);
      if (samples->push(row)) ++pushed;
      if (pushed == 500) write_line(out, "running");
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    abort_run_on_stop(*store, id, samples.get());
    write_line(out, std::to_string(pushed) + " " + std::to_string(samples->rows_dropped()));
    return 0;
  });
  const std::string id = child.read_line();
  ASSERT_EQ(child.read_line(), "running");
  kill(child.pid, signal_number);
  const std::string counts = child.read_line();
  EXPECT_EQ(child.wait(), 0);
  const auto pushed = std::stoll(counts.substr(0, counts.find(' ')));
  EXPECT_EQ(counts.substr(counts.find(' ') + 1), "0");

  auto store = Store::open(path);
  const auto run = store->find_run(id).value();
  EXPECT_EQ(run.status, RunStatus::aborted);
  EXPECT_EQ(run.status_reason, reason);
  EXPECT_EQ(store->sample_count(id), pushed);
}

TEST(Reliability, SigintFlushesEverySampleAndEndsAborted) { stop_by_signal(SIGINT, "interrupted by SIGINT"); }
TEST(Reliability, SigtermFlushesEverySampleAndEndsAborted) { stop_by_signal(SIGTERM, "terminated by SIGTERM"); }

void expect_refused_untouched(const std::string& path, const std::string& phrase) {
  const std::string before = file_bytes(path);
  try {
    Store::open(path);
    ADD_FAILURE() << path << ": opened";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(phrase), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_EQ(file_bytes(path), before);
  for (const char* suffix : {"-wal", "-shm", "-journal"})
    EXPECT_FALSE(std::filesystem::exists(path + suffix)) << suffix;
}

TEST(Reliability, NotADatabaseIsRefusedAndLeftUntouched) {
  TempDir dir;
  const std::string text = dir.file("notes.db");
  testing_support::write_file(text, std::string(3000, 'x') + "\nthis is a lab notebook, not a database\n");
  expect_refused_untouched(text, "not a pneuforce run database");
  const std::string csv = dir.file("log.db");
  testing_support::write_file(csv, testing_support::good_log_text());
  expect_refused_untouched(csv, "not a pneuforce run database");
}

TEST(Reliability, NewerSchemaAndForeignDatabasesAreRefusedAndLeftUntouched) {
  TempDir dir;
  auto make = [&](const std::string& name, const std::string& sql) {
    const std::string path = dir.file(name);
    sqlite3* db = nullptr;
    sqlite3_open(path.c_str(), &db);
    sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr);
    sqlite3_close(db);
    return path;
  };
  expect_refused_untouched(
      make("newer.db", "CREATE TABLE runs(x); PRAGMA application_id=1886283378; PRAGMA user_version=99;"),
      "schema version 99 is newer");
  expect_refused_untouched(make("other.db", "CREATE TABLE things(x); PRAGMA application_id=42;"),
                           "another application");
  expect_refused_untouched(make("plain.db", "CREATE TABLE things(x);"), "not a pneuforce run database");
}

TEST(Reliability, EveryMalformedLogIsRefusedOnImportAndTheDatabaseIsUnchanged) {
  TempDir dir;
  const std::string path = dir.file("runs.db");
  const std::string good = dir.file("good.csv");
  testing_support::write_file(good, testing_support::good_log_text());
  {
    auto store = Store::open(path);
    import_rig_log_file(*store, good);
  }
  const std::string before = file_bytes(path);
  int i = 0;
  for (const auto& bad : testing_support::malformed_logs()) {
    const std::string log = dir.file("bad" + std::to_string(i++) + ".csv");
    testing_support::write_file(log, bad.text);
    {
      auto store = Store::open(path);
      try {
        import_rig_log_file(*store, log);
        ADD_FAILURE() << bad.what << ": imported";
      } catch (const InputError& e) {
        const std::string expected_position = log + bad.position.substr(std::string("bad.csv").size());
        EXPECT_EQ(std::string(e.what()).rfind(expected_position, 0), 0u) << bad.what << ": " << e.what();
      }
      RunFilter all;
      EXPECT_EQ(store->list_runs(all).size(), 1u) << bad.what;
    }
    EXPECT_EQ(file_bytes(path), before) << bad.what;
  }
}

TEST(Reliability, ImportIsOneTransactionEvenWhenStoringFails) {
  // A log that reads fine but cannot be stored (a column named twice after a rename) must
  // leave no run behind.
  TempDir dir;
  auto store = Store::open(dir.file("runs.db"));
  RigLog log = rig_log_from_string(testing_support::good_log_text(), "ok.csv");
  log.columns.back() = "t";
  NewRun run;
  run.kind = RunKind::experiment;
  EXPECT_THROW(store->import_rig_log(log, run), InputError);
  EXPECT_TRUE(store->list_runs({}).empty());
}

}  // namespace
}  // namespace pneuforce::db
