// Opening the run database, the runs themselves (create, finish, find, list, delete) and the
// recovery of runs whose process died.
#include <signal.h>  // NOLINT(modernize-deprecated-headers): POSIX kill, not in <csignal>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <ctime>

#include "pneuforce/core/error.hpp"
#include "pneuforce/core/version.hpp"
#include "run_id.hpp"
#include "schema.hpp"
#include "sqlite_store.hpp"

namespace pneuforce::db {
namespace {

constexpr const char* kRunColumns =
    "id, kind, name, status, status_reason, started_at, coalesce(ended_at, ''), software_version, git_commit, "
    "host, seed, config_json, notes, heartbeat_at, pid";

RunInfo read_run(const sql::Statement& s) {
  RunInfo r;
  r.id = s.text(0);
  r.kind = run_kind_from_string(s.text(1)).value_or(RunKind::simulation);
  r.name = s.text(2);
  r.status = run_status_from_string(s.text(3)).value_or(RunStatus::failed);
  r.status_reason = s.text(4);
  r.started_at = s.text(5);
  r.ended_at = s.text(6);
  r.software_version = s.text(7);
  r.git_commit = s.text(8);
  r.host = s.text(9);
  r.seed = s.optional_integer(10);
  r.config_json = s.text(11);
  r.notes = s.text(12);
  r.heartbeat_at = s.text(13);
  r.pid = s.integer(14);
  return r;
}

bool process_alive(std::int64_t pid) {
  if (pid <= 0) return false;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

}  // namespace

const char* to_string(RunKind kind) {
  switch (kind) {
    case RunKind::experiment:
      return "experiment";
    case RunKind::identification:
      return "identification";
    case RunKind::tuning:
      return "tuning";
    case RunKind::deployment:
      return "deployment";
    case RunKind::simulation:
      return "simulation";
  }
  return "simulation";
}

const char* to_string(RunStatus status) {
  switch (status) {
    case RunStatus::running:
      return "running";
    case RunStatus::finished:
      return "finished";
    case RunStatus::aborted:
      return "aborted";
    case RunStatus::failed:
      return "failed";
  }
  return "failed";
}

std::optional<RunKind> run_kind_from_string(const std::string& text) {
  for (auto k :
       {RunKind::experiment, RunKind::identification, RunKind::tuning, RunKind::deployment, RunKind::simulation})
    if (text == to_string(k)) return k;
  return std::nullopt;
}

std::optional<RunStatus> run_status_from_string(const std::string& text) {
  for (auto s : {RunStatus::running, RunStatus::finished, RunStatus::aborted, RunStatus::failed})
    if (text == to_string(s)) return s;
  return std::nullopt;
}

std::string utc_now_iso() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm tm{};
  gmtime_r(&seconds, &tm);
  char buf[96];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1, tm.tm_mday,
                tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<int>(ms));
  return buf;
}

std::string this_host() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

std::unique_ptr<Store> Store::open(const std::string& path) { return std::make_unique<SqliteStore>(path); }

SqliteStore::SqliteStore(const std::string& path) : db_(path) {
  check_and_migrate(db_);
  recover_dead_runs();
}

SqliteStore::~SqliteStore() {
  if (!heartbeat_) return;
  // A run this process never finished did not finish: say so now rather than leaving it to
  // the next open to discover.
  for (const auto& id : heartbeat_->ids()) {
    try {
      finish_run(id, RunStatus::aborted, "the program closed the database without finishing the run");
    } catch (const std::exception&) {
      // The next open marks it aborted from the dead pid.
    }
  }
  heartbeat_.reset();
}

