// Several runs side by side: a column per run (or per controller over its per-scenario runs), a
// row per scenario and metric, the best of each row marked, bars per metric grouped by scenario.
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "html.hpp"
#include "sections.hpp"

namespace pneuforce::reports {
namespace {

// (scenario, key) -> column -> value.
using MetricTable = std::map<std::pair<std::string, std::string>, std::map<std::size_t, double>>;

// One column of the comparison: a run, or the runs of one controller on different scenarios
// (a deployment stores one run per scenario, so "PI on the six cases" is six runs).
struct Column {
  std::string label, ids;
  std::string group;  // runs with the same group and no common scenario share a column
  std::vector<std::string> scenarios;
};

// The run's name without the scenario names it holds metrics for, plus its kind and parents:
// "deploy pi cycloid on sim" and "deploy pi sine-low on sim" are the same controller.
std::string group_of(const RunData& run, std::string* stripped_name) {
  const auto scenarios = ordered_scenarios(run.metrics);
  std::string name, token;
  std::istringstream words(run.info.name);
  while (words >> token)
    if (std::find(scenarios.begin(), scenarios.end(), token) == scenarios.end()) name += (name.empty() ? "" : " ") + token;
  *stripped_name = name;
  std::string group = std::string(db::to_string(run.info.kind)) + "|" + name;
  for (const auto& p : run.parents) group += "|" + p.parent_id;
  return group;
}

std::vector<Column> columns_of(const std::vector<RunData>& runs, std::vector<std::size_t>* column_of_run) {
  std::vector<Column> columns;
  for (const auto& run : runs) {
    std::string stripped;
    const std::string group = group_of(run, &stripped);
    const auto scenarios = ordered_scenarios(run.metrics);
    auto fits = [&](const Column& c) {
      if (c.group != group || stripped.empty()) return false;
      for (const auto& s : scenarios)
        if (std::find(c.scenarios.begin(), c.scenarios.end(), s) != c.scenarios.end()) return false;
      return true;
    };
    auto it = std::find_if(columns.begin(), columns.end(), fits);
    if (it == columns.end()) {
      columns.push_back({run_label(run), run.info.id, group, scenarios});
      column_of_run->push_back(columns.size() - 1);
      continue;
    }
    // The parents tell a tuned controller from the default one of the same kind.
    std::string parents;
    for (const auto& p : run.parents) parents += (parents.empty() ? "" : ", ") + p.parent_id;
    it->label = stripped + (parents.empty() ? "" : " (from " + parents + ")");
    it->ids += " " + run.info.id;
    it->scenarios.insert(it->scenarios.end(), scenarios.begin(), scenarios.end());
    column_of_run->push_back(static_cast<std::size_t>(it - columns.begin()));
  }
  return columns;
}

// Fit percentages are better high; every metric of scenarios.md is an error or a cost.
bool higher_is_better(const std::string& key) { return key.rfind("fit", 0) == 0 || key.find("_fit") != std::string::npos; }

// "predicted_rmse_n" -> "rmse_n": the tracking metric a derived key is about.
std::string strip_prefix(const std::string& key) {
  for (const char* prefix : {"predicted_", "gap_"})
    if (key.rfind(prefix, 0) == 0) return key.substr(std::char_traits<char>::length(prefix));
  return key;
}

std::vector<std::string> all_scenarios(const std::vector<RunData>& runs) {
  std::vector<db::MetricRecord> all;
  for (const auto& r : runs) all.insert(all.end(), r.metrics.begin(), r.metrics.end());
  return ordered_scenarios(all);
}

std::vector<std::string> all_keys(const std::vector<RunData>& runs) {
  std::vector<db::MetricRecord> all;
  for (const auto& r : runs) all.insert(all.end(), r.metrics.begin(), r.metrics.end());
  return ordered_metric_keys(all);
}

std::string difference(double value, double first) {
  if (!std::isfinite(value) || !std::isfinite(first) || first == 0.0) return "";
  const double pct = 100.0 * (value - first) / std::abs(first);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.1f%%", pct);
  return "<span class=\"pf-diff\">" + std::string(buf) + "</span>";
}

// Which runs make up each merged column.
void add_column_legend(Page& page, const std::vector<Column>& columns) {
  auto& b = page.body();
  b += "<p class=\"pf-meta\">Runs of the same controller on different scenarios share a column:</p>\n<table>"
       "<tr><th class=\"pf-text\">column</th><th class=\"pf-text\">runs</th></tr>\n";
  for (const auto& c : columns)
    b += "<tr><td class=\"pf-text\">" + escape_html(c.label) + "</td><td class=\"pf-text\">" + escape_html(c.ids) +
         "</td></tr>\n";
  b += "</table>\n";
}

// The columns that hold a value for any of `keys`: a column that would be "-" throughout (an
// identification in a table of tracking errors) carries nothing and is left out.
std::vector<std::size_t> columns_with(const MetricTable& table, std::size_t count, const std::vector<std::string>& keys) {
  std::vector<bool> used(count, false);
  for (const auto& [row, values] : table)
    if (std::find(keys.begin(), keys.end(), row.second) != keys.end())
      for (const auto& [column, v] : values) used[column] = true;
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < count; ++i)
    if (used[i]) out.push_back(i);
  return out;
}

void add_table(Page& page, const std::vector<Column>& columns, const MetricTable& table,
               const std::vector<std::string>& scenarios, const std::vector<std::string>& keys) {
  auto& b = page.body();
  const bool key_column = keys.size() > 1;
  const auto shown = columns_with(table, columns.size(), keys);
  if (shown.empty()) return;
  b += "<table class=\"pf-compare\"><tr><th class=\"pf-text\">scenario</th>";
  if (key_column) b += "<th class=\"pf-text\">metric</th>";
  for (std::size_t column : shown) {
    const auto& c = columns[column];
    b += "<th>" + escape_html(c.label);
    if (c.scenarios.size() > 1 && c.ids.find(' ') != std::string::npos)
      b += "<br><span class=\"pf-diff\">" + std::to_string(std::count(c.ids.begin(), c.ids.end(), ' ') + 1) + " runs</span>";
    b += "</th>";
  }
  b += "</tr>\n";
  for (const auto& s : scenarios) {
    for (const auto& k : keys) {
      auto row = table.find({s, k});
      if (row == table.end()) continue;
      const auto& values = row->second;
      double best = higher_is_better(k) ? -INFINITY : INFINITY, worst = -best;
      for (const auto& [run, v] : values) {
        if (!std::isfinite(v)) continue;
        best = higher_is_better(k) ? std::max(best, v) : std::min(best, v);
        worst = higher_is_better(k) ? std::min(worst, v) : std::max(worst, v);
      }
      const bool differ = std::isfinite(best) && best != worst && values.size() > 1;
      auto first = values.find(shown.front());
      b += "<tr><td class=\"pf-text\">" + escape_html(s.empty() ? "(whole run)" : s) + "</td>";
      if (key_column) b += "<td class=\"pf-text\">" + escape_html(k) + "</td>";
      for (std::size_t i : shown) {
        auto v = values.find(i);
        if (v == values.end()) {
          b += "<td>-</td>";
          continue;
        }
        const char* cls = differ && v->second == best ? " class=\"pf-best\"" : differ && v->second == worst ? " class=\"pf-worst\"" : "";
        b += std::string("<td") + cls + ">" + format_number(v->second) +
             (i != shown.front() && first != values.end() ? difference(v->second, first->second) : "") + "</td>";
      }
      b += "</tr>\n";
    }
  }
  b += "</table>\n";
}

void add_bar_chart(Page& page, const std::vector<Column>& columns, const MetricTable& table,
                   const std::vector<std::string>& scenarios, const std::string& key) {
  std::vector<std::string> groups;
  // A tuning's start-controller metrics ("start:<scenario>") stay in the tables only.
  for (const auto& s : scenarios)
    if (table.count({s, key}) && s.rfind("start:", 0) != 0) groups.push_back(s);
  if (groups.empty()) return;
  const auto shown = columns_with(table, columns.size(), {key});
  // One slot per (scenario, run) and a gap slot between scenarios: bars of one scenario stand
  // together, each run keeps its colour across the scenarios.
  const std::size_t per_group = shown.size() + 1;
  const std::size_t slots = groups.size() * per_group - 1;
  std::vector<double> x(slots);
  for (std::size_t k = 0; k < slots; ++k) x[k] = static_cast<double>(k);
  ChartSpec c{key + " per scenario", "scenario", key};
  c.bars = true;
  c.x = page.add_data(x, 1, 10);
  c.height_px = 220;
  for (std::size_t g = 0; g < groups.size(); ++g)
    c.x_ticks.push_back({static_cast<double>(g * per_group) + (static_cast<double>(shown.size()) - 1.0) / 2.0,
                         groups[g].empty() ? "(whole run)" : groups[g]});
  for (std::size_t slot = 0; slot < shown.size(); ++slot) {
    const std::size_t r = shown[slot];
    std::vector<double> y(slots, NAN);
    for (std::size_t g = 0; g < groups.size(); ++g) {
      const auto& values = table.at({groups[g], key});
      auto v = values.find(r);
      if (v != values.end()) y[g * per_group + slot] = v->second;
    }
    c.series.push_back({columns[r].label, page.add_data(y), palette_color(r)});
  }
  page.add_chart(c);
}

}  // namespace

