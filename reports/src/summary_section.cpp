// The first screen of a report on several runs: the chain from experiments to deployments, the
// headline table per controller (reference cases and held-out cases, the best marked, what
// tuning bought over its start), one sentence of verdict, and the seed paper's figures for the
// best controller against the hand-set default.
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "html.hpp"
#include "sections.hpp"
#include "summary.hpp"

namespace pneuforce::reports {
namespace {

std::string run_link(const Page& page, const std::string& id) {
  const std::string e = escape_html(id);
  return page.has_run(id) ? "<a href=\"#run-" + e + "\">" + e + "</a>" : e;
}

std::string percent(double value, int digits = 1) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.*f %%", digits, value);
  return buf;
}

// ---- the chain ------------------------------------------------------------------------------

std::string experiments_box(const Page& page, const RunData* ident) {
  std::string b = "<div class=\"pf-step\"><h4>Experiments</h4>";
  if (!ident) return b + "<p class=\"pf-meta\">No identification run in this report.</p></div>";
  std::map<std::string, std::vector<std::string>> by_role;
  for (const auto& p : ident->parents) by_role[p.role.empty() ? "input" : p.role].push_back(p.parent_id);
  if (by_role.empty()) return b + "<p class=\"pf-meta\">The identification names no logs.</p></div>";
  for (const auto& [role, ids] : by_role) {
    b += "<p>" + std::to_string(ids.size()) + " " + escape_html(role) + ": ";
    for (std::size_t i = 0; i < ids.size(); ++i) b += (i ? ", " : "") + run_link(page, ids[i]);
    b += "</p>";
  }
  return b + "</div>";
}

// fit % of one channel over the logs of one role ("validation:ID" scenarios).
std::optional<std::pair<double, double>> fit_range(const RunData& ident, const std::string& role, const std::string& channel) {
  std::optional<std::pair<double, double>> range;
  for (const auto& m : ident.metrics) {
    if (m.key != "fit_" + channel + "_percent" || m.scenario.rfind(role + ":", 0) != 0 || !std::isfinite(m.value)) continue;
    if (!range) range = std::make_pair(m.value, m.value);
    range->first = std::min(range->first, m.value);
    range->second = std::max(range->second, m.value);
  }
  return range;
}

std::string fit_text(const std::optional<std::pair<double, double>>& r) {
  if (!r) return "-";
  if (r->second - r->first < 0.05) return format_number(r->first, 3) + " %";
  return format_number(r->first, 3) + "-" + format_number(r->second, 3) + " %";
}

// The identification's own 95 % intervals from identification.json, when it has them.
std::map<std::string, std::pair<double, double>> intervals_of(const RunData& ident) {
  std::map<std::string, std::pair<double, double>> out;
  const auto* a = find_artifact(ident, "identification.json");
  if (!a) return out;
  const auto doc = nlohmann::json::parse(a->content, nullptr, false);
  if (!doc.is_object() || !doc.contains("parameters") || !doc["parameters"].is_array()) return out;
  for (const auto& p : doc["parameters"]) {
    if (!p.is_object() || !p.contains("name") || !p["name"].is_string() || !p.contains("ci95")) continue;
    const auto& ci = p["ci95"];
    if (ci.is_array() && ci.size() == 2 && ci[0].is_number() && ci[1].is_number())
      out[p["name"].get<std::string>()] = {ci[0].get<double>(), ci[1].get<double>()};
  }
  return out;
}

std::string plant_box(const Page& page, const RunData* ident) {
  std::string b = "<div class=\"pf-step\"><h4>Identified plant</h4>";
  if (!ident) return b + "<p class=\"pf-meta\">No identification run in this report.</p></div>";
  b += "<p>run " + run_link(page, ident->info.id) + ", " + escape_html(db::to_string(ident->info.status)) + "</p>";
  b += "<table class=\"pf-small\"><tr><th class=\"pf-text\">fit %</th><th>estimation</th><th>validation</th></tr>";
  bool any_fit = false;
  for (const char* ch : {"f", "p1", "p2", "x"}) {
    const auto est = fit_range(*ident, "estimation", ch), val = fit_range(*ident, "validation", ch);
    if (!est && !val) continue;
    any_fit = true;
    b += "<tr><td class=\"pf-text\">" + std::string(ch) + "</td><td>" + fit_text(est) + "</td><td>" + fit_text(val) + "</td></tr>";
  }
  b += "</table>";
  if (!any_fit) b += "<p class=\"pf-meta\">No fit % stored.</p>";
  const auto ci = intervals_of(*ident);
  std::string rows;
  std::size_t free = 0;
  for (const auto& p : ident->parameters) {
    if (p.fixed) continue;
    ++free;
    std::string interval = "-";
    if (auto it = ci.find(p.name); it != ci.end())
      interval = "[" + format_number(it->second.first) + ", " + format_number(it->second.second) + "]";
    else if (p.std_error && std::isfinite(*p.std_error))
      interval = "&plusmn; " + format_number(1.96 * *p.std_error, 2);
    rows += "<tr><td class=\"pf-text\">" + escape_html(p.name) + "</td><td>" + format_number(p.value) + "</td><td>" +
            interval + "</td></tr>";
  }
  if (free > 0)
    b += "<details><summary>" + std::to_string(free) + " parameters estimated, with 95 % intervals</summary>"
         "<table class=\"pf-small\"><tr><th class=\"pf-text\">parameter</th><th>value</th><th>95 %</th></tr>" + rows +
         "</table></details>";
  return b + "</div>";
}

// A tuning that also scored held-out cases on its model stores them under their own scenario
// names (start controller under "start:<name>"): IAE summed over those, start -> tuned.
std::string held_out_on_model(const RunData& tuning) {
  double tuned = 0.0, start = 0.0;
  std::size_t cases = 0;
  for (const auto& m : tuning.metrics) {
    if (m.key != "iae_ns" || m.scenario.empty() || m.scenario.rfind("start:", 0) == 0 || is_reference_case(m.scenario)) continue;
    const auto s = metric_of(tuning, "start:" + m.scenario, "iae_ns");
    if (!s) continue;
    tuned += m.value, start += *s, ++cases;
  }
  if (cases == 0 || !(start > 0.0)) return "";
  return "<p class=\"pf-meta\">held out on the model (" + std::to_string(cases) + (cases == 1 ? " case" : " cases") + "): IAE " + format_number(start) +
         " &rarr; " + format_number(tuned) + " N s (" + percent(100.0 * (tuned - start) / start) + ")</p>";
}

std::string tunings_box(const Page& page, const std::vector<const RunData*>& tunings) {
  std::string b = "<div class=\"pf-step\"><h4>Tuned controllers</h4>";
  if (tunings.empty()) return b + "<p class=\"pf-meta\">No tuning run in this report.</p></div>";
  for (const auto* t : tunings) {
    b += "<p>" + escape_html(t->info.name) + " (" + run_link(page, t->info.id) + ")";
    const auto start = metric_of(*t, "", "start_cost"), best = metric_of(*t, "", "cost");
    if (start && best && *start != 0.0)
      b += ": cost " + format_number(*start) + " &rarr; " + format_number(*best) + " (" + percent(100.0 * (*best - *start) / *start) + ")";
    b += "</p>" + held_out_on_model(*t);
  }
  b += "<p class=\"pf-meta\">cost on the identified model, start &rarr; tuned</p>";
  return b + "</div>";
}

std::string deployments_box(const std::vector<ControllerGroup>& groups) {
  std::string b = "<div class=\"pf-step\"><h4>Deployments</h4>";
  if (groups.empty()) return b + "<p class=\"pf-meta\">No deployment run in this report.</p></div>";
  std::size_t runs = 0, reference = 0, held_out = 0;
  for (const auto& g : groups) {
    runs += g.runs.size();
    for (const auto& [scenario, run] : g.runs) (is_reference_case(scenario) ? reference : held_out) += 1;
  }
  b += "<p>" + std::to_string(runs) + " runs of " + std::to_string(groups.size()) + " controllers</p><p>" +
       std::to_string(reference) + " on the reference cases, " + std::to_string(held_out) + " held out</p>";
  return b + "</div>";
}

// ---- the headline table ---------------------------------------------------------------------

std::string cell(const std::optional<Aggregate>& a, bool best, std::size_t expected) {
  if (!a) return "<td>-</td>";
  std::string text = format_number(a->value);
  if (a->cases < expected) text += "<span class=\"pf-diff\">" + std::to_string(a->cases) + " of " + std::to_string(expected) + "</span>";
  return std::string("<td") + (best ? " class=\"pf-best\"" : "") + ">" + text + "</td>";
}

void add_headline(Page& page, const Headline& h) {
  auto& b = page.body();
  const bool held = h.held_out_cases > 0;
  b += "<table class=\"pf-headline\"><tr><th class=\"pf-text\" rowspan=\"2\">controller</th>"
       "<th colspan=\"2\">reference cases (" + std::to_string(h.reference_cases) + ", tuned on)</th>";
  if (held) b += "<th colspan=\"2\">held-out cases (" + std::to_string(h.held_out_cases) + ")</th>";
  b += "<th class=\"pf-text\" rowspan=\"2\">what tuning bought (IAE)</th></tr>\n<tr><th>IAE sum (N s)</th><th>RMSE mean (N)</th>";
  if (held) b += "<th>IAE sum (N s)</th><th>RMSE mean (N)</th>";
  b += "</tr>\n";
  for (std::size_t i = 0; i < h.rows.size(); ++i) {
    const auto& r = h.rows[i];
    b += "<tr><td class=\"pf-text\">" + escape_html(r.group->label) + "</td>";
    b += cell(r.reference_iae, i == h.best_reference_iae, h.reference_cases);
    b += cell(r.reference_rmse, i == h.best_reference_rmse, h.reference_cases);
    if (held) {
      b += cell(r.held_out_iae, i == h.best_held_out_iae, h.held_out_cases);
      b += cell(r.held_out_rmse, i == h.best_held_out_rmse, h.held_out_cases);
    }
    b += "<td class=\"pf-text\">" + r.improvement_html + "</td></tr>\n";
  }
  b += "</table>\n";
  b += "<p class=\"pf-meta\">IAE summed and RMSE averaged over the cases each controller ran (docs/scenarios.md); "
       "best of each column in green. Reference cases: cycloid, sine-low, sine-high at 0 and 3 kg; held out: any other "
       "scenario.";
  if (!held) b += " No held-out deployment in this report: every figure here is in sample for a tuned controller.";
  b += "</p>\n";
}

// ---- the paper's figures --------------------------------------------------------------------

void add_figures(Page& page, const ControllerGroup& best, const ControllerGroup* other, const std::string& other_role) {
  auto& b = page.body();
  b += "<h3>Reference and force: " + escape_html(best.label) +
       (other ? " against " + escape_html(other->label) : std::string()) + "</h3>\n";
  b += "<p class=\"pf-meta\">As in the seed paper's Figs. 5-9: cycloid, low and high frequency sine, without (top) "
       "and with 3 kg (bottom); measured force. Drag to zoom; each run's own section below has every channel.</p>\n";
  b += "<p class=\"pf-legend\"><span style=\"color:#222222\">- - reference</span> <span style=\"color:" +
       std::string(palette_color(2)) + "\">&mdash; best: " + escape_html(best.label) + "</span>";
  if (other)
    b += " <span style=\"color:" + std::string(palette_color(1)) + "\">&mdash; " +
         (other->hand_set_default ? std::string() : escape_html(other_role) + ": ") + escape_html(other->label) + "</span>";
  b += "</p>\n<div class=\"pf-grid3\">\n";
  std::string absent;
  for (const char* scenario : {"cycloid", "sine-low", "sine-high", "cycloid-p3", "sine-low-p3", "sine-high-p3"}) {
    auto it = best.runs.find(scenario);
    const RunData* a = it == best.runs.end() ? nullptr : it->second;
    if (!a || !a->samples.column_index("t") || !a->samples.column_index("f")) {
      absent += std::string(absent.empty() ? "" : ", ") + scenario;
      continue;
    }
    const RunData* o = nullptr;
    if (other)
      if (auto jt = other->runs.find(scenario); jt != other->runs.end()) o = jt->second;
    if (o && (o->samples.rows() != a->samples.rows() || !o->samples.column_index("f"))) o = nullptr;
    const Decimation plan = page.decimation_for(a->samples.rows());
    ChartSpec c{scenario, "t (s)", "N", page.add_time(a->samples.column("t"), plan)};
    c.height_px = 170;
    c.live_legend = false;
    c.legend = false;
    c.sync = "summary";
    if (a->samples.column_index("f_ref"))
      c.series.push_back({"reference", page.add_trace(a->samples.column("f_ref"), plan), "#222222", true});
    c.series.push_back({"best", page.add_trace(a->samples.column("f"), plan), palette_color(2)});
    if (o) c.series.push_back({other_role, page.add_trace(o->samples.column("f"), plan), palette_color(1)});
    b += "<div>";
    page.add_chart(c);
    b += "</div>\n";
  }
  b += "</div>\n";
  if (!absent.empty()) b += "<p class=\"pf-meta\">Not drawn, no samples of this controller: " + escape_html(absent) + ".</p>\n";
}

}  // namespace

