// What a run records besides its samples: parameters, metrics, artifacts, lineage and tags.
#include "pneuforce/core/error.hpp"
#include "sqlite_store.hpp"

namespace pneuforce::db {

void SqliteStore::add_parameters(const std::string& id, const std::vector<ParameterRecord>& params) {
  const std::string run = resolve(id);
  sql::Transaction tx(db_);
  auto& s = db_.prepare(
      "INSERT INTO parameters (run_id, name, value, lower, upper, std_error, fixed, unit) VALUES (?, ?, ?, ?, ?, ?, ?, "
      "?) "
      "ON CONFLICT (run_id, name) DO UPDATE SET value = excluded.value, lower = excluded.lower, upper = "
      "excluded.upper, "
      "std_error = excluded.std_error, fixed = excluded.fixed, unit = excluded.unit");
  for (const auto& p : params) {
    s.bind(1, run).bind(2, p.name).bind(3, p.value).bind(4, p.lower).bind(5, p.upper).bind(6, p.std_error);
    s.bind(7, p.fixed ? 1 : 0).bind(8, p.unit).run();
  }
  tx.commit();
}

void SqliteStore::insert_metrics(const std::string& id, const std::vector<MetricRecord>& metrics) {
  auto& s = db_.prepare(
      "INSERT INTO metrics (run_id, scenario, key, value) VALUES (?, ?, ?, ?) "
      "ON CONFLICT (run_id, scenario, key) DO UPDATE SET value = excluded.value");
  for (const auto& m : metrics) s.bind(1, id).bind(2, m.scenario).bind(3, m.key).bind(4, m.value).run();
}

void SqliteStore::add_metrics(const std::string& id, const std::vector<MetricRecord>& metrics) {
  const std::string run = resolve(id);
  sql::Transaction tx(db_);
  insert_metrics(run, metrics);
  tx.commit();
}

void SqliteStore::insert_artifact(const std::string& id, const ArtifactRecord& artifact) {
  if (artifact.name.empty()) throw InputError("artifact: a name is required");
  auto& s = db_.prepare(
      "INSERT INTO artifacts (run_id, name, media_type, content, created_at) VALUES (?, ?, ?, ?, ?) "
      "ON CONFLICT (run_id, name) DO UPDATE SET media_type = excluded.media_type, content = excluded.content, "
      "created_at = excluded.created_at");
  // The content is bound in place (run() is done with it before returning): an import's raw
  // timestamps are 30 MB.
  s.bind(1, id)
      .bind(2, artifact.name)
      .bind(3, artifact.media_type)
      .bind_blob_static(4, artifact.content.data(), artifact.content.size())
      .bind(5, utc_now_iso());
  s.run();
}

void SqliteStore::add_artifact(const std::string& id, const ArtifactRecord& artifact) {
  if (artifact.name.empty()) throw InputError("artifact: a name is required");
  insert_artifact(resolve(id), artifact);
}

void SqliteStore::add_lineage(const std::string& id, const std::vector<LineageRecord>& parents) {
  const std::string run = resolve(id);
  std::vector<std::string> parent_ids;
  for (const auto& p : parents) {
    const std::string parent = resolve(p.parent_id);
    if (parent == run) throw InputError("lineage: run " + run + " cannot derive from itself");
    parent_ids.push_back(parent);
  }
  sql::Transaction tx(db_);
  auto& s = db_.prepare("INSERT OR IGNORE INTO lineage (run_id, parent_id, role) VALUES (?, ?, ?)");
  for (std::size_t i = 0; i < parents.size(); ++i) s.bind(1, run).bind(2, parent_ids[i]).bind(3, parents[i].role).run();
  tx.commit();
}

void SqliteStore::set_tag(const std::string& id, const std::string& key, const std::string& value) {
  const std::string run = resolve(id);
  db_.prepare(
         "INSERT INTO tags (run_id, key, value) VALUES (?, ?, ?) ON CONFLICT (run_id, key) DO UPDATE SET value = "
         "excluded.value")
      .bind(1, run)
      .bind(2, key)
      .bind(3, value)
      .run();
}

std::vector<ParameterRecord> SqliteStore::parameters(const std::string& id) {
  auto& s = db_.prepare(
      "SELECT name, value, lower, upper, std_error, fixed, unit FROM parameters WHERE run_id = ? ORDER BY rowid");
  s.bind(1, resolve(id));
  std::vector<ParameterRecord> out;
  while (s.step())
    out.push_back({s.text(0), s.real(1), s.optional_real(2), s.optional_real(3), s.optional_real(4), s.integer(5) != 0,
                   s.text(6)});
  s.reset();
  return out;
}

std::vector<MetricRecord> SqliteStore::metrics(const std::string& id) {
  auto& s = db_.prepare("SELECT scenario, key, value FROM metrics WHERE run_id = ? ORDER BY rowid");
  s.bind(1, resolve(id));
  std::vector<MetricRecord> out;
  while (s.step()) out.push_back({s.text(0), s.text(1), s.real(2)});
  s.reset();
  return out;
}

std::vector<ArtifactRecord> SqliteStore::artifacts(const std::string& id) {
  auto& s = db_.prepare("SELECT name, media_type, content FROM artifacts WHERE run_id = ? ORDER BY rowid");
  s.bind(1, resolve(id));
  std::vector<ArtifactRecord> out;
  while (s.step()) out.push_back({s.text(0), s.text(1), s.blob(2)});
  s.reset();
  return out;
}

std::optional<ArtifactRecord> SqliteStore::artifact(const std::string& id, const std::string& name) {
  auto& s = db_.prepare("SELECT name, media_type, content FROM artifacts WHERE run_id = ? AND name = ?");
  s.bind(1, resolve(id)).bind(2, name);
  std::optional<ArtifactRecord> out;
  if (s.step()) out = ArtifactRecord{s.text(0), s.text(1), s.blob(2)};
  s.reset();
  return out;
}

std::vector<LineageRecord> SqliteStore::parents(const std::string& id) {
  auto& s = db_.prepare("SELECT parent_id, role FROM lineage WHERE run_id = ? ORDER BY role, parent_id");
  s.bind(1, resolve(id));
  std::vector<LineageRecord> out;
  while (s.step()) out.push_back({s.text(0), s.text(1)});
  s.reset();
  return out;
}

std::vector<std::string> SqliteStore::children(const std::string& id) {
  auto& s = db_.prepare("SELECT DISTINCT run_id FROM lineage WHERE parent_id = ? ORDER BY run_id");
  s.bind(1, resolve(id));
  std::vector<std::string> out;
  while (s.step()) out.push_back(s.text(0));
  s.reset();
  return out;
}

std::vector<std::pair<std::string, std::string>> SqliteStore::tags(const std::string& id) {
  auto& s = db_.prepare("SELECT key, value FROM tags WHERE run_id = ? ORDER BY key");
  s.bind(1, resolve(id));
  std::vector<std::pair<std::string, std::string>> out;
  while (s.step()) out.emplace_back(s.text(0), s.text(1));
  s.reset();
  return out;
}

}  // namespace pneuforce::db