void add_comparison(Page& page, const std::vector<RunData>& runs) {
  page.body() += "<section class=\"pf-run pf-comparison\">\n<h2>Comparison of " + std::to_string(runs.size()) + " runs</h2>\n";
  std::vector<std::size_t> column_of_run;
  const auto columns = columns_of(runs, &column_of_run);
  MetricTable table;
  for (std::size_t i = 0; i < runs.size(); ++i)
    for (const auto& m : runs[i].metrics) table[{m.scenario, m.key}][column_of_run[i]] = m.value;
  if (table.empty()) {
    page.missing("comparison", "None of these runs has metrics to compare.");
    page.body() += "</section>\n";
    return;
  }
  if (columns.size() < runs.size()) add_column_legend(page, columns);
  const auto scenarios = all_scenarios(runs);
  // A block per tracking metric (and fit percentage): its table and its bars per scenario;
  // timing and the like go into one table after them.
  std::vector<std::string> charted, other, tracking_family;
  for (const auto& k : all_keys(runs)) {
    (is_tracking_metric(k) || higher_is_better(k) ? charted : other).push_back(k);
    if (is_tracking_metric(strip_prefix(k))) tracking_family.push_back(k);
  }
  // Each metric once: a tracking metric that repeats another everywhere gets a note instead.
  std::vector<const RunData*> all;
  for (const auto& r : runs) all.push_back(&r);
  const auto repeated = repeated_keys(all, tracking_family);
  for (auto* list : {&charted, &other}) std::erase_if(*list, [&](const std::string& k) { return repeated.count(k) != 0; });
  auto& b = page.body();
  b += repeated_note(repeated);
  b += "<p class=\"pf-meta\">Best of each row in green, worst in orange; the percentage is the difference to the "
       "first column of each table. A run with none of a table's metrics has no column there.</p>\n";
  // Two blocks a row while the tables are narrow enough.
  b += columns.size() <= 3 ? "<div class=\"pf-grid\">\n" : "<div>\n";
  for (const auto& k : charted) {
    b += "<div class=\"pf-block\"><h3>" + escape_html(k) + "</h3>\n";
    add_table(page, columns, table, scenarios, {k});
    add_bar_chart(page, columns, table, scenarios, k);
    b += "</div>\n";
  }
  b += "</div>\n";
  if (!other.empty()) {
    b += "<h3>Other metrics</h3>\n";
    add_table(page, columns, table, scenarios, other);
  }
  b += "</section>\n";
}

}  // namespace pneuforce::reports
