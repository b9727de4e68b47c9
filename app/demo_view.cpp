// pneuforce demo's output: the identified parameters against the truth, the per-case tables,
// the headline table and the verdict as text, and the whole result as JSON (demo_view.hpp).
#include "demo_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace pneuforce::app {
namespace {

nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

void print_parameters(const DemoResult& r) {
  std::printf("\nidentified plant against the truth of %s (95 %% intervals; fixed: stated as known)\n", r.rig.c_str());
  std::printf("%-16s %-11s %12s %12s %8s  %-27s %s\n", "parameter", "unit", "true", "identified", "error",
              "95 % interval", "covers");
  for (const auto& p : r.parameters) {
    if (p.fixed && p.name != "valve_lag_s" && p.name != "valve_deadband") continue;
    char interval[64] = "-";
    if (std::isfinite(p.ci_low) && std::isfinite(p.ci_high))
      std::snprintf(interval, sizeof interval, "[%.5g, %.5g]", p.ci_low, p.ci_high);
    std::printf("%-16s %-11s %12.5g %12.5g %+7.2f%%  %-27s %s\n", p.name.c_str(), p.unit.c_str(), p.truth, p.estimate,
                p.error_pct(), p.fixed ? "(fixed, known)" : interval, p.fixed ? "-" : (p.covered() ? "yes" : "NO"));
  }
}

void print_metric_tables(const DemoResult& r) {
  for (const char* metric : {"iae_ns", "rmse_n"}) {
    for (const auto* cases : {&r.scenarios, &r.held_out}) {
      std::printf("\n%s, %s (lower is better; * marks the best)\n%-18s", metric,
                  cases == &r.scenarios ? "reference cases (in sample)" : "held-out references", "scenario");
      for (const auto& d : r.deployments) std::printf(" %14s", d.label.c_str());
      std::printf("\n");
      for (const auto& s : *cases) {
        std::printf("%-18s", s.c_str());
        double best = 1e300;
        for (const auto& d : r.deployments) best = std::min(best, d.by_scenario.at(s)["metrics"].value(metric, 1e300));
        for (const auto& d : r.deployments) {
          const double v = d.by_scenario.at(s)["metrics"].value(metric, 0.0);
          std::printf(" %13.4g%s", v, v == best ? "*" : " ");
        }
        std::printf("\n");
      }
    }
  }
}

std::string pct(double v) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%+.1f%%", v);
  return b;
}

// A headline row's controller; `none` for RankAgreement::npos.
std::string label_of(const DemoResult& r, std::size_t row, const char* none = "") {
  return row < r.headline.size() ? r.headline[row].label : none;
}

void print_headline(const DemoResult& r) {
  std::printf(
      "\nHeadline on %s (summed IAE, N s; mean RMSE, N; * best; tuning bought = cost reduction over its start on the "
      "identified model, -: not stored by the tuning run)\n",
      r.rig.c_str());
  std::printf("%-14s %11s %11s %12s %12s %12s %12s %14s\n", "controller", "in IAE", "in RMSE", "held IAE", "held RMSE",
              "bought in", "bought held", "held vs hand");
  auto best = [&](double Headline::*f) {
    double b = 1e300;
    for (const auto& h : r.headline) b = std::min(b, h.*f);
    return b;
  };
  const double b_in = best(&Headline::in_iae_ns), b_inr = best(&Headline::in_rmse_n),
               b_out = best(&Headline::out_iae_ns), b_outr = best(&Headline::out_rmse_n);
  for (const auto& h : r.headline) {
    auto cell = [](double v, double b) {
      char s[32];
      std::snprintf(s, sizeof s, "%.4g%s", v, v == b ? "*" : " ");
      return std::string(s);
    };
    std::printf("%-14s %11s %11s %12s %12s %12s %12s %14s\n", h.label.c_str(), cell(h.in_iae_ns, b_in).c_str(),
                cell(h.in_rmse_n, b_inr).c_str(), cell(h.out_iae_ns, b_out).c_str(), cell(h.out_rmse_n, b_outr).c_str(),
                pct(h.tuned_in_pct).c_str(), pct(h.tuned_out_pct).c_str(), pct(h.vs_default_out_pct).c_str());
  }
  std::printf("\nVerdict: %s\n", r.verdict.c_str());
  const tune::RankAgreement& t = r.model_vs_rig;
  std::printf(
      "Model against rig: the tunings' held-out costs on the identified model ordered %d of %d pairs of tuned "
      "controllers as the rig did (%d within %.2g N s or without a cost left out); the model puts %s lowest, the rig "
      "%s.\n",
      t.alike, t.alike + t.opposite, t.left_out, tune::kRigTieNs, label_of(r, t.model_lowest, "none").c_str(),
      label_of(r, t.rig_lowest, "none").c_str());
}

}  // namespace

