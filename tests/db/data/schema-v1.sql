-- A run database of schema version 1 (one row per sample), as pneuforce at cf103fc wrote it:
-- `pneuforce import --db v1.db a.csv b.csv` of two small rig logs, then one p2 value set NULL
-- (NaN) and one extra row deleted, then `sqlite3 v1.db .dump` plus the two pragmas at the end.
PRAGMA foreign_keys=OFF;
BEGIN TRANSACTION;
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
INSERT INTO runs VALUES(1,'vzaj4d5q','experiment','a','finished','','2026-12-18T12:48:16.496Z','2026-12-18T12:48:16.497Z','2026-12-18T12:48:16.497Z','0.1.0','cf103fca3ed8','vm',8185,NULL,'{"source_file":"/tmp/logs-fx/a.csv","metadata":{"rig":"reference-sim","payload_kg":"3","supply_pa":"600000","sample_period_s":"0.001","operator":"ada lovelace"},"columns":["t","u1","u2","p1","p2","x","f","f_ref","valve_temp"],"rows":4}','');
INSERT INTO runs VALUES(2,'zcefcrzv','experiment','b','finished','','2026-12-18T12:48:16.497Z','2026-12-18T12:48:16.497Z','2026-12-18T12:48:16.497Z','0.1.0','cf103fca3ed8','vm',8185,NULL,'{"source_file":"/tmp/logs-fx/b.csv","metadata":{"sample_period_s":"0.001"},"columns":["x","t","u1","u2","p1","p2","f"],"rows":2}','');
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
CREATE TABLE log_metadata (
  run_id   TEXT NOT NULL REFERENCES runs (id) ON DELETE CASCADE,
  position INTEGER NOT NULL,
  key      TEXT NOT NULL,
  value    TEXT NOT NULL,
  PRIMARY KEY (run_id, position),
  UNIQUE (run_id, key)
) STRICT, WITHOUT ROWID;
INSERT INTO log_metadata VALUES('vzaj4d5q',0,'rig','reference-sim');
INSERT INTO log_metadata VALUES('vzaj4d5q',1,'payload_kg','3');
INSERT INTO log_metadata VALUES('vzaj4d5q',2,'supply_pa','600000');
INSERT INTO log_metadata VALUES('vzaj4d5q',3,'sample_period_s','0.001');
INSERT INTO log_metadata VALUES('vzaj4d5q',4,'operator','ada lovelace');
INSERT INTO log_metadata VALUES('zcefcrzv',0,'sample_period_s','0.001');
CREATE TABLE channels (
  run_no   INTEGER NOT NULL REFERENCES runs (run_no) ON DELETE CASCADE,
  position INTEGER NOT NULL,
  name     TEXT NOT NULL,
  PRIMARY KEY (run_no, position),
  UNIQUE (run_no, name)
) STRICT, WITHOUT ROWID;
INSERT INTO channels VALUES(1,0,'t');
INSERT INTO channels VALUES(1,1,'u1');
INSERT INTO channels VALUES(1,2,'u2');
INSERT INTO channels VALUES(1,3,'p1');
INSERT INTO channels VALUES(1,4,'p2');
INSERT INTO channels VALUES(1,5,'x');
INSERT INTO channels VALUES(1,6,'f');
INSERT INTO channels VALUES(1,7,'f_ref');
INSERT INTO channels VALUES(1,8,'valve_temp');
INSERT INTO channels VALUES(2,0,'x');
INSERT INTO channels VALUES(2,1,'t');
INSERT INTO channels VALUES(2,2,'u1');
INSERT INTO channels VALUES(2,3,'u2');
INSERT INTO channels VALUES(2,4,'p1');
INSERT INTO channels VALUES(2,5,'p2');
INSERT INTO channels VALUES(2,6,'f');
CREATE TABLE samples (
  run_no INTEGER NOT NULL REFERENCES runs (run_no) ON DELETE CASCADE,
  k      INTEGER NOT NULL,
  t REAL, u1 REAL, u2 REAL, p1 REAL, p2 REAL, x REAL, f REAL, f_ref REAL, ps REAL,
  PRIMARY KEY (run_no, k)
) STRICT, WITHOUT ROWID;
INSERT INTO samples VALUES(1,0,0.0,0.0,0.0,334231.20000000001164,300000.0,0.044999999999999998334,50.0,50.0,NULL);
INSERT INTO samples VALUES(1,1,0.0010000000000000000208,0.012999999999999999403,-0.012999999999999999403,334400.0,299870.0,0.044999999999999998334,50.10000000000000142,50.0,NULL);
INSERT INTO samples VALUES(1,2,0.0020000000000000000416,0.020000000000000000416,-0.020000000000000000416,334500.0,NULL,0.044999999999999998334,50.20000000000000284,50.0,NULL);
INSERT INTO samples VALUES(1,3,0.0030000000000000000624,0.10000000000000000555,-0.10000000000000000555,334600.0,299700.0,0.045100000000000001199,50.299999999999997156,50.0,NULL);
INSERT INTO samples VALUES(2,0,0.0,0.0,0.0,300000.0,200000.0,0.010000000000000000208,0.10000000000000000555,NULL,NULL);
INSERT INTO samples VALUES(2,1,0.0010000000000000000208,0.5,-0.5,300001.0,200001.0,0.020000000000000000416,0.2000000000000000111,NULL,NULL);
CREATE TABLE sample_extras (
  run_no  INTEGER NOT NULL,
  channel INTEGER NOT NULL,
  k       INTEGER NOT NULL,
  value   REAL,
  PRIMARY KEY (run_no, channel, k),
  FOREIGN KEY (run_no, channel) REFERENCES channels (run_no, position) ON DELETE CASCADE
) STRICT, WITHOUT ROWID;
INSERT INTO sample_extras VALUES(1,8,0,301.5);
INSERT INTO sample_extras VALUES(1,8,2,301.125);
INSERT INTO sample_extras VALUES(1,8,3,301.0);
CREATE INDEX runs_by_start ON runs (started_at DESC, run_no DESC);
CREATE INDEX runs_running ON runs (status) WHERE status = 'running';
CREATE INDEX lineage_by_parent ON lineage (parent_id);
CREATE VIEW run_samples AS
  SELECT r.id AS run_id, s.k, s.t, s.u1, s.u2, s.p1, s.p2, s.x, s.f, s.f_ref, s.ps
  FROM samples s JOIN runs r ON r.run_no = s.run_no;
CREATE VIEW run_extras AS
  SELECT r.id AS run_id, c.name AS channel, e.k, e.value
  FROM sample_extras e
  JOIN channels c ON c.run_no = e.run_no AND c.position = e.channel
  JOIN runs r ON r.run_no = e.run_no;
COMMIT;
PRAGMA application_id=1886283378;
PRAGMA user_version=1;
