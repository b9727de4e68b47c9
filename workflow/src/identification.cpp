#include "pneuforce/workflow/identification.hpp"

#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "pneuforce/core/error.hpp"
#include "pneuforce/identify/config.hpp"
#include "pneuforce/workflow/artifacts.hpp"

namespace pneuforce::workflow {

namespace {
using json = nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

json finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
double number(const json& j, const char* key, double fallback = kNaN) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : fallback;
}
std::string text(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : "";
}
bool flag(const json& j, const char* key, bool fallback) {
  const auto it = j.find(key);
  return it != j.end() && it->is_boolean() ? it->get<bool>() : fallback;
}
const json& array(const json& j, const char* key) {
  static const json empty = json::array();
  const auto it = j.find(key);
  return it != j.end() && it->is_array() ? *it : empty;
}
std::vector<double> numbers(const json& j, const char* key) {
  std::vector<double> out;
  for (const auto& v : array(j, key)) out.push_back(v.is_number() ? v.get<double>() : kNaN);
  return out;
}

json matrix_json(const Eigen::MatrixXd& m) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(row);
  }
  return rows;
}

// A {"names", "matrix"} square over named rows; false when it is not one.
bool read_matrix(const json& m, std::vector<std::string>* names, Eigen::MatrixXd* out) {
  if (!m.is_object()) return false;
  const json& n = array(m, "names");
  const json& rows = array(m, "matrix");
  if (n.empty() || rows.size() != n.size()) return false;
  names->clear();
  for (const auto& name : n) {
    if (!name.is_string()) return false;
    names->push_back(name.get<std::string>());
  }
  const auto size = static_cast<Eigen::Index>(n.size());
  out->resize(size, size);
  for (Eigen::Index i = 0; i < size; ++i) {
    const json& row = rows[static_cast<std::size_t>(i)];
    if (!row.is_array() || row.size() != n.size()) return false;
    for (Eigen::Index j = 0; j < size; ++j) {
      const json& v = row[static_cast<std::size_t>(j)];
      if (!v.is_number()) return false;
      (*out)(i, j) = v.get<double>();
    }
  }
  return true;
}

json traces_json(const std::vector<LogTrace>& logs) {
  json out = json::array();
  for (const auto& l : logs) {
    json channels = json::array();
    for (const auto& c : l.channels)
      channels.push_back({{"name", c.name}, {"unit", c.unit}, {"measured", c.measured}, {"simulated", c.simulated}});
    out.push_back({{"name", l.name}, {"run_id", l.run_id}, {"role", l.role}, {"t", l.t}, {"channels", channels}});
  }
  return out;
}

std::vector<LogTrace> read_traces(const json& doc) {
  std::vector<LogTrace> out;
  for (const auto& l : array(doc, "logs")) {
    LogTrace t{text(l, "name"), text(l, "run_id"), text(l, "role"), numbers(l, "t"), {}};
    for (const auto& c : array(l, "channels"))
      t.channels.push_back({text(c, "name"), text(c, "unit"), numbers(c, "measured"), numbers(c, "simulated")});
    out.push_back(std::move(t));
  }
  return out;
}
}  // namespace

IdentificationRecord identification_record(const identify::IdentifyResult& r, const std::string& run_id) {
  IdentificationRecord rec;
  rec.run_id = run_id;
  rec.ok = r.summary.ok;
  rec.failure = r.summary.message;
  for (const auto& e : r.estimates)
    rec.parameters.push_back({e.name, e.unit, e.start, e.estimate, e.std_error,
                              std::isfinite(e.ci_low) ? e.ci_low : kNaN, std::isfinite(e.ci_high) ? e.ci_high : kNaN,
                              e.lower, e.upper, e.fixed, e.at_bound, e.undetermined});
  for (const auto& f : r.summary.fits) {
    LogFitRow row{f.name, f.role, f.simulated_ok, {}};
    for (const auto& c : f.channels) row.channels.push_back({c.channel, c.fit_percent, c.rms, c.noise_sigma});
    rec.fits.push_back(std::move(row));
  }
  for (const auto& s : r.summary.stages)
    rec.stages.push_back({identify::to_string(s.stage), s.termination, s.iterations, s.initial_cost, s.final_cost,
                          s.time_s, s.converged, s.method, identify::to_string(s.termination_type)});
  for (const auto& s : r.summary.residuals)
    rec.residuals.push_back({s.channel, s.mean, s.std_dev, s.max_abs, s.outlier_fraction});
  rec.undetermined = r.summary.undetermined;
  rec.residual_variance = r.summary.residual_variance;
  rec.residual_correlation_samples = r.summary.residual_correlation_samples;
  rec.total_time_s = r.summary.total_time_s;
  for (auto id : r.free_ids) rec.covariance_names.emplace_back(plant::param_info(id).name);
  rec.covariance = r.covariance;
  return rec;
}

