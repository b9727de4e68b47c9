#include "summary.hpp"

#include <algorithm>
#include <cmath>
#include <set>

#include <nlohmann/json.hpp>

#include "html.hpp"
#include "sections.hpp"

namespace pneuforce::reports {
namespace {

constexpr const char* kReferenceCases[] = {"cycloid", "sine-low", "sine-high", "cycloid-p3", "sine-low-p3", "sine-high-p3"};

std::string upper(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

std::string config_text(const nlohmann::json& config, const char* key) {
  return config.is_object() && config.contains(key) && config[key].is_string() ? config[key].get<std::string>() : "";
}

// The scenarios a run holds results for: its configured scenario, else those of its metrics.
std::vector<std::string> scenarios_of(const RunData& run, const nlohmann::json& config) {
  const std::string configured = config_text(config, "scenario");
  if (!configured.empty()) return {configured};
  std::vector<std::string> out;
  for (const auto& s : ordered_scenarios(run.metrics))
    if (!s.empty()) out.push_back(s);
  return out;
}

// The group a run belongs to: key, kind, label, tuning run.
ControllerGroup group_of(const RunData& run, const nlohmann::json& config) {
  ControllerGroup g;
  g.kind = config_text(config, "controller_kind");
  if (g.kind.empty() && run.info.name.rfind("deploy ", 0) == 0) {
    // "deploy smfc tuned in ..." names the kind second.
    const auto end = run.info.name.find(' ', 7);
    g.kind = run.info.name.substr(7, end == std::string::npos ? std::string::npos : end - 7);
  }
  const std::string kind_label = g.kind.empty() ? "controller" : upper(g.kind);
  for (const auto& p : run.parents)
    if (p.role == "controller") g.tuning_run_id = p.parent_id;
  const std::string source = config_text(config, "controller");
  if (!g.tuning_run_id.empty()) {
    g.key = "tuned:" + g.tuning_run_id;
    g.label = kind_label + " tuned in " + g.tuning_run_id;
  } else if (run.info.kind == db::RunKind::deployment && !source.empty()) {
    g.key = "source:" + source + "|" + g.kind;
    const bool built_in = source == g.kind;
    g.hand_set_default = built_in && g.kind == "smfc";
    g.label = kind_label + (built_in ? " hand-set default" : " from " + source);
  } else {
    g.key = "run:" + run.info.id;  // a simulation holds its own scenarios
    g.label = run_label(run);
  }
  return g;
}

std::optional<Aggregate> aggregate(const ControllerGroup& g, const std::set<std::string>& cases, const std::string& key,
                                   bool mean) {
  Aggregate a;
  for (const auto& s : cases) {
    auto it = g.runs.find(s);
    if (it == g.runs.end()) continue;
    const auto v = metric_of(*it->second, s, key);
    if (!v || !std::isfinite(*v)) continue;
    a.value += *v;
    ++a.cases;
  }
  if (a.cases == 0) return std::nullopt;
  if (mean) a.value /= static_cast<double>(a.cases);
  return a;
}

// The row with the lowest value among those covering the most cases (a controller that ran
// fewer cases is not compared on a smaller sum).
std::size_t best_of(const std::vector<HeadlineRow>& rows, std::optional<Aggregate> HeadlineRow::*field) {
  std::size_t best = Headline::npos, most = 0;
  for (const auto& r : rows)
    if (r.*field) most = std::max(most, (r.*field)->cases);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& a = rows[i].*field;
    if (!a || a->cases != most) continue;
    if (best == Headline::npos || a->value < (rows[best].*field)->value) best = i;
  }
  return best;
}

const db::ArtifactRecord* controller_toml(const RunData& run) { return find_artifact(run, "controller.toml"); }

// The untuned group whose deployed controller is the tuning's start, compared by the TOML text.
const ControllerGroup* start_group(const RunData& tuning, const std::vector<ControllerGroup>& groups) {
  const auto* start = find_artifact(tuning, "controller-start.toml");
  if (!start) return nullptr;
  for (const auto& g : groups) {
    if (!g.tuning_run_id.empty() || g.runs.empty()) continue;
    const auto* deployed = controller_toml(*g.runs.begin()->second);
    if (deployed && deployed->content == start->content) return &g;
  }
  return nullptr;
}

double change_pct(double tuned, double start) { return 100.0 * (tuned - start) / start; }

std::string signed_pct(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%+.1f %%", v);
  return buf;
}

// What tuning bought: against the deployed start on the same cases, else the tuning run's own
// start/tuned metrics on the identified model.
void improvement(HeadlineRow& row, const std::vector<ControllerGroup>& groups, const std::vector<RunData>& runs) {
  const ControllerGroup& g = *row.group;
  if (g.tuning_run_id.empty()) {
    for (const auto& other : groups)
      if (!other.tuning_run_id.empty())
        for (const auto& r : runs)
          if (r.info.id == other.tuning_run_id && start_group(r, groups) == &g) {
            row.improvement_html = "the start of " + escape_html(other.label);
            return;
          }
    row.improvement_html = "- (not tuned)";
    return;
  }
  const RunData* tuning = nullptr;
  for (const auto& r : runs)
    if (r.info.id == g.tuning_run_id) tuning = &r;
  if (!tuning) {
    row.improvement_html = "- (tuning run not in this report)";
    return;
  }
  if (const ControllerGroup* start = start_group(*tuning, groups)) {
    std::set<std::string> common;
    for (const auto& [s, run] : g.runs)
      if (start->runs.count(s) && is_reference_case(s)) common.insert(s);
    const auto tuned = aggregate(g, common, "iae_ns", false), base = aggregate(*start, common, "iae_ns", false);
    if (tuned && base && base->value > 0.0 && tuned->cases == base->cases) {
      row.improvement_pct = change_pct(tuned->value, base->value);
      row.improvement_html = signed_pct(*row.improvement_pct) + " vs " + escape_html(start->label) + " (deployed, " +
                             std::to_string(tuned->cases) + " cases)";
      return;
    }
  }
  double tuned = 0.0, start = 0.0;
  std::size_t n = 0;
  for (const auto& m : tuning->metrics) {
    if (m.key != "iae_ns" || !is_reference_case(m.scenario)) continue;
    const auto s = metric_of(*tuning, "start:" + m.scenario, "iae_ns");
    if (!s) continue;
    tuned += m.value, start += *s, ++n;
  }
  if (n == 0 || !(start > 0.0)) {
    row.improvement_html = "- (no start metrics stored)";
    return;
  }
  row.improvement_pct = change_pct(tuned, start);
  row.improvement_html = signed_pct(*row.improvement_pct) + " vs its start, on the identified model (" +
                         std::to_string(n) + " cases; the start was not deployed)";
}

void losses(Headline& h, const std::set<std::string>& reference) {
  if (h.best_reference_iae == Headline::npos) return;
  for (const auto& s : reference) {
    std::size_t winner = Headline::npos;
    double best = INFINITY;
    for (std::size_t i = 0; i < h.rows.size(); ++i) {
      auto it = h.rows[i].group->runs.find(s);
      if (it == h.rows[i].group->runs.end()) continue;
      const auto v = metric_of(*it->second, s, "iae_ns");
      if (v && *v < best) best = *v, winner = i;
    }
    if (winner != Headline::npos && winner != h.best_reference_iae) h.lost.push_back({s, h.rows[winner].group->label});
  }
}

}  // namespace

bool is_reference_case(const std::string& scenario) {
  return std::find(std::begin(kReferenceCases), std::end(kReferenceCases), scenario) != std::end(kReferenceCases);
}

std::optional<double> metric_of(const RunData& run, const std::string& scenario, const std::string& key) {
  for (const auto& m : run.metrics)
    if (m.scenario == scenario && m.key == key) return m.value;
  return std::nullopt;
}

std::vector<ControllerGroup> controller_groups(const std::vector<RunData>& runs) {
  std::vector<ControllerGroup> groups;
  for (const auto& run : runs) {
    if (run.info.kind != db::RunKind::deployment && run.info.kind != db::RunKind::simulation) continue;
    const auto config = nlohmann::json::parse(run.info.config_json, nullptr, false);
    ControllerGroup g = group_of(run, config);
    auto it = std::find_if(groups.begin(), groups.end(), [&](const ControllerGroup& x) { return x.key == g.key; });
    if (it == groups.end()) it = groups.insert(groups.end(), g);
    for (const auto& s : scenarios_of(run, config))
      if (metric_of(run, s, "iae_ns")) it->runs.emplace(s, &run);  // the first run of a case counts
  }
  groups.erase(std::remove_if(groups.begin(), groups.end(), [](const ControllerGroup& g) { return g.runs.empty(); }),
               groups.end());
  return groups;
}

Headline headline(const std::vector<ControllerGroup>& groups, const std::vector<RunData>& runs) {
  Headline h;
  std::set<std::string> reference, held_out;
  for (const auto& g : groups)
    for (const auto& [s, run] : g.runs) (is_reference_case(s) ? reference : held_out).insert(s);
  h.reference_cases = reference.size();
  h.held_out_cases = held_out.size();
  for (const auto& g : groups) {
    HeadlineRow row;
    row.group = &g;
    row.reference_iae = aggregate(g, reference, "iae_ns", false);
    row.reference_rmse = aggregate(g, reference, "rmse_n", true);
    row.held_out_iae = aggregate(g, held_out, "iae_ns", false);
    row.held_out_rmse = aggregate(g, held_out, "rmse_n", true);
    improvement(row, groups, runs);
    h.rows.push_back(row);
  }
  h.best_reference_iae = best_of(h.rows, &HeadlineRow::reference_iae);
  h.best_reference_rmse = best_of(h.rows, &HeadlineRow::reference_rmse);
  h.best_held_out_iae = best_of(h.rows, &HeadlineRow::held_out_iae);
  h.best_held_out_rmse = best_of(h.rows, &HeadlineRow::held_out_rmse);
  losses(h, reference);
  return h;
}

std::string verdict(const Headline& h) {
  if (h.best_reference_iae == Headline::npos && h.best_held_out_iae == Headline::npos)
    return "No controller ran the reference cases or held-out cases in this report.";
  std::string out;
  if (h.best_reference_iae != Headline::npos) {
    const auto& best = h.rows[h.best_reference_iae];
    out = "Best on the " + std::to_string(h.reference_cases) + " reference cases: " + escape_html(best.group->label) +
          " (IAE " + format_number(best.reference_iae->value) + " N s";
    if (best.improvement_pct) out += ", " + signed_pct(*best.improvement_pct) + " against its start";
    out += ").";
    if (h.lost.empty()) {
      if (h.rows.size() > 1) out += " It wins every reference case.";
    } else {
      const std::size_t cases = best.reference_iae->cases;
      out += " It wins " + std::to_string(cases - std::min(cases, h.lost.size())) + " of " + std::to_string(cases) +
             " cases by IAE and loses on ";
      for (std::size_t i = 0; i < h.lost.size(); ++i)
        out += (i ? ", " : "") + escape_html(h.lost[i].scenario) + " (to " + escape_html(h.lost[i].winner) + ")";
      out += ".";
    }
  }
  if (h.best_held_out_iae != Headline::npos) {
    const auto& held = h.rows[h.best_held_out_iae];
    out += " Held out (" + std::to_string(h.held_out_cases) + (h.held_out_cases == 1 ? " case" : " cases") + "): " +
           (h.best_held_out_iae == h.best_reference_iae ? std::string("it is best there too") : "best is " + escape_html(held.group->label)) +
           " (IAE " + format_number(held.held_out_iae->value) + " N s).";
  } else {
    out += " No held-out case in this report, so nothing here is out of sample.";
  }
  return out;
}

}  // namespace pneuforce::reports