int SqliteStore::recover_dead_runs() {
  struct Suspect {
    std::string id, host, heartbeat_at;
    std::int64_t pid;
    double age_s;
  };
  std::vector<Suspect> suspects;
  auto& q = db_.prepare(
      "SELECT id, host, pid, heartbeat_at, (julianday('now') - julianday(heartbeat_at)) * 86400.0 "
      "FROM runs WHERE status = 'running'");
  while (q.step()) suspects.push_back({q.text(0), q.text(1), q.text(3), q.integer(2), q.real(4)});
  q.reset();
  if (suspects.empty()) return 0;

  const std::string host = this_host();
  const std::int64_t self = ::getpid();
  int recovered = 0;
  sql::Transaction tx(db_);
  for (const auto& s : suspects) {
    std::string reason;
    if (s.host == host && s.pid == self) continue;  // ours: alive by definition
    if (s.host == host && !process_alive(s.pid))
      reason = "its process " + std::to_string(s.pid) + " on " + host + " ended without finishing it";
    else if (s.age_s > kStaleHeartbeat_s)
      reason = "no heartbeat since " + s.heartbeat_at + " (process " + std::to_string(s.pid) + " on " + s.host + ")";
    if (reason.empty()) continue;
    auto& u = db_.prepare(
        "UPDATE runs SET status = 'aborted', status_reason = ?, ended_at = heartbeat_at "
        "WHERE id = ? AND status = 'running'");
    u.bind(1, reason).bind(2, s.id).run();
    recovered += db_.changes();
  }
  tx.commit();
  return recovered;
}

std::string SqliteStore::insert_run(const NewRun& run) {
  // Under the write lock, so no other process can take the id between the check and the insert.
  std::string id = new_run_id();
  while (db_.scalar_integer("SELECT count(*) FROM runs WHERE id = '" + id + "'") != 0) id = new_run_id();
  const std::string now = utc_now_iso();
  auto& s = db_.prepare(
      "INSERT INTO runs (id, kind, name, status, started_at, heartbeat_at, software_version, git_commit, host, pid, "
      "seed, config_json, notes) VALUES (?, ?, ?, 'running', ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  s.bind(1, id).bind(2, to_string(run.kind)).bind(3, run.name).bind(4, now).bind(5, now);
  s.bind(6, software_version())
      .bind(7, git_commit())
      .bind(8, this_host())
      .bind(9, static_cast<std::int64_t>(::getpid()));
  s.bind(10, run.seed).bind(11, run.config_json.empty() ? std::string("{}") : run.config_json).bind(12, run.notes);
  try {
    s.run();
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).find("CHECK constraint") != std::string::npos)
      throw InputError("run '" + run.name + "': the configuration is not valid JSON");
    throw;
  }
  return id;
}

std::string SqliteStore::create_run(const NewRun& run) {
  sql::Transaction tx(db_);
  std::string id = insert_run(run);
  tx.commit();
  if (!heartbeat_) heartbeat_ = std::make_unique<Heartbeat>(db_.path());
  heartbeat_->add(id);
  return id;
}

void SqliteStore::finish_run(const std::string& id, RunStatus status, const std::string& reason) {
  const std::string full = resolve(id);
  auto& s = db_.prepare("UPDATE runs SET status = ?, status_reason = ?, ended_at = ?, heartbeat_at = ? WHERE id = ?");
  const std::string now = utc_now_iso();
  const std::optional<std::string> ended = status == RunStatus::running ? std::nullopt : std::optional(now);
  s.bind(1, to_string(status)).bind(2, reason).bind(3, ended).bind(4, now).bind(5, full).run();
  if (heartbeat_ && status != RunStatus::running) heartbeat_->remove(full);
}

void SqliteStore::heartbeat(const std::string& id) {
  db_.prepare("UPDATE runs SET heartbeat_at = ? WHERE id = ?").bind(1, utc_now_iso()).bind(2, resolve(id)).run();
}

std::string SqliteStore::resolve(const std::string& id_or_prefix) {
  auto run = find_run(id_or_prefix);
  if (!run) throw InputError("run '" + id_or_prefix + "': no such run in " + db_.path());
  return run->id;
}

std::int64_t SqliteStore::run_no(const std::string& id) {
  const std::string full = resolve(id);
  return db_.scalar_integer("SELECT run_no FROM runs WHERE id = '" + full + "'");
}

