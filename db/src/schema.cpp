#include "schema.hpp"

#include <cstdio>
#include <stdexcept>
#include <string>

#include "pneuforce/core/error.hpp"
#include "sample_blocks.hpp"

namespace pneuforce::db {
namespace {

// Version 1 (its samples, sample_extras and the views over them are replaced by version 2).
// Every table is STRICT; children die with their run (ON DELETE CASCADE) except
// lineage parents, which RESTRICT so that plain SQL cannot orphan a derived run either.
constexpr const char* kMigration1 = R"sql(
CREATE TABLE runs (
  run_no           INTEGER PRIMARY KEY,
  id               TEXT NOT NULL UNIQUE,
  kind             TEXT NOT NULL CHECK (kind IN ('experiment','identification','tuning','deployment','simulation')),
  name             TEXT NOT NULL,
  status           TEXT NOT NULL CHECK (status IN ('running','finished','aborted','failed')),
  status_reason    TEXT NOT NULL DEFAULT '',
  started_at       TEXT NOT NULL,
  ended_at         TEXT,
  heartbeat_at     TEXT NOT NULL,
  software_version TEXT NOT NULL,
  git_commit       TEXT NOT NULL,
  host             TEXT NOT NULL,
  pid              INTEGER NOT NULL,
  seed             INTEGER,
  config_json      TEXT NOT NULL DEFAULT '{}' CHECK (json_valid(config_json)),
  notes            TEXT NOT NULL DEFAULT ''
) STRICT;
CREATE INDEX runs_by_start ON runs (started_at DESC, run_no DESC);
CREATE INDEX runs_running ON runs (status) WHERE status = 'running';

CREATE TABLE parameters (
  run_id    TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  name      TEXT NOT NULL,
  value     REAL,
  lower     REAL,
  upper     REAL,
  std_error REAL,
  fixed     INTEGER NOT NULL DEFAULT 0 CHECK (fixed IN (0, 1)),
  unit      TEXT NOT NULL DEFAULT '',
  UNIQUE (run_id, name)
) STRICT;

CREATE TABLE metrics (
  run_id   TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  scenario TEXT NOT NULL DEFAULT '',
  key      TEXT NOT NULL,
  value    REAL,
  UNIQUE (run_id, scenario, key)
) STRICT;

CREATE TABLE tags (
  run_id TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  key    TEXT NOT NULL,
  value  TEXT NOT NULL,
  PRIMARY KEY (run_id, key)
) STRICT, WITHOUT ROWID;

CREATE TABLE artifacts (
  run_id     TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  name       TEXT NOT NULL,
  media_type TEXT NOT NULL,
  content    BLOB NOT NULL,
  created_at TEXT NOT NULL,
  UNIQUE (run_id, name)
) STRICT;

CREATE TABLE lineage (
  run_id    TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  parent_id TEXT NOT NULL REFERENCES runs (id) ON DELETE RESTRICT,
  role      TEXT NOT NULL,
  PRIMARY KEY (run_id, parent_id, role),
  CHECK (run_id <> parent_id)
) STRICT, WITHOUT ROWID;
CREATE INDEX lineage_by_parent ON lineage (parent_id);

CREATE TABLE log_metadata (
  run_id   TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  position INTEGER NOT NULL,
  key      TEXT NOT NULL,
  value    TEXT NOT NULL,
  PRIMARY KEY (run_id, position),
  UNIQUE (run_id, key)
) STRICT, WITHOUT ROWID;

CREATE TABLE channels (
  run_no   INTEGER NOT NULL REFERENCES runs (run_no) ON DELETE CASCADE,
  position INTEGER NOT NULL,
  name     TEXT NOT NULL,
  PRIMARY KEY (run_no, position),
  UNIQUE (run_no, name)
) STRICT, WITHOUT ROWID;

CREATE TABLE samples (
  run_no INTEGER NOT NULL REFERENCES runs (run_no) ON DELETE CASCADE,
  k      INTEGER NOT NULL,
  t REAL, u1 REAL, u2 REAL, p1 REAL, p2 REAL, x REAL, f REAL, f_ref REAL, ps REAL,
  PRIMARY KEY (run_no, k)
) STRICT, WITHOUT ROWID;

CREATE TABLE sample_extras (
  run_no  INTEGER NOT NULL,
  channel INTEGER NOT NULL,
  k       INTEGER NOT NULL,
  value   REAL,
  PRIMARY KEY (run_no, channel, k),
  FOREIGN KEY (run_no, channel) REFERENCES channels (run_no, position) ON DELETE CASCADE
) STRICT, WITHOUT ROWID;

CREATE VIEW run_samples AS
  SELECT r.id AS run_id, s.k, s.t, s.u1, s.u2, s.p1, s.p2, s.x, s.f, s.f_ref, s.ps
  FROM samples s JOIN runs r ON r.run_no = s.run_no;

CREATE VIEW run_extras AS
  SELECT r.id AS run_id, c.name AS channel, e.k, e.value
  FROM sample_extras e
  JOIN channels c ON c.run_no = e.run_no AND c.position = e.channel
  JOIN runs r ON r.run_no = e.run_no;
)sql";

// Version 2: samples as blocks (sample_blocks.hpp). Version 1's one row per sample cost about
// 2 us of SQLite per row: a one-hour 1 kHz log took 7 s to store. Blocks are rows of a rowid
// table (a BLOB of 8 KB belongs in overflow pages, not in a WITHOUT ROWID key), found by the
// unique (run_no, channel, k0).
constexpr const char* kMigration2 = R"sql(
CREATE TABLE sample_blocks (
  run_no  INTEGER NOT NULL,
  channel INTEGER NOT NULL,
  k0      INTEGER NOT NULL CHECK (k0 >= 0),
  n       INTEGER NOT NULL CHECK (n BETWEEN 1 AND 1024),
  data    BLOB NOT NULL CHECK (length(data) = 8 * n),
  UNIQUE (run_no, channel, k0),
  FOREIGN KEY (run_no, channel) REFERENCES channels (run_no, position) ON DELETE CASCADE
) STRICT;
)sql";

