// Tuning runs: best cost against evaluations, the membership functions and gain ranges of the
// controller before and after.
#include <algorithm>
#include <cmath>
#include <optional>
#include <set>

#include "fuzzy_systems.hpp"
#include "html.hpp"
#include "sections.hpp"

namespace pneuforce::reports {
namespace {

double number_field(const nlohmann::json& j, std::initializer_list<const char*> keys) {
  for (const char* k : keys) {
    auto it = j.find(k);
    if (it != j.end() && it->is_number()) return it->get<double>();
  }
  return NAN;
}

// Cost per evaluation from a history artifact: an array of numbers, an array of objects
// ({"cost": ..} or {"best_cost": ..}), or an object holding such an array under
// "evaluations" / "history", or parallel arrays "cost" and "best_cost".
void read_history(const nlohmann::json& doc, std::vector<double>& cost, std::vector<double>& best) {
  const nlohmann::json* list = &doc;
  if (doc.is_object()) {
    for (const char* k : {"evaluations", "history"})
      if (doc.contains(k) && doc[k].is_array()) list = &doc[k];
    if (list == &doc) {
      for (const char* k : {"cost", "costs"})
        if (doc.contains(k) && doc[k].is_array())
          for (const auto& v : doc[k]) cost.push_back(v.is_number() ? v.get<double>() : NAN);
      for (const char* k : {"best_cost", "best"})
        if (doc.contains(k) && doc[k].is_array())
          for (const auto& v : doc[k]) best.push_back(v.is_number() ? v.get<double>() : NAN);
    }
  }
  if (list->is_array()) {
    for (const auto& e : *list) {
      if (e.is_number()) cost.push_back(e.get<double>());
      else if (e.is_object()) {
        cost.push_back(number_field(e, {"cost", "value", "f"}));
        best.push_back(number_field(e, {"best_cost", "best"}));
      }
    }
  }
  // The best so far follows from the costs when the artifact does not give it.
  const bool have_best = !best.empty() && std::any_of(best.begin(), best.end(), [](double v) { return std::isfinite(v); });
  if (!have_best) {
    best.assign(cost.size(), NAN);
    double so_far = INFINITY;
    for (std::size_t k = 0; k < cost.size(); ++k) {
      if (std::isfinite(cost[k])) so_far = std::min(so_far, cost[k]);
      best[k] = std::isfinite(so_far) ? so_far : NAN;
    }
  }
  if (cost.empty()) cost.assign(best.size(), NAN);
  best.resize(cost.size(), NAN);
}

// "stages": [{stage, algorithm, evaluations, best_cost, time_s, result}] of the search.
void add_stages(Page& page, const nlohmann::json& doc) {
  if (!doc.is_object() || !doc.contains("stages") || !doc["stages"].is_array() || doc["stages"].empty()) return;
  auto field = [](const nlohmann::json& j, const char* key) -> std::string {
    if (!j.contains(key)) return "-";
    const auto& v = j[key];
    if (v.is_string()) return v.get<std::string>();
    if (v.is_number()) return format_number(v.get<double>(), 6);
    return v.dump();
  };
  auto& b = page.body();
  b += "<table><tr><th class=\"pf-text\">stage</th><th class=\"pf-text\">algorithm</th><th>evaluations</th>"
       "<th>best cost</th><th>time (s)</th><th class=\"pf-text\">result</th></tr>\n";
  for (const auto& st : doc["stages"])
    b += "<tr><td class=\"pf-text\">" + escape_html(field(st, "stage")) + "</td><td class=\"pf-text\">" +
         escape_html(field(st, "algorithm")) + "</td><td>" + escape_html(field(st, "evaluations")) + "</td><td>" +
         escape_html(field(st, "best_cost")) + "</td><td>" + escape_html(field(st, "time_s")) +
         "</td><td class=\"pf-text\">" + escape_html(field(st, "result")) + "</td></tr>\n";
  b += "</table>\n";
}

void add_history(Page& page, const RunData& run) {
  page.body() += "<h3>Best cost against evaluations</h3>\n";
  const char* name = find_artifact(run, "tuning-history.json") ? "tuning-history.json" : "history.json";
  auto doc = json_artifact(page, run, name);
  if (!doc) return;
  std::vector<double> cost, best;
  read_history(*doc, cost, best);
  if (cost.empty()) {
    page.missing(run_label(run), std::string("No evaluations in ") + name + ".");
    return;
  }
  std::vector<double> evaluation(cost.size());
  double lo = INFINITY, hi = -INFINITY;
  for (std::size_t k = 0; k < cost.size(); ++k) {
    evaluation[k] = static_cast<double>(k + 1);
    for (double v : {cost[k], best[k]})
      if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
  }
  ChartSpec c{"Cost per evaluation and best so far", "evaluation", "cost"};
  c.x = page.add_data(evaluation, 1, 10);
  // Penalised evaluations cost tens of times the best: a log axis keeps the best visible.
  c.log_y = lo > 0.0 && hi / lo > 10.0;
  c.series = {{"cost of the evaluation", page.add_data(cost), palette_color(8), false, true},
              {"best so far", page.add_data(best), palette_color(0)}};
  page.add_chart(c);
  page.body() += "<p class=\"pf-meta\">" + std::to_string(cost.size()) + " evaluations; best cost " +
                 format_number(best.back(), 6) + ".</p>\n";
  add_stages(page, *doc);
}

const db::ArtifactRecord* start_controller(const RunData& run) {
  for (const auto& a : run.artifacts) {
    const bool toml = a.name.size() > 5 && a.name.compare(a.name.size() - 5, 5, ".toml") == 0;
    if (toml && a.name != "controller.toml" &&
        (a.name.find("start") != std::string::npos || a.name.find("initial") != std::string::npos ||
         a.name.find("before") != std::string::npos))
      return &a;
  }
  return nullptr;
}

void add_partition_chart(Page& page, const std::string& title, const std::string& axis,
                         const FuzzySystemView* before, const FuzzySystemView* after, bool input) {
  auto b1 = [&](const FuzzySystemView& s) { return input ? s.in_b1 : s.out_b1; };
  auto b2 = [&](const FuzzySystemView& s) { return input ? s.in_b2 : s.out_b2; };
  // The triangles are piecewise linear with corners at the breakpoints, so the union of both
  // partitions' corners draws them exactly.
  std::set<double> corners = {0.0, 1.0};
  for (const auto* s : {before, after})
    if (s) corners.insert({b1(*s), b2(*s)});
  std::vector<double> z(corners.begin(), corners.end());
  ChartSpec c{title, axis, "membership"};
  c.x = page.add_data(z, 1, 8);
  c.height_px = 200;
  c.live_legend = false;
  static const char* set_names[] = {"Zero", "Small", "Medium", "Large"};
  for (const auto* s : {before, after}) {
    if (!s) continue;
    std::vector<std::vector<double>> mu(4, std::vector<double>(z.size()));
    for (std::size_t k = 0; k < z.size(); ++k) {
      const auto m = memberships(b1(*s), b2(*s), z[k]);
      for (int j = 0; j < 4; ++j) mu[j][k] = m[j];
    }
    const bool is_before = s == before && before != after;
    for (int j = 0; j < 4; ++j)
      c.series.push_back({std::string(set_names[j]) + (is_before ? " (before)" : " (after)"), page.add_data(mu[j], 1, 8),
                          palette_color(j), is_before});
  }
  page.add_chart(c);
}

std::string changed_cell(double before, double after, bool have_before) {
  if (!have_before) return "<td>" + format_number(after) + "</td>";
  const bool changed = std::abs(after - before) > 1e-12 * std::max(1.0, std::abs(before));
  return std::string(changed ? "<td class=\"pf-best\">" : "<td>") + format_number(before) + " &rarr; " +
         format_number(after) + "</td>";
}

void add_gain_table(Page& page, const std::vector<FuzzySystemView>& before, const std::vector<FuzzySystemView>& after) {
  auto& b = page.body();
  b += "<h3>Gain ranges and partitions</h3>\n<table><tr><th class=\"pf-text\">system</th><th>gain_min</th>"
       "<th>gain_max</th><th>input_scale</th><th>in_b1</th><th>in_b2</th><th>out_b1</th><th>out_b2</th></tr>\n";
  for (const auto& a : after) {
    auto it = std::find_if(before.begin(), before.end(), [&](const auto& s) { return s.name == a.name; });
    const bool have = it != before.end();
    const FuzzySystemView& s = have ? *it : a;
    b += "<tr><td class=\"pf-text\">" + escape_html(a.name) + "</td>" + changed_cell(s.gain_min, a.gain_min, have) +
         changed_cell(s.gain_max, a.gain_max, have) + changed_cell(s.input_scale, a.input_scale, have) +
         changed_cell(s.in_b1, a.in_b1, have) + changed_cell(s.in_b2, a.in_b2, have) +
         changed_cell(s.out_b1, a.out_b1, have) + changed_cell(s.out_b2, a.out_b2, have) + "</tr>\n";
  }
  b += "</table>\n<p class=\"pf-meta\">before &rarr; after; a changed value is marked.</p>\n";
}

std::vector<FuzzySystemView> systems_of(Page& page, const RunData& run, const db::ArtifactRecord& a) {
  std::string error;
  auto systems = fuzzy_systems_from_toml(a.content, &error);
  // The controller TOML nests the systems under [smfc.*]; the prefix says nothing here.
  for (auto& sys : systems)
    if (sys.name.rfind("smfc.", 0) == 0) sys.name.erase(0, 5);
  if (!error.empty()) page.missing(run_label(run), "Artifact \"" + a.name + "\" is not valid TOML: " + error);
  return systems;
}

void add_controllers(Page& page, const RunData& run) {
  page.body() += "<h3>Membership functions before and after</h3>\n";
  const auto* after_artifact = find_artifact(run, "controller.toml");
  if (!after_artifact) {
    page.missing(run_label(run), "No artifact \"controller.toml\" (the tuned controller) in this run.");
    return;
  }
  const auto* before_artifact = start_controller(run);
  if (!before_artifact) page.missing(run_label(run), "No start controller TOML in this run: only the tuned one is drawn.");
  const auto after = systems_of(page, run, *after_artifact);
  const auto before = before_artifact ? systems_of(page, run, *before_artifact) : std::vector<FuzzySystemView>{};
  if (after.empty()) {
    page.missing(run_label(run), "The tuned controller has no fuzzy systems (a fixed-gain controller).");
    return;
  }
  page.body() += "<p class=\"pf-meta\">Dashed: before tuning; solid: after. Inputs are normalized, "
                 "z = min(|input|/input_scale, 1); outputs y map to gain_min + y*(gain_max - gain_min).</p>\n"
                 "<div class=\"pf-grid\">\n";
  for (const auto& a : after) {
    auto it = std::find_if(before.begin(), before.end(), [&](const auto& s) { return s.name == a.name; });
    const FuzzySystemView* b = it != before.end() ? &*it : nullptr;
    add_partition_chart(page, a.name + ": input sets", "z (normalized input)", b, &a, true);
    add_partition_chart(page, a.name + ": output sets", "y (normalized gain)", b, &a, false);
  }
  page.body() += "</div>\n";
  add_gain_table(page, before, after);
}

// The tuning stores the tuned controller's metrics under each scenario and the start
// controller's under "start:<scenario>".
void add_tuned_against_start(Page& page, const RunData& run) {
  std::vector<std::string> scenarios;
  for (const auto& s : ordered_scenarios(run.metrics))
    if (s.rfind("start:", 0) != 0 && !s.empty()) scenarios.push_back(s);
  auto value = [&](const std::string& scenario, const std::string& key) -> std::optional<double> {
    for (const auto& m : run.metrics)
      if (m.scenario == scenario && m.key == key) return m.value;
    return std::nullopt;
  };
  std::vector<std::string> keys;
  for (const auto& k : ordered_metric_keys(run.metrics))
    if (is_tracking_metric(k) || k == "cost") keys.push_back(k);
  const auto repeated = repeated_keys({&run}, keys);
  std::erase_if(keys, [&](const std::string& k) { return repeated.count(k) != 0; });
  std::string rows;
  for (const auto& s : scenarios) {
    std::string row;
    bool any = false;
    for (const auto& k : keys) {
      const auto tuned = value(s, k), start = value("start:" + s, k);
      if (!tuned || !start) {
        row += "<td>-</td>";
        continue;
      }
      any = true;
      const bool better = *tuned < *start, worse = *tuned > *start;
      row += std::string(better ? "<td class=\"pf-best\">" : worse ? "<td class=\"pf-worst\">" : "<td>") +
             format_number(*start) + " &rarr; " + format_number(*tuned) + "</td>";
    }
    if (any) rows += "<tr><td class=\"pf-text\">" + escape_html(s) + "</td>" + row + "</tr>\n";
  }
  if (rows.empty()) return;
  auto& b = page.body();
  b += "<h3>Start against tuned controller</h3>\n<p class=\"pf-meta\">On the tuning's plant: start &rarr; tuned; "
       "green where the tuned one is lower.</p>\n<table><tr><th class=\"pf-text\">scenario</th>";
  for (const auto& k : keys) b += "<th>" + escape_html(k) + "</th>";
  b += "</tr>\n" + rows + "</table>\n" + repeated_note(repeated);
}

}  // namespace

void add_deployed_controller(Page& page, const RunData& run) {
  const auto* artifact = find_artifact(run, "controller.toml");
  if (!artifact) return;
  std::string error;
  auto systems = fuzzy_systems_from_toml(artifact->content, &error);
  if (systems.empty()) return;  // PI, SMC: their few gains are in the artifact itself
  for (auto& sys : systems)
    if (sys.name.rfind("smfc.", 0) == 0) sys.name.erase(0, 5);
  page.body() += "<h3>Controller: fuzzy gain tuners</h3>\n";
  auto& b = page.body();
  b += "<table><tr><th class=\"pf-text\">system</th><th>gain_min</th><th>gain_max</th><th>input_scale</th>"
       "<th>in_b1</th><th>in_b2</th><th>out_b1</th><th>out_b2</th></tr>\n";
  for (const auto& a : systems)
    b += "<tr><td class=\"pf-text\">" + escape_html(a.name) + "</td><td>" + format_number(a.gain_min) + "</td><td>" +
         format_number(a.gain_max) + "</td><td>" + format_number(a.input_scale) + "</td><td>" + format_number(a.in_b1) +
         "</td><td>" + format_number(a.in_b2) + "</td><td>" + format_number(a.out_b1) + "</td><td>" +
         format_number(a.out_b2) + "</td></tr>\n";
  b += "</table>\n";
}

void add_tuning(Page& page, const RunData& run) {
  add_history(page, run);
  add_tuned_against_start(page, run);
  add_controllers(page, run);
  add_parameter_table(page, run);
}

}  // namespace pneuforce::reports
