// The parts every kind of run shares: header, metrics table, parameter table, artifacts.
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "html.hpp"
#include "sections.hpp"

namespace pneuforce::reports {
namespace {

const std::vector<std::string>& spec_metric_order() {
  static const std::vector<std::string> keys = {"rmse_n", "rmse_pct", "iae_ns", "ise_n2s",
                                                "itae_ns2", "max_abs_n", "tv_per_s", "air_g"};
  return keys;
}

// The parents as HTML; a parent that is also in this report links to its section.
std::string lineage_html(const Page& page, const RunData& run) {
  std::string html;
  for (const auto& p : run.parents) {
    if (!html.empty()) html += ", ";
    const std::string id = escape_html(p.parent_id);
    html += page.has_run(p.parent_id) ? "<a href=\"#run-" + id + "\">" + id + "</a>" : id;
    if (!p.role.empty()) html += " (" + escape_html(p.role) + ")";
  }
  return html.empty() ? "none" : html;
}

void add_artifact_list(Page& page, const RunData& run) {
  if (run.artifacts.empty()) return;
  auto& b = page.body();
  b += "<details><summary>Artifacts (" + std::to_string(run.artifacts.size()) + ")</summary>\n";
  for (const auto& a : run.artifacts) {
    b += "<h4>" + escape_html(a.name) + " <span class=\"pf-diff\">" + escape_html(a.media_type) + ", " +
         std::to_string(a.content.size()) + " bytes</span></h4>\n";
    // Text artifacts are shown (cut to keep the page small); a report is never an artifact's
    // only copy, the database is.
    const bool text = a.media_type.rfind("text/", 0) == 0 || a.media_type == "application/toml" ||
                      a.media_type == "application/json";
    if (text) {
      constexpr std::size_t kShown = 20000;
      std::string shown = a.content.substr(0, kShown);
      if (a.content.size() > kShown) shown += "\n... (" + std::to_string(a.content.size() - kShown) + " more bytes)";
      b += "<pre class=\"pf-artifact\">" + escape_html(shown) + "</pre>\n";
    }
  }
  b += "</details>\n";
}

}  // namespace

std::string run_label(const RunData& run) {
  return run.info.name.empty() ? run.info.id : run.info.id + " (" + run.info.name + ")";
}

void add_run_header(Page& page, const RunData& run) {
  const auto& i = run.info;
  auto& b = page.body();
  b += "<h2>" + escape_html(std::string(db::to_string(i.kind))) + " run " + escape_html(run_label(run)) + "</h2>\n";
  b += "<table class=\"pf-kv\">\n";
  b += key_value_row("status", std::string(db::to_string(i.status)) +
                                   (i.status_reason.empty() ? "" : ": " + i.status_reason));
  b += key_value_row("started / ended", i.started_at + " / " + (i.ended_at.empty() ? "-" : i.ended_at));
  b += key_value_row("software", i.software_version + " (" + i.git_commit + ") on " + i.host);
  if (i.seed) b += key_value_row("seed", std::to_string(*i.seed));
  b += "<tr><th>derived from</th><td>" + lineage_html(page, run) + "</td></tr>\n";
  if (!i.notes.empty()) b += key_value_row("notes", i.notes);
  b += "</table>\n";
  if (!i.config_json.empty() && i.config_json != "{}")
    b += "<details><summary>Configuration</summary><pre class=\"pf-artifact\">" + escape_html(i.config_json) +
         "</pre></details>\n";
  add_artifact_list(page, run);
}

std::vector<std::string> ordered_metric_keys(const std::vector<db::MetricRecord>& metrics) {
  std::vector<std::string> keys;
  for (const auto& k : spec_metric_order())
    if (std::any_of(metrics.begin(), metrics.end(), [&](const auto& m) { return m.key == k; })) keys.push_back(k);
  for (const auto& m : metrics)
    if (std::find(keys.begin(), keys.end(), m.key) == keys.end()) keys.push_back(m.key);
  return keys;
}

std::vector<std::string> ordered_scenarios(const std::vector<db::MetricRecord>& metrics) {
  std::vector<std::string> scenarios;
  for (const auto& m : metrics)
    if (std::find(scenarios.begin(), scenarios.end(), m.scenario) == scenarios.end()) scenarios.push_back(m.scenario);
  return scenarios;
}

namespace {

// One table, a row per scenario and a column per key.
void metric_grid(Page& page, const RunData& run, const std::vector<std::string>& keys) {
  auto& b = page.body();
  b += "<table class=\"pf-metrics\"><tr><th class=\"pf-text\">scenario</th>";
  for (const auto& k : keys) b += "<th>" + escape_html(k) + "</th>";
  b += "</tr>\n";
  for (const auto& scenario : ordered_scenarios(run.metrics)) {
    std::string row;
    bool any = false;
    for (const auto& k : keys) {
      auto it = std::find_if(run.metrics.begin(), run.metrics.end(),
                             [&](const auto& m) { return m.scenario == scenario && m.key == k; });
      any = any || it != run.metrics.end();
      row += "<td>" + (it == run.metrics.end() ? std::string("-") : format_number(it->value)) + "</td>";
    }
    if (any)
      b += "<tr><td class=\"pf-text\">" + escape_html(scenario.empty() ? "(whole run)" : scenario) + "</td>" + row + "</tr>\n";
  }
  b += "</table>\n";
}

// What the model the tuning used predicted next to what the rig did (deployment runs store
// predicted_KEY and gap_KEY = achieved - predicted).
void gap_table(Page& page, const RunData& run, const std::vector<std::string>& tracking) {
  auto value = [&](const std::string& scenario, const std::string& key) -> std::optional<double> {
    for (const auto& m : run.metrics)
      if (m.scenario == scenario && m.key == key) return m.value;
    return std::nullopt;
  };
  std::string rows;
  for (const auto& scenario : ordered_scenarios(run.metrics))
    for (const auto& k : tracking) {
      const auto predicted = value(scenario, "predicted_" + k);
      const auto achieved = value(scenario, k);
      if (!predicted || !achieved) continue;
      rows += "<tr><td class=\"pf-text\">" + escape_html(scenario.empty() ? "(whole run)" : scenario) +
              "</td><td class=\"pf-text\">" + escape_html(k) + "</td><td>" + format_number(*predicted) + "</td><td>" +
              format_number(*achieved) + "</td><td>" + format_number(*achieved - *predicted) + "</td></tr>\n";
    }
  if (rows.empty()) return;
  page.body() += "<h3>Sim-to-real gap</h3>\n<p class=\"pf-meta\">The model the controller was tuned on, run on "
                 "the same scenario, against what the rig did.</p>\n<table><tr><th class=\"pf-text\">scenario</th>"
                 "<th class=\"pf-text\">metric</th><th>predicted</th><th>achieved</th><th>gap</th></tr>\n" +
                 rows + "</table>\n";
}

bool is_gap_key(const std::string& key) { return key.rfind("predicted_", 0) == 0 || key.rfind("gap_", 0) == 0; }

}  // namespace

namespace {
bool same_value(double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(a)); }

// Whether `key` repeats `earlier` in every run: the same scenarios, the same values.
bool repeats(const std::vector<const RunData*>& runs, const std::string& key, const std::string& earlier) {
  bool any = false;
  for (const auto* r : runs) {
    std::map<std::string, double> a, b;
    for (const auto& m : r->metrics) {
      if (m.key == key) a[m.scenario] = m.value;
      if (m.key == earlier) b[m.scenario] = m.value;
    }
    if (a.size() != b.size()) return false;
    for (const auto& [scenario, v] : a) {
      auto it = b.find(scenario);
      if (it == b.end() || !same_value(v, it->second)) return false;
      any = true;
    }
  }
  return any;
}
}  // namespace