static_assert(kBlockRows == 1024, "the CHECK of sample_blocks.n in kMigration2 says 1024");

void migrate_1(sql::Connection& db) { db.exec(kMigration1); }

void migrate_2(sql::Connection& db) {
  db.exec(kMigration2);
  const BlockMigration moved = move_row_samples_to_blocks(db);
  // A database made by an older pneuforce: say once what happened to its samples.
  if (moved.runs > 0)
    std::fprintf(stderr,
                 "pneuforce: %s: schema version 1 -> 2: moved the samples of %lld runs (%lld rows) from the tables "
                 "samples and sample_extras into sample_blocks (docs/schema.md)\n",
                 db.path().c_str(), static_cast<long long>(moved.runs), static_cast<long long>(moved.rows));
}

using Migration = void (*)(sql::Connection&);
constexpr Migration kMigrations[] = {migrate_1, migrate_2};
static_assert(sizeof(kMigrations) / sizeof(kMigrations[0]) == kSchemaVersion);

bool is_not_a_database(const std::exception& e) {
  const std::string m = e.what();
  return m.find("not a database") != std::string::npos || m.find("malformed") != std::string::npos;
}

struct Header {
  std::int64_t application_id = 0, user_version = 0, objects = 0;
};

// Only reads: a file that turns out not to be ours must stay byte-for-byte as it was.
Header read_header(sql::Connection& db) {
  try {
    // One statement, so one snapshot: another process may be migrating this very file.
    Header h;
    auto& s = db.prepare(
        "SELECT (SELECT application_id FROM pragma_application_id), (SELECT user_version FROM pragma_user_version), "
        "(SELECT count(*) FROM sqlite_schema)");
    if (s.step()) {
      h.application_id = s.integer(0);
      h.user_version = s.integer(1);
      h.objects = s.integer(2);
    }
    s.reset();
    return h;
  } catch (const std::runtime_error& e) {
    if (is_not_a_database(e))
      throw InputError(db.path() + ": not a pneuforce run database (not a SQLite file); left untouched");
    throw;
  }
}

void refuse_foreign(const sql::Connection& db, const Header& h) {
  if (h.application_id != 0 && h.application_id != kApplicationId)
    throw InputError(db.path() + ": a SQLite database of another application (application_id " +
                     std::to_string(h.application_id) + "); left untouched");
  if (h.application_id == 0 && h.user_version == 0 && h.objects > 0)
    throw InputError(
        db.path() +
        ": a SQLite database that is not a pneuforce run database (tables but no schema version); left untouched");
  if (h.user_version > kSchemaVersion)
    throw InputError(db.path() + ": schema version " + std::to_string(h.user_version) +
                     " is newer than this build knows (" + std::to_string(kSchemaVersion) +
                     "); use a newer pneuforce. The file was left untouched");
}

}  // namespace

void check_and_migrate(sql::Connection& db) {
  refuse_foreign(db, read_header(db));
  db.apply_policy();
  // Two processes may open a fresh file at once: the version is read again under the write
  // lock, so exactly one of them migrates.
  sql::Transaction tx(db);
  const Header h = read_header(db);
  refuse_foreign(db, h);
  for (auto v = h.user_version; v < kSchemaVersion; ++v) kMigrations[v](db);
  if (h.user_version < kSchemaVersion) {
    db.exec("PRAGMA application_id=" + std::to_string(kApplicationId));
    db.exec("PRAGMA user_version=" + std::to_string(kSchemaVersion));
  }
  tx.commit();
}

}  // namespace pneuforce::db