nlohmann::ordered_json demo_json(const DemoResult& r, const DemoOptions& o) {
  nlohmann::ordered_json j;
  j["verdict"] = r.verdict;
  nlohmann::ordered_json head = nlohmann::ordered_json::array();
  for (const auto& h : r.headline)
    head.push_back({{"controller", h.label},
                    {"in_sample_iae_ns", h.in_iae_ns},
                    {"in_sample_rmse_n", h.in_rmse_n},
                    {"held_out_iae_ns", h.out_iae_ns},
                    {"held_out_rmse_n", h.out_rmse_n},
                    {"tuning_improvement_pct", finite_or_null(h.tuned_in_pct)},
                    {"tuning_held_out_improvement_pct", finite_or_null(h.tuned_out_pct)},
                    {"held_out_vs_hand_set_pct", finite_or_null(h.vs_default_out_pct)}});
  j["headline"] = head;
  j["rig"] = r.rig;
  j["experiments"] = r.estimation;
  j["validation"] = r.validation;
  j["identification"] = r.identification;
  nlohmann::ordered_json params = nlohmann::ordered_json::array();
  for (const auto& p : r.parameters)
    params.push_back({{"name", p.name},
                      {"unit", p.unit},
                      {"truth", p.truth},
                      {"estimate", p.estimate},
                      {"error_pct", p.error_pct()},
                      {"ci95", {finite_or_null(p.ci_low), finite_or_null(p.ci_high)}},
                      {"fixed", p.fixed},
                      {"covers", p.covered()}});
  j["parameters"] = params;
  nlohmann::ordered_json tunings = nlohmann::ordered_json::array();
  for (const auto& t : r.tunings)
    tunings.push_back({{"controller", t.label},
                       {"preset", t.preset},
                       {"run_id", t.run_id},
                       {"start_cost", t.start_cost},
                       {"best_cost", t.best_cost},
                       {"improvement_pct", finite_or_null(t.improvement_pct)},
                       {"holdout_improvement_pct", finite_or_null(t.holdout_improvement_pct)},
                       {"holdout_cost", finite_or_null(t.holdout_cost)},
                       {"evaluations", t.evaluations},
                       {"termination", t.termination}});
  j["tunings"] = tunings;
  j["scenarios"] = r.scenarios;
  j["held_out"] = r.held_out;
  j["model_vs_rig"] = {{"pairs_alike", r.model_vs_rig.alike},
                       {"pairs_opposite", r.model_vs_rig.opposite},
                       {"pairs_left_out", r.model_vs_rig.left_out},
                       {"model_lowest", label_of(r, r.model_vs_rig.model_lowest)},
                       {"rig_lowest", label_of(r, r.model_vs_rig.rig_lowest)}};
  nlohmann::ordered_json deps = nlohmann::ordered_json::array();
  for (const auto& d : r.deployments) {
    nlohmann::ordered_json per = nlohmann::ordered_json::object();
    for (const auto& [s, summary] : d.by_scenario)
      per[s] = {{"run_id", summary["run_id"]}, {"metrics", summary["metrics"]}};
    deps.push_back({{"controller", d.label}, {"source", d.source}, {"scenarios", per}});
  }
  j["deployments"] = deps;
  j["report"] = r.report_path;
  j["db"] = o.db;
  j["elapsed_s"] = r.elapsed_s;
  return j;
}

void print_demo(const DemoResult& r, const DemoOptions& o) {
  std::printf("pneuforce demo on %s: identified plant %s from %zu experiments (validated on %s)\n", r.rig.c_str(),
              r.identification.c_str(), r.estimation.size(), r.validation.c_str());
  print_parameters(r);
  for (const auto& t : r.tunings)
    std::printf("  %-8s tuning %s: cost %.4g -> %.4g, %lld evaluations, %s\n", t.label.c_str(), t.run_id.c_str(),
                t.start_cost, t.best_cost, t.evaluations, t.termination.c_str());
  print_metric_tables(r);
  std::printf("\nreport:   %s\ndatabase: %s (pneuforce runs list --db %s)\ntime:     %.1f s\n", r.report_path.c_str(),
              o.db.c_str(), o.db.c_str(), r.elapsed_s);
  print_headline(r);
}

}  // namespace pneuforce::app
