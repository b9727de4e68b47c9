// Identification runs: measured against simulated channels per log, residuals, parameter
// correlations. The data come from the run's "identification.json" artifact (docs/reports.md
// gives the fields read); what is absent is said on the page.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "html.hpp"
#include "sections.hpp"

namespace pneuforce::reports {
namespace {

std::vector<double> numbers(const nlohmann::json& j) {
  std::vector<double> out;
  if (!j.is_array()) return out;
  out.reserve(j.size());
  for (const auto& v : j) out.push_back(v.is_number() ? v.get<double>() : NAN);
  return out;
}

std::string text(const nlohmann::json& j, const char* key, const std::string& fallback = "") {
  auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : fallback;
}

struct Channel {
  std::string name, unit;
  std::vector<double> measured, simulated, residual;
};

// Channels as an array of objects with "name" or as an object keyed by channel name.
std::vector<Channel> read_channels(const nlohmann::json& log) {
  std::vector<Channel> out;
  auto it = log.find("channels");
  if (it == log.end()) return out;
  auto read_one = [&](const std::string& name, const nlohmann::json& c) {
    Channel ch{name, text(c, "unit"), numbers(c.value("measured", nlohmann::json())),
               numbers(c.value("simulated", nlohmann::json())), numbers(c.value("residual", nlohmann::json()))};
    if (ch.residual.empty() && ch.measured.size() == ch.simulated.size()) {
      ch.residual.resize(ch.measured.size());
      for (std::size_t k = 0; k < ch.measured.size(); ++k) ch.residual[k] = ch.measured[k] - ch.simulated[k];
    }
    out.push_back(std::move(ch));
  };
  if (it->is_array()) {
    for (const auto& c : *it)
      if (c.is_object()) read_one(text(c, "name", "channel " + std::to_string(out.size() + 1)), c);
  } else if (it->is_object()) {
    for (const auto& [name, c] : it->items())
      if (c.is_object()) read_one(name, c);
  }
  return out;
}

// The time axis of a log: "t", else k*"sample_period_s", else the sample index.
std::vector<double> log_time(const nlohmann::json& log, std::size_t rows) {
  auto t = numbers(log.value("t", nlohmann::json()));
  if (t.size() == rows) return t;
  const double period = log.value("sample_period_s", 0.0) > 0.0 ? log.value("sample_period_s", 0.0) : 1.0;
  t.resize(rows);
  for (std::size_t k = 0; k < rows; ++k) t[k] = static_cast<double>(k) * period;
  return t;
}

void add_log_charts(Page& page, const RunData& run, const nlohmann::json& log, std::size_t index) {
  const std::string name = text(log, "name", "log " + std::to_string(index + 1));
  const std::string role = text(log, "role");
  auto& b = page.body();
  b += "<h4>" + escape_html(name) + (role.empty() ? "" : " <span class=\"pf-diff\">" + escape_html(role) + "</span>");
  const std::string source = text(log, "run_id");
  if (!source.empty()) b += " <span class=\"pf-diff\">from run " + escape_html(source) + "</span>";
  b += "</h4>\n";
  const auto channels = read_channels(log);
  if (channels.empty()) {
    page.missing(run_label(run), "Log \"" + name + "\" has no channels with measured and simulated values.");
    return;
  }
  const std::size_t rows = channels.front().measured.size();
  const auto t = log_time(log, rows);
  const Decimation plan = page.decimation_for(rows);
  const int t_index = page.add_time(t, plan);
  const std::string sync = "ident-" + run.info.id + "-" + std::to_string(index);
  b += "<div class=\"pf-grid\">\n";
  for (const auto& ch : channels) {
    if (ch.measured.size() != rows || ch.simulated.size() != rows) {
      page.missing(run_label(run), "Log \"" + name + "\", channel \"" + ch.name + "\": measured and simulated differ in length.");
      continue;
    }
    const std::string unit = ch.unit.empty() ? "" : " (" + ch.unit + ")";
    ChartSpec fit{"Measured and simulated " + ch.name, "t (s)", ch.name + unit};
    fit.x = t_index;
    fit.sync = sync;
    fit.series = {{"measured", page.add_trace(ch.measured, plan), palette_color(0)},
                  {"simulated", page.add_trace(ch.simulated, plan), palette_color(1), true}};
    page.add_chart(fit);
    ChartSpec residual{"Residual " + ch.name + " (measured - simulated)", "t (s)", ch.name + unit};
    residual.x = t_index;
    residual.sync = sync;
    residual.series = {{"residual", page.add_trace(ch.residual, plan), palette_color(4)}};
    page.add_chart(residual);
  }
  b += "</div>\n";
}

// White at 0, red towards +1, blue towards -1.
std::string heat_color(double r) {
  const double a = std::min(1.0, std::abs(r));
  const int fade = static_cast<int>(std::lround(255.0 * (1.0 - a)));
  char buf[32];
  if (r >= 0) std::snprintf(buf, sizeof buf, "rgb(255,%d,%d)", fade, fade);
  else std::snprintf(buf, sizeof buf, "rgb(%d,%d,255)", fade, fade);
  return buf;
}

// {"names": [...], "matrix": [[...]]} under "correlation", or the correlation computed from
// the same under "covariance" (what pneuforce identify stores): r_ij = C_ij/sqrt(C_ii*C_jj).
bool read_correlation(const nlohmann::json& doc, std::vector<std::string>& names, std::vector<std::vector<double>>& r) {
  const bool direct = doc.contains("correlation") && doc["correlation"].is_object();
  if (!direct && !(doc.contains("covariance") && doc["covariance"].is_object())) return false;
  const auto& m = doc[direct ? "correlation" : "covariance"];
  for (const auto& n : m.value("names", nlohmann::json::array())) names.push_back(n.is_string() ? n.get<std::string>() : "?");
  for (const auto& row : m.value("matrix", nlohmann::json::array())) r.push_back(numbers(row));
  if (names.empty() || r.size() != names.size()) return false;
  for (const auto& row : r)
    if (row.size() != names.size()) return false;
  if (!direct) {
    std::vector<double> sd(names.size());
    for (std::size_t i = 0; i < names.size(); ++i) sd[i] = std::sqrt(r[i][i]);
    for (std::size_t i = 0; i < names.size(); ++i)
      for (std::size_t j = 0; j < names.size(); ++j) r[i][j] = sd[i] > 0 && sd[j] > 0 ? r[i][j] / (sd[i] * sd[j]) : NAN;
  }
  return true;
}

void add_correlation(Page& page, const RunData& run, const nlohmann::json& doc) {
  page.body() += "<h3>Parameter correlations</h3>\n";
  std::vector<std::string> names;
  std::vector<std::vector<double>> matrix;
  if (!read_correlation(doc, names, matrix)) {
    page.missing(run_label(run), "No square correlation or covariance matrix over named parameters in identification.json.");
    return;
  }
  auto& b = page.body();
  b += "<p class=\"pf-meta\">Correlation of the estimates (from the covariance at the optimum): |r| near 1 "
       "means the data cannot tell the two parameters apart.</p>\n<table class=\"pf-heat\"><tr><th></th>";
  for (const auto& n : names) b += "<th>" + escape_html(n) + "</th>";
  b += "</tr>\n";
  for (std::size_t i = 0; i < names.size(); ++i) {
    b += "<tr><th class=\"pf-text\">" + escape_html(names[i]) + "</th>";
    for (std::size_t j = 0; j < names.size(); ++j) {
      const double r = matrix[i][j];
      if (!std::isfinite(r)) {
        b += "<td>-</td>";
        continue;
      }
      const bool dark = std::abs(r) > 0.6;
      b += "<td style=\"background:" + heat_color(r) + (dark ? ";color:#fff" : "") + "\" title=\"" +
           escape_html(names[i] + " / " + names[j]) + "\">" + format_number(r, 2) + "</td>";
    }
    b += "</tr>\n";
  }
  b += "</table>\n";
  page.add_heat_map_count();
}

// Fit per log and channel as pneuforce identify stores it: "fits": [{log, role, simulated_ok,
// channels: {f: {fit_percent, rms, noise_sigma}, ...}}] (channels may also be a list with "channel").
std::vector<std::pair<std::string, nlohmann::json>> fit_channels(const nlohmann::json& fit) {
  std::vector<std::pair<std::string, nlohmann::json>> out;
  const auto channels = fit.value("channels", nlohmann::json());
  if (channels.is_object())
    for (const auto& [name, c] : channels.items()) out.emplace_back(name, c);
  else if (channels.is_array())
    for (const auto& c : channels) out.emplace_back(text(c, "channel", text(c, "name")), c);
  return out;
}

void add_fit_table(Page& page, const nlohmann::json& doc) {
  auto fits = doc.find("fits");
  if (fits == doc.end() || !fits->is_array() || fits->empty()) return;
  std::vector<std::string> channels;
  for (const auto& f : *fits)
    for (const auto& [name, c] : fit_channels(f))
      if (!name.empty() && std::find(channels.begin(), channels.end(), name) == channels.end()) channels.push_back(name);
  auto& b = page.body();
  b += "<h3>Fit per log</h3>\n<p class=\"pf-meta\">fit % = 100*(1 - |y - yhat|/|y - mean y|) of a free run of the "
       "identified model driven by the log's commands; rms of y - yhat in the channel's unit.</p>\n"
       "<table><tr><th class=\"pf-text\">log</th><th class=\"pf-text\">role</th>";
  for (const auto& c : channels) b += "<th>fit " + escape_html(c) + " (%)</th>";
  for (const auto& c : channels) b += "<th>rms " + escape_html(c) + "</th>";
  b += "<th class=\"pf-text\">free run</th></tr>\n";
  for (const auto& f : *fits) {
    b += "<tr><td class=\"pf-text\">" + escape_html(text(f, "log", text(f, "name"))) + "</td><td class=\"pf-text\">" +
         escape_html(text(f, "role")) + "</td>";
    const auto values = fit_channels(f);
    for (const char* key : {"fit_percent", "rms"})
      for (const auto& c : channels) {
        double value = NAN;
        for (const auto& [name, fc] : values)
          if (name == c && fc.contains(key) && fc[key].is_number()) value = fc[key].get<double>();
        b += "<td>" + (std::isfinite(value) ? format_number(value, 4) : std::string("-")) + "</td>";
      }
    b += std::string("<td class=\"pf-text\">") + (f.value("simulated_ok", true) ? "ok" : "diverged") + "</td></tr>\n";
  }
  b += "</table>\n";
}

// "residuals": [{channel, mean, std_dev, max_abs, outlier_fraction}], in noise sigmas.
void add_residual_stats(Page& page, const nlohmann::json& doc) {
  auto stats = doc.find("residuals");
  if (stats == doc.end() || !stats->is_array() || stats->empty()) return;
  auto& b = page.body();
  b += "<h3>Residuals of the estimation logs</h3>\n<p class=\"pf-meta\">In noise sigmas: a mean far from 0 or a "
       "standard deviation far from 1 is what the model leaves unexplained.</p>\n<table><tr><th class=\"pf-text\">"
       "channel</th><th>mean</th><th>std</th><th>max |r|</th><th>|r| &gt; 5 (%)</th></tr>\n";
  for (const auto& r : *stats) {
    auto num = [&](const char* key) { return r.contains(key) && r[key].is_number() ? format_number(r[key].get<double>(), 3) : std::string("-"); };
    const double outliers = r.contains("outlier_fraction") && r["outlier_fraction"].is_number() ? 100.0 * r["outlier_fraction"].get<double>() : NAN;
    b += "<tr><td class=\"pf-text\">" + escape_html(text(r, "channel")) + "</td><td>" + num("mean") + "</td><td>" +
         num("std_dev") + "</td><td>" + num("max_abs") + "</td><td>" + format_number(outliers, 3) + "</td></tr>\n";
  }
  b += "</table>\n";
}

// "stages": [{stage, iterations, initial_cost, final_cost, time_s, converged, termination}].
void add_stages(Page& page, const nlohmann::json& doc) {
  auto stages = doc.find("stages");
  if (stages == doc.end() || !stages->is_array() || stages->empty()) return;
  auto num = [](const nlohmann::json& j, const char* key, int digits) {
    return j.contains(key) && j[key].is_number() ? format_number(j[key].get<double>(), digits) : std::string("-");
  };
  auto& b = page.body();
  b += "<h3>Solver stages</h3>\n<table><tr><th class=\"pf-text\">stage</th><th>iterations</th><th>initial cost</th>"
       "<th>final cost</th><th>time (s)</th><th class=\"pf-text\">converged</th><th class=\"pf-text\">termination</th></tr>\n";
  for (const auto& st : *stages)
    b += "<tr><td class=\"pf-text\">" + escape_html(text(st, "stage")) + "</td><td>" + num(st, "iterations", 6) +
         "</td><td>" + num(st, "initial_cost", 6) + "</td><td>" + num(st, "final_cost", 6) + "</td><td>" +
         num(st, "time_s", 3) + "</td><td class=\"pf-text\">" + (st.value("converged", false) ? "yes" : "no") +
         "</td><td class=\"pf-text\">" + escape_html(text(st, "termination")) + "</td></tr>\n";
  b += "</table>\n";
}

// start, interval and "undetermined" per parameter from "parameters": [{name, start, ci95, undetermined}].
std::map<std::string, ParameterExtra> parameter_extras(const nlohmann::json& doc) {
  std::map<std::string, ParameterExtra> out;
  if (!doc.contains("parameters") || !doc["parameters"].is_array()) return out;
  for (const auto& p : doc["parameters"]) {
    if (!p.is_object()) continue;
    ParameterExtra e;
    if (p.contains("start") && p["start"].is_number()) e.start = p["start"].get<double>();
    const auto ci = numbers(p.value("ci95", nlohmann::json()));
    if (ci.size() == 2 && std::isfinite(ci[0]) && std::isfinite(ci[1])) e.ci95 = std::make_pair(ci[0], ci[1]);
    e.undetermined = p.value("undetermined", false);
    out[text(p, "name")] = e;
  }
  return out;
}

void add_status(Page& page, const nlohmann::json& doc) {
  const std::string message = text(doc, "message");
  const bool ok = doc.value("ok", true);
  if (!ok || !message.empty())
    page.body() += std::string("<p class=\"") + (ok ? "pf-meta" : "pf-missing") + "\">" + (ok ? "" : "Identification failed: ") +
                   escape_html(message) + "</p>\n";
  std::string undetermined;
  for (const auto& n : doc.value("undetermined", nlohmann::json::array()))
    if (n.is_string()) undetermined += (undetermined.empty() ? "" : ", ") + n.get<std::string>();
  if (!undetermined.empty())
    page.body() += "<p class=\"pf-missing\">Not determined by the data (rank-deficient Jacobian): " +
                   escape_html(undetermined) + ".</p>\n";
}

}  // namespace

void add_identification(Page& page, const RunData& run) {
  auto doc = json_artifact(page, run, "identification.json");
  if (!doc || !doc->is_object()) {
    add_parameter_table(page, run);
    if (run.parameters.empty()) page.missing(run_label(run), "No parameters stored for this identification.");
    return;
  }
  add_status(page, *doc);
  const auto extras = parameter_extras(*doc);
  add_parameter_table(page, run, &extras);
  if (run.parameters.empty()) page.missing(run_label(run), "No parameters stored for this identification.");
  add_correlation(page, run, *doc);
  add_fit_table(page, *doc);
  add_residual_stats(page, *doc);
  add_stages(page, *doc);
  page.body() += "<h3>Measured and simulated channels</h3>\n";
  auto logs = doc->find("logs");
  if (logs == doc->end() || !logs->is_array() || logs->empty()) {
    page.missing(run_label(run), "identification.json holds no per-log traces (\"logs\"): measured against simulated "
                                 "channels and residuals over time cannot be drawn (docs/reports.md gives the fields).");
    return;
  }
  for (std::size_t i = 0; i < logs->size(); ++i) add_log_charts(page, run, (*logs)[i], i);
}

}  // namespace pneuforce::reports
