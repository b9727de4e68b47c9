// Runs side by side: what each was run with (configuration), what it found (parameters) and
// how well it did (metrics), whatever its kind.
#include <charconv>
#include <unordered_map>

#include <nlohmann/json.hpp>

#include "pneuforce/core/error.hpp"
#include "pneuforce/db/run_io.hpp"

namespace pneuforce::db {
namespace {

std::string number_text(double v) {
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, end);
}

// Rows in the order keys are first met, across all runs.
class Table {
 public:
  explicit Table(std::size_t runs) : runs_(runs) {}
  void set(const std::string& section, const std::string& key, std::size_t run, std::string value) {
    const std::string id = section + '\x1f' + key;
    auto [it, inserted] = index_.try_emplace(id, rows_.size());
    if (inserted) rows_.push_back({section, key, std::vector<std::optional<std::string>>(runs_), false});
    rows_[it->second].values[run] = std::move(value);
  }
  std::vector<ComparisonRow> finish() && {
    for (auto& row : rows_)
      for (const auto& v : row.values) row.differs |= v != row.values.front();
    return std::move(rows_);
  }

 private:
  std::size_t runs_;
  std::unordered_map<std::string, std::size_t> index_;
  std::vector<ComparisonRow> rows_;
};

void flatten(const nlohmann::json& node, const std::string& prefix, std::size_t run, Table& table) {
  if (node.is_object() && !node.empty()) {
    for (const auto& [key, value] : node.items()) flatten(value, prefix.empty() ? key : prefix + "." + key, run, table);
    return;
  }
  if (prefix.empty()) return;
  if (node.is_string())
    table.set("config", prefix, run, node.get<std::string>());
  else if (node.is_number_float())
    table.set("config", prefix, run, number_text(node.get<double>()));
  else
    table.set("config", prefix, run, node.dump());
}

void add_run_fields(const RunInfo& r, std::size_t i, Table& t) {
  t.set("run", "kind", i, to_string(r.kind));
  t.set("run", "name", i, r.name);
  t.set("run", "status", i, to_string(r.status));
  if (!r.status_reason.empty()) t.set("run", "status_reason", i, r.status_reason);
  t.set("run", "started_at", i, r.started_at);
  t.set("run", "software_version", i, r.software_version);
  t.set("run", "git_commit", i, r.git_commit);
  t.set("run", "host", i, r.host);
  if (r.seed) t.set("run", "seed", i, std::to_string(*r.seed));
}

}  // namespace

RunComparison compare_runs(Store& store, const std::vector<std::string>& ids) {
  RunComparison out;
  for (const auto& id : ids) {
    auto run = store.find_run(id);
    if (!run) throw InputError("run '" + id + "': no such run in " + store.path());
    out.runs.push_back(std::move(*run));
  }
  Table table(out.runs.size());
  for (std::size_t i = 0; i < out.runs.size(); ++i) {
    const RunInfo& r = out.runs[i];
    add_run_fields(r, i, table);
    const auto config = nlohmann::json::parse(r.config_json, nullptr, false);
    if (!config.is_discarded()) flatten(config, "", i, table);
    for (const auto& p : store.parameters(r.id)) {
      table.set("parameter", p.name, i, number_text(p.value));
      if (p.std_error) table.set("parameter", p.name + " std_error", i, number_text(*p.std_error));
      if (p.fixed) table.set("parameter", p.name + " fixed", i, "true");
    }
    for (const auto& m : store.metrics(r.id))
      table.set("metric", m.scenario.empty() ? m.key : m.scenario + "/" + m.key, i, number_text(m.value));
  }
  out.rows = std::move(table).finish();
  return out;
}

}  // namespace pneuforce::db
