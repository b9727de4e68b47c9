// Several runs side by side: every (scenario, metric) a row, every run a column, the best value
// of each row marked; then a bar chart per metric with the scenarios as groups.
#include <algorithm>
#include <cmath>
#include <map>

#include "html.hpp"
#include "sections.hpp"

namespace pneuforce::reports {
namespace {

using MetricTable = std::map<std::pair<std::string, std::string>, std::map<std::size_t, double>>;

// Fit percentages are better high; every metric of scenarios.md is an error or a cost.
bool higher_is_better(const std::string& key) { return key.rfind("fit", 0) == 0 || key.find("_fit") != std::string::npos; }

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

void add_table(Page& page, const std::vector<RunData>& runs, const MetricTable& table,
               const std::vector<std::string>& scenarios, const std::vector<std::string>& keys) {
  auto& b = page.body();
  b += "<table class=\"pf-compare\"><tr><th class=\"pf-text\">scenario</th><th class=\"pf-text\">metric</th>";
  for (const auto& r : runs) b += "<th>" + escape_html(run_label(r)) + "</th>";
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
      auto first = values.find(0);
      b += "<tr><td class=\"pf-text\">" + escape_html(s.empty() ? "(whole run)" : s) + "</td><td class=\"pf-text\">" +
           escape_html(k) + "</td>";
      for (std::size_t i = 0; i < runs.size(); ++i) {
        auto v = values.find(i);
        if (v == values.end()) {
          b += "<td>-</td>";
          continue;
        }
        const char* cls = differ && v->second == best ? " class=\"pf-best\"" : differ && v->second == worst ? " class=\"pf-worst\"" : "";
        b += std::string("<td") + cls + ">" + format_number(v->second) +
             (i > 0 && first != values.end() ? difference(v->second, first->second) : "") + "</td>";
      }
      b += "</tr>\n";
    }
  }
  b += "</table>\n<p class=\"pf-meta\">Best of each row in green, worst in orange; the percentage is the "
       "difference to the first run (" + escape_html(run_label(runs.front())) + ").</p>\n";
}

void add_bar_chart(Page& page, const std::vector<RunData>& runs, const MetricTable& table,
                   const std::vector<std::string>& scenarios, const std::string& key) {
  std::vector<std::string> groups;
  for (const auto& s : scenarios)
    if (table.count({s, key})) groups.push_back(s);
  if (groups.empty()) return;
  // One slot per (scenario, run) and a gap slot between scenarios: bars of one scenario stand
  // together, each run keeps its colour across the scenarios.
  const std::size_t per_group = runs.size() + 1;
  const std::size_t slots = groups.size() * per_group - 1;
  std::vector<double> x(slots);
  for (std::size_t k = 0; k < slots; ++k) x[k] = static_cast<double>(k);
  ChartSpec c{key + " per scenario", "scenario", key};
  c.bars = true;
  c.x = page.add_data(x, 1, 10);
  c.height_px = 220;
  for (std::size_t g = 0; g < groups.size(); ++g)
    c.x_ticks.push_back({static_cast<double>(g * per_group) + (static_cast<double>(runs.size()) - 1.0) / 2.0,
                         groups[g].empty() ? "(whole run)" : groups[g]});
  for (std::size_t r = 0; r < runs.size(); ++r) {
    std::vector<double> y(slots, NAN);
    for (std::size_t g = 0; g < groups.size(); ++g) {
      const auto& values = table.at({groups[g], key});
      auto v = values.find(r);
      if (v != values.end()) y[g * per_group + r] = v->second;
    }
    c.series.push_back({run_label(runs[r]), page.add_data(y), palette_color(r)});
  }
  page.add_chart(c);
}

}  // namespace

void add_comparison(Page& page, const std::vector<RunData>& runs) {
  page.body() += "<section class=\"pf-run pf-comparison\">\n<h2>Comparison of " + std::to_string(runs.size()) + " runs</h2>\n";
  MetricTable table;
  for (std::size_t i = 0; i < runs.size(); ++i)
    for (const auto& m : runs[i].metrics) table[{m.scenario, m.key}][i] = m.value;
  if (table.empty()) {
    page.missing("comparison", "None of these runs has metrics to compare.");
    page.body() += "</section>\n";
    return;
  }
  const auto scenarios = all_scenarios(runs);
  const auto keys = all_keys(runs);
  add_table(page, runs, table, scenarios, keys);
  page.body() += "<h3>Per scenario</h3>\n<div class=\"pf-grid\">\n";
  for (const auto& k : keys) add_bar_chart(page, runs, table, scenarios, k);
  page.body() += "</div>\n</section>\n";
}

}  // namespace pneuforce::reports