std::string to_json(const IdentificationRecord& rec) {
  json params = json::array();
  for (const auto& e : rec.parameters)
    params.push_back({{"name", e.name},
                      {"unit", e.unit},
                      {"start", e.start},
                      {"estimate", e.estimate},
                      {"std_error", e.std_error},
                      {"ci95", {finite(e.ci_low), finite(e.ci_high)}},
                      {"lower", e.lower},
                      {"upper", e.upper},
                      {"fixed", e.fixed},
                      {"at_bound", e.at_bound},
                      {"undetermined", e.undetermined}});
  json fits = json::array();
  for (const auto& f : rec.fits) {
    json ch = json::object();
    for (const auto& c : f.channels)
      ch[c.channel] = {
          {"fit_percent", finite(c.fit_percent)}, {"rms", finite(c.rms)}, {"noise_sigma", finite(c.noise_sigma)}};
    fits.push_back({{"log", f.log}, {"role", f.role}, {"simulated_ok", f.simulated_ok}, {"channels", ch}});
  }
  json stages = json::array();
  for (const auto& s : rec.stages)
    stages.push_back({{"stage", s.stage},
                      {"iterations", s.iterations},
                      {"initial_cost", s.initial_cost},
                      {"final_cost", s.final_cost},
                      {"time_s", s.time_s},
                      {"converged", s.converged},
                      {"method", s.method},
                      {"status", s.status},
                      {"termination", s.termination}});
  json residuals = json::array();
  for (const auto& s : rec.residuals)
    residuals.push_back({{"channel", s.channel},
                         {"mean", s.mean},
                         {"std_dev", s.std_dev},
                         {"max_abs", s.max_abs},
                         {"outlier_fraction", s.outlier_fraction}});
  json doc = {{"run_id", rec.run_id},
              {"ok", rec.ok},
              {"message", rec.failure},
              {"parameters", params},
              {"fits", fits},
              {"stages", stages},
              {"residuals", residuals},
              {"undetermined", rec.undetermined},
              {"residual_variance", rec.residual_variance},
              {"residual_correlation_samples", rec.residual_correlation_samples},
              {rec.covariance_is_correlation ? "correlation" : "covariance",
               {{"names", rec.covariance_names}, {"matrix", matrix_json(rec.covariance)}}},
              {"total_time_s", rec.total_time_s}};
  if (!rec.logs.empty()) doc["logs"] = traces_json(rec.logs);
  return doc.dump(2);
}

