// Import and export of rig logs, and lineage chains.
#include <charconv>
#include <filesystem>
#include <set>

#include <nlohmann/json.hpp>

#include "pneuforce/core/error.hpp"
#include "pneuforce/db/run_io.hpp"

namespace pneuforce::db {
namespace {

std::optional<std::int64_t> integer_meta(const RigLog& log, const std::string& key) {
  const auto text = log.meta(key);
  if (!text) return std::nullopt;
  std::int64_t value = 0;
  auto [end, ec] = std::from_chars(text->data(), text->data() + text->size(), value);
  if (ec != std::errc() || end != text->data() + text->size()) return std::nullopt;
  return value;
}

std::string source_path(const std::string& path) {
  std::error_code ec;
  const auto absolute = std::filesystem::absolute(path, ec);
  return ec ? path : absolute.string();
}

NewRun experiment_run(const RigLog& log, const std::string& path, const std::string& profile,
                      const std::string& suffix) {
  NewRun run;
  run.kind = RunKind::experiment;
  run.name = log.meta("name").value_or(std::filesystem::path(path).stem().string()) + suffix;
  run.seed = integer_meta(log, "seed");
  nlohmann::ordered_json metadata = nlohmann::ordered_json::object();
  for (const auto& [key, value] : log.metadata) metadata[key] = value;
  nlohmann::ordered_json config{{"source_file", source_path(path)}};
  if (!profile.empty()) config["profile"] = profile;
  config["metadata"] = metadata;
  config["columns"] = log.columns;
  config["rows"] = log.rows();
  run.config_json = config.dump();
  return run;
}

std::vector<MetricRecord> timing_metrics(const TimingReport& r) {
  std::vector<MetricRecord> m{{"import", "jitter_mean_step_s", r.mean_step_s},
                              {"import", "jitter_std_s", r.std_step_s},
                              {"import", "jitter_worst_step_s", r.worst_step_s},
                              {"import", "resampled", r.resampled ? 1.0 : 0.0}};
  for (const auto& c : r.changes) {
    m.push_back({"import", "change_max_" + c.channel, c.change_max});
    m.push_back({"import", "change_rms_" + c.channel, c.change_rms});
    m.push_back({"import", "interp_error_bound_" + c.channel, c.interp_error_bound});
  }
  return m;
}

std::string raw_times_csv(const std::vector<double>& t) {
  std::string out = "t_s\n";
  out.reserve(t.size() * 12);
  char buf[32];
  for (double v : t) {
    const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round trip
    out.append(buf, r.ptr);
    out += '\n';
  }
  return out;
}

bool ends_with_mat(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  return ext == ".mat" || ext == ".MAT";
}

}  // namespace

std::vector<ImportedRun> import_log_file(Store& store, const std::string& path, const LogProfile* profile) {
  if (!profile && !ends_with_mat(path)) {
    const std::string id = import_rig_log_file(store, path);
    return {{id, static_cast<std::size_t>(store.sample_count(id)), ""}};
  }
  const LogProfile native = LogProfile::native_mat();
  const LogProfile& p = profile ? *profile : native;
  ProfiledLog read = read_profiled_log(path, p);
  std::vector<ImportedRun> out;
  const std::size_t n = read.segments.size();
  for (std::size_t i = 0; i < n; ++i) {
    const ProfiledSegment& seg = read.segments[i];
    const std::string suffix = n > 1 ? "-seg" + std::to_string(i + 1) : "";
    // The run, its samples, the timing metrics and the raw times in one transaction: a segment is
    // stored whole or not at all.
    std::vector<ArtifactRecord> artifacts;
    if (seg.timing.resampled) artifacts.push_back({"raw-times.csv", "text/csv", raw_times_csv(seg.raw_t)});
    const std::string id =
        store.import_rig_log(seg.log, experiment_run(seg.log, path, profile ? source_path(p.source) : "", suffix),
                             timing_metrics(seg.timing), artifacts);
    out.push_back({id, seg.log.rows(), seg.timing.BriefReport()});
  }
  return out;
}

std::optional<ExportFormat> export_format_from_string(const std::string& text) {
  if (text == "csv") return ExportFormat::csv;
  if (text == "mat") return ExportFormat::mat;
  if (text == "mat73") return ExportFormat::mat73;
  return std::nullopt;
}

std::string import_rig_log_file(Store& store, const std::string& path) {
  const RigLog log = read_rig_log(path);
  NewRun run;
  run.kind = RunKind::experiment;
  run.name = log.meta("name").value_or(std::filesystem::path(path).stem().string());
  run.seed = integer_meta(log, "seed");
  nlohmann::ordered_json metadata = nlohmann::ordered_json::object();
  for (const auto& [key, value] : log.metadata) metadata[key] = value;
  std::error_code ec;
  const auto absolute = std::filesystem::absolute(path, ec);
  run.config_json = nlohmann::ordered_json{
      {"source_file", ec ? path : absolute.string()},
      {"metadata", metadata},
      {"columns", log.columns},
      {"rows",
       log.rows()}}.dump();
  return store.import_rig_log(log, run);
}

void export_run(Store& store, const std::string& id, const std::string& out_path, ExportFormat format) {
  const auto run = store.find_run(id);
  if (!run) throw InputError("run '" + id + "': no such run in " + store.path());
  RigLog log = store.samples(run->id);
  if (log.columns.empty()) throw InputError("run " + run->id + ": has no samples to export");
  if (format == ExportFormat::csv) return write_rig_log(log, out_path);
  if (!log.meta("run_id")) log.set_meta("run_id", run->id);
  if (!log.meta("run_name")) log.set_meta("run_name", run->name);
  write_mat_log(log, out_path, format == ExportFormat::mat73 ? MatVersion::v73 : MatVersion::v5);
}

std::vector<LineageStep> lineage(Store& store, const std::string& id) {
  const auto start = store.find_run(id);
  if (!start) throw InputError("run '" + id + "': no such run in " + store.path());
  std::vector<LineageStep> steps;
  std::set<std::string> seen;
  // Depth first with an explicit stack, so that a deep chain cannot overflow the call stack.
  std::vector<LineageStep> stack{{*start, "", 0}};
  while (!stack.empty()) {
    LineageStep step = std::move(stack.back());
    stack.pop_back();
    if (!seen.insert(step.run.id).second) continue;
    const auto parents = store.parents(step.run.id);
    for (auto it = parents.rbegin(); it != parents.rend(); ++it)
      if (auto parent = store.find_run(it->parent_id)) stack.push_back({*parent, it->role, step.depth + 1});
    steps.push_back(std::move(step));
  }
  return steps;
}

}  // namespace pneuforce::db