std::optional<RunInfo> SqliteStore::find_run(const std::string& id_or_prefix) {
  const std::string prefix = normalize_run_id(id_or_prefix);
  if (prefix.empty()) return std::nullopt;
  // Ids sort as text, so every id starting with the prefix lies in [prefix, prefix + '~').
  auto& s =
      db_.prepare(std::string("SELECT ") + kRunColumns + " FROM runs WHERE id >= ? AND id < ? ORDER BY id LIMIT 6");
  s.bind(1, prefix).bind(2, prefix + "~");
  std::vector<RunInfo> found;
  while (s.step()) found.push_back(read_run(s));
  s.reset();
  for (const auto& r : found)
    if (r.id == prefix) return r;
  if (found.size() > 1) {
    std::string ids;
    for (const auto& r : found) ids += (ids.empty() ? "" : ", ") + r.id;
    throw InputError("run '" + id_or_prefix + "': ambiguous prefix, matches " + ids +
                     (found.size() > 5 ? ", ..." : ""));
  }
  if (found.empty()) return std::nullopt;
  return found.front();
}

std::vector<RunInfo> SqliteStore::list_runs(const RunFilter& filter) {
  std::string q = std::string("SELECT ") + kRunColumns + " FROM runs WHERE 1";
  if (filter.kind) q += " AND kind = :kind";
  if (filter.status) q += " AND status = :status";
  if (!filter.name_contains.empty()) q += " AND instr(name, :name) > 0";
  q += " ORDER BY started_at DESC, run_no DESC LIMIT :limit";
  auto& s = db_.prepare(q);
  int i = 1;
  if (filter.kind) s.bind(i++, to_string(*filter.kind));
  if (filter.status) s.bind(i++, to_string(*filter.status));
  if (!filter.name_contains.empty()) s.bind(i++, filter.name_contains);
  s.bind(i, static_cast<std::int64_t>(filter.limit > 0 ? filter.limit : -1));
  std::vector<RunInfo> out;
  while (s.step()) out.push_back(read_run(s));
  s.reset();
  return out;
}

void SqliteStore::delete_run(const std::string& id, bool force) {
  const auto run = find_run(id);
  if (!run) throw InputError("run '" + id + "': no such run in " + db_.path());
  const auto derived = children(run->id);
  if (!derived.empty() && !force) {
    std::string list;
    for (const auto& c : derived) list += (list.empty() ? "" : ", ") + c;
    throw InputError("run " + run->id + ": " + std::to_string(derived.size()) + " run(s) derive from it (" + list +
                     "); delete them first, or force it (their lineage link to it is dropped)");
  }
  if (run->status == RunStatus::running && !force)
    throw InputError("run " + run->id + ": still running (process " + std::to_string(run->pid) + " on " + run->host +
                     "); force it to delete anyway");
  sql::Transaction tx(db_);
  db_.prepare("DELETE FROM lineage WHERE parent_id = ?").bind(1, run->id).run();
  db_.prepare("DELETE FROM runs WHERE id = ?").bind(1, run->id).run();
  tx.commit();
  if (heartbeat_) heartbeat_->remove(run->id);
}

Heartbeat::Heartbeat(std::string path) : path_(std::move(path)), thread_([this] { loop(); }) {}

Heartbeat::~Heartbeat() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void Heartbeat::add(const std::string& id) {
  std::lock_guard lock(mutex_);
  ids_.insert(id);
}

void Heartbeat::remove(const std::string& id) {
  std::lock_guard lock(mutex_);
  ids_.erase(id);
}

std::vector<std::string> Heartbeat::ids() const {
  std::lock_guard lock(mutex_);
  return {ids_.begin(), ids_.end()};
}

void Heartbeat::loop() {
  std::unique_ptr<sql::Connection> db;
  std::unique_lock lock(mutex_);
  while (!wake_.wait_for(lock, std::chrono::duration<double>(kHeartbeatPeriod_s), [this] { return stop_; })) {
    if (ids_.empty()) continue;
    const std::vector<std::string> ids(ids_.begin(), ids_.end());
    lock.unlock();
    try {
      if (!db) db = std::make_unique<sql::Connection>(path_);
      sql::Transaction tx(*db);
      const std::string now = utc_now_iso();
      for (const auto& id : ids)
        db->prepare("UPDATE runs SET heartbeat_at = ? WHERE id = ? AND status = 'running'")
            .bind(1, now)
            .bind(2, id)
            .run();
      tx.commit();
    } catch (const std::exception&) {
      // A busy or failing disk delays the heartbeat; the next beat tries again, and the
      // staleness limit is ten beats.
    }
    lock.lock();
  }
}

}  // namespace pneuforce::db