std::string repeated_note(const std::map<std::string, std::string>& repeated) {
  if (repeated.empty()) return "";
  std::string pairs;
  bool pct = false;
  for (const auto& [key, earlier] : repeated) {
    pairs += (pairs.empty() ? "" : ", ") + escape_html(key) + " = " + escape_html(earlier);
    pct = pct || (key.size() >= 8 && key.compare(key.size() - 8, 8, "rmse_pct") == 0);
  }
  return "<p class=\"pf-meta\">Not shown, as each equals another metric on every row: " + pairs +
         (pct ? " (every reference here spans 100 N, so RMSE in % of the half range is the RMSE in N; docs/scenarios.md)" : "") +
         ".</p>\n";
}

std::map<std::string, std::string> repeated_keys(const std::vector<const RunData*>& runs, const std::vector<std::string>& keys) {
  std::map<std::string, std::string> out;
  for (std::size_t i = 0; i < keys.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (!out.count(keys[j]) && repeats(runs, keys[i], keys[j])) {
        out[keys[i]] = keys[j];
        break;
      }
  return out;
}

bool is_tracking_metric(const std::string& key) {
  const auto& spec = spec_metric_order();
  return std::find(spec.begin(), spec.end(), key) != spec.end();
}

void add_metrics_table(Page& page, const RunData& run) {
  page.body() += "<h3>Metrics</h3>\n";
  if (run.metrics.empty()) {
    page.missing(run_label(run), "No metrics stored for this run.");
    return;
  }
  std::vector<std::string> tracking, other;
  for (const auto& k : ordered_metric_keys(run.metrics)) {
    if (is_tracking_metric(k)) tracking.push_back(k);
    else if (!is_gap_key(k)) other.push_back(k);
  }
  const auto repeated = repeated_keys({&run}, tracking);
  std::erase_if(tracking, [&](const std::string& k) { return repeated.count(k) != 0; });
  if (!tracking.empty()) metric_grid(page, run, tracking);
  page.body() += repeated_note(repeated);
  gap_table(page, run, tracking);
  if (!other.empty()) {
    if (!tracking.empty()) page.body() += "<h3>Other metrics</h3>\n";
    metric_grid(page, run, other);
  }
}

void add_parameter_table(Page& page, const RunData& run, const std::map<std::string, ParameterExtra>* extras) {
  if (run.parameters.empty()) return;
  const bool with_start = extras && std::any_of(extras->begin(), extras->end(), [](const auto& e) { return e.second.start; });
  auto& b = page.body();
  b += "<h3>Parameters</h3>\n<table class=\"pf-params\"><tr><th class=\"pf-text\">name</th>";
  if (with_start) b += "<th>start</th>";
  b += "<th>value</th><th class=\"pf-text\">unit</th><th>std error</th><th>95 % interval</th><th>lower bound</th>"
       "<th>upper bound</th><th class=\"pf-text\">status</th></tr>\n";
  for (const auto& p : run.parameters) {
    const ParameterExtra* extra = nullptr;
    if (extras)
      if (auto it = extras->find(p.name); it != extras->end()) extra = &it->second;
    std::string interval = "-", status = p.fixed ? "fixed" : "estimated";
    if (extra && extra->ci95 && !p.fixed) {
      interval = "[" + format_number(extra->ci95->first) + ", " + format_number(extra->ci95->second) + "]";
    } else if (p.std_error && std::isfinite(*p.std_error)) {
      const double half = 1.96 * *p.std_error;  // normal approximation of the estimate
      interval = "[" + format_number(p.value - half) + ", " + format_number(p.value + half) + "]";
    }
    // A free estimate that ends on a bound is worth a look: the bound, not the data, set it.
    const double tolerance = 1e-9 * std::max(1.0, std::abs(p.value));
    const bool at_lower = p.lower && std::abs(p.value - *p.lower) <= tolerance;
    const bool at_upper = p.upper && std::abs(p.value - *p.upper) <= tolerance;
    const bool undetermined = extra && extra->undetermined;
    if (!p.fixed && (at_lower || at_upper)) status = at_lower ? "at lower bound" : "at upper bound";
    if (undetermined) status = "not determined by the data";
    const std::string cls = (!p.fixed && (at_lower || at_upper || undetermined)) ? " class=\"pf-bound\"" : "";
    b += "<tr><td class=\"pf-text\">" + escape_html(p.name) + "</td>";
    if (with_start) b += "<td>" + (extra && extra->start ? format_number(*extra->start, 6) : std::string("-")) + "</td>";
    b += "<td" + cls + ">" + format_number(p.value, 6) + "</td><td class=\"pf-text\">" + escape_html(p.unit) + "</td><td>" +
         (p.std_error ? format_number(*p.std_error, 3) : std::string("-")) + "</td><td>" + interval + "</td><td>" +
         (p.lower ? format_number(*p.lower) : std::string("-")) + "</td><td>" +
         (p.upper ? format_number(*p.upper) : std::string("-")) + "</td><td class=\"pf-text\">" + status +
         "</td></tr>\n";
  }
  b += "</table>\n";
}

const db::ArtifactRecord* find_artifact(const RunData& run, const std::string& name) {
  for (const auto& a : run.artifacts)
    if (a.name == name) return &a;
  return nullptr;
}

std::optional<nlohmann::json> json_artifact(Page& page, const RunData& run, const std::string& name) {
  const auto* a = find_artifact(run, name);
  if (!a) {
    page.missing(run_label(run), "No artifact \"" + name + "\" in this run.");
    return std::nullopt;
  }
  auto doc = nlohmann::json::parse(a->content, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) {
    page.missing(run_label(run), "Artifact \"" + name + "\" is not valid JSON.");
    return std::nullopt;
  }
  return doc;
}

}  // namespace pneuforce::reports