IdentificationRecord parse_identification(std::string_view text_in, const std::string& source) {
  const json doc = json::parse(text_in, nullptr, false);
  if (doc.is_discarded() || !doc.is_object())
    throw InputError(source + ": expected an identification record (JSON object)");
  IdentificationRecord rec;
  rec.run_id = text(doc, "run_id");
  rec.ok = flag(doc, "ok", false);
  rec.failure = text(doc, "message");
  for (const auto& p : array(doc, "parameters")) {
    ParameterRow row{text(p, "name"),
                     text(p, "unit"),
                     number(p, "start"),
                     number(p, "estimate"),
                     number(p, "std_error", 0.0),
                     kNaN,
                     kNaN,
                     number(p, "lower"),
                     number(p, "upper"),
                     flag(p, "fixed", false),
                     flag(p, "at_bound", false),
                     flag(p, "undetermined", false)};
    const json& ci = array(p, "ci95");
    if (ci.size() == 2)
      row.ci_low = ci[0].is_number() ? ci[0].get<double>() : kNaN,
      row.ci_high = ci[1].is_number() ? ci[1].get<double>() : kNaN;
    rec.parameters.push_back(std::move(row));
  }
  for (const auto& f : array(doc, "fits")) {
    LogFitRow row{text(f, "log"), text(f, "role"), flag(f, "simulated_ok", true), {}};
    if (const auto it = f.find("channels"); it != f.end() && it->is_object())
      for (const auto& [name, c] : it->items())
        row.channels.push_back({name, number(c, "fit_percent"), number(c, "rms"), number(c, "noise_sigma")});
    rec.fits.push_back(std::move(row));
  }
  for (const auto& s : array(doc, "stages"))
    rec.stages.push_back({text(s, "stage"), text(s, "termination"), static_cast<int>(number(s, "iterations", 0.0)),
                          number(s, "initial_cost"), number(s, "final_cost"), number(s, "time_s"),
                          flag(s, "converged", false), text(s, "method"), text(s, "status")});
  for (const auto& s : array(doc, "residuals"))
    rec.residuals.push_back({text(s, "channel"), number(s, "mean"), number(s, "std_dev"), number(s, "max_abs"),
                             number(s, "outlier_fraction")});
  for (const auto& u : array(doc, "undetermined"))
    if (u.is_string()) rec.undetermined.push_back(u.get<std::string>());
  rec.residual_variance = number(doc, "residual_variance", 0.0);
  rec.residual_correlation_samples = number(doc, "residual_correlation_samples", 1.0);
  rec.total_time_s = number(doc, "total_time_s", 0.0);
  if (const auto it = doc.find("covariance");
      it == doc.end() || !read_matrix(*it, &rec.covariance_names, &rec.covariance)) {
    rec.covariance_names.clear();
    if (const auto c = doc.find("correlation");
        c != doc.end() && read_matrix(*c, &rec.covariance_names, &rec.covariance))
      rec.covariance_is_correlation = true;
    else
      rec.covariance_names.clear(), rec.covariance.resize(0, 0);
  }
  rec.logs = read_traces(doc);
  return rec;
}

void store_identification(db::Store& store, const std::string& id, const identify::IdentifyResult& r,
                          const identify::IdentifyOptions& options, const std::vector<LogTrace>& logs) {
  std::vector<db::ParameterRecord> params;
  for (const auto& e : r.estimates) {
    db::ParameterRecord p{e.name, e.estimate, e.lower, e.upper, std::nullopt, e.fixed, e.unit};
    if (!e.fixed && !e.undetermined) p.std_error = e.std_error;
    params.push_back(p);
  }
  store.add_parameters(id, params);
  std::vector<db::MetricRecord> metrics;
  for (const auto& f : r.summary.fits)
    for (const auto& c : f.channels)
      if (std::isfinite(c.fit_percent))
        metrics.push_back({f.role + ":" + f.name, "fit_" + c.channel + "_percent", c.fit_percent});
  for (const auto& s : r.summary.residuals) {
    metrics.push_back({"", "residual_" + s.channel + "_std_sigma", s.std_dev});
    metrics.push_back({"", "residual_" + s.channel + "_outlier_fraction", s.outlier_fraction});
  }
  metrics.push_back({"", "residual_variance", r.summary.residual_variance});
  metrics.push_back({"", "residual_correlation_samples", r.summary.residual_correlation_samples});
  // A converged fit several times above its noise (identify::kAboveNoiseFactor): a local minimum.
  metrics.push_back({"", "residual_worst_variance_factor", r.summary.worst_variance_factor});
  metrics.push_back({"", "residual_above_noise", r.summary.above_noise ? 1.0 : 0.0});
  metrics.push_back({"", "undetermined_count", static_cast<double>(r.summary.undetermined.size())});
  metrics.push_back({"", "total_time_s", r.summary.total_time_s});
  store.add_metrics(id, metrics);
  store.add_artifact(id, {artifact::kCeresSummary, artifact::kText, r.summary.FullReport()});
  store.add_artifact(id, {artifact::kIdentifyConfig, artifact::kToml, identify::identify_config_to_toml(options)});
  if (r.summary.ok) store.add_artifact(id, {artifact::kPlant, artifact::kToml, plant::params_to_toml(r.params)});
  IdentificationRecord rec = identification_record(r, id);
  rec.logs = logs;
  store.add_artifact(id, {artifact::kIdentification, artifact::kJson, to_json(rec)});
}

std::optional<IdentificationRecord> load_identification(db::Store& store, const std::string& run_id) {
  const auto a = store.artifact(run_id, artifact::kIdentification);
  if (!a) return std::nullopt;
  return parse_identification(a->content, "run " + run_id + " " + artifact::kIdentification);
}

}  // namespace pneuforce::workflow