void add_summary(Page& page, const std::vector<RunData>& runs) {
  auto& b = page.body();
  b += "<section class=\"pf-run pf-summary\" id=\"pf-summary\">\n<h2>Summary</h2>\n";
  const RunData* ident = nullptr;
  std::vector<const RunData*> tunings;
  for (const auto& r : runs) {
    if (r.info.kind == db::RunKind::identification && !ident) ident = &r;
    if (r.info.kind == db::RunKind::tuning) tunings.push_back(&r);
  }
  const auto groups = controller_groups(runs);
  const Headline h = headline(groups, runs);
  b += "<p class=\"pf-verdict\">" + verdict(h) + "</p>\n";
  b += "<div class=\"pf-chain\">" + experiments_box(page, ident) + "<div class=\"pf-arrow\">&rarr;</div>" +
       plant_box(page, ident) + "<div class=\"pf-arrow\">&rarr;</div>" + tunings_box(page, tunings) +
       "<div class=\"pf-arrow\">&rarr;</div>" + deployments_box(groups) + "</div>\n";
  if (h.rows.empty()) {
    b += "<p class=\"pf-meta\">No deployment or simulation with tracking metrics: nothing to rank.</p>\n</section>\n";
    return;
  }
  add_headline(page, h);
  if (h.best_reference_iae == Headline::npos) {
    b += "<p class=\"pf-meta\">No controller ran the reference cases: no figures.</p>\n</section>\n";
    return;
  }
  const ControllerGroup& best = *h.rows[h.best_reference_iae].group;
  const ControllerGroup* baseline = nullptr;
  for (const auto& g : groups)
    if (g.hand_set_default && &g != &best) baseline = &g;
  std::string role = "hand-set default";
  if (!baseline) {
    // The best is the hand-set default itself (or there is none): show the runner-up.
    role = "runner-up";
    std::size_t second = Headline::npos;
    for (std::size_t i = 0; i < h.rows.size(); ++i)
      if (i != h.best_reference_iae && h.rows[i].reference_iae &&
          (second == Headline::npos || h.rows[i].reference_iae->value < h.rows[second].reference_iae->value))
        second = i;
    if (second != Headline::npos) baseline = h.rows[second].group;
  }
  add_figures(page, best, baseline, role);
  b += "</section>\n";
}

}  // namespace pneuforce::reports
