#include "fixtures.hpp"

#include <cmath>
#include <algorithm>
#include <cstdio>

#include <nlohmann/json.hpp>

namespace pneuforce::reports::testing {
namespace {

db::RunInfo info(const std::string& id, db::RunKind kind, const std::string& name) {
  db::RunInfo i;
  i.id = id;
  i.kind = kind;
  i.name = name;
  i.status = db::RunStatus::finished;
  i.started_at = "2026-12-13T08:00:00Z";
  i.ended_at = "2026-12-13T08:00:10Z";
  i.software_version = "0.1.0";
  i.git_commit = "abcdef123456";
  i.host = "test-host";
  i.seed = 7;
  i.config_json = R"({"scenario":"sine-low"})";
  return i;
}

}  // namespace

std::vector<db::MetricRecord> scenario_metrics(double scale) {
  std::vector<db::MetricRecord> out;
  const char* scenarios[] = {"cycloid", "sine-low", "sine-high", "cycloid-p3", "sine-low-p3", "sine-high-p3"};
  for (int s = 0; s < 6; ++s) {
    const double base = scale * (1.0 + 0.5 * s);
    out.push_back({scenarios[s], "rmse_n", 2.0 * base});
    out.push_back({scenarios[s], "rmse_pct", 2.0 * base});
    out.push_back({scenarios[s], "iae_ns", 10.0 * base});
    out.push_back({scenarios[s], "ise_n2s", 40.0 * base * base});
    out.push_back({scenarios[s], "itae_ns2", 50.0 * base});
    out.push_back({scenarios[s], "max_abs_n", 9.0 * base});
    out.push_back({scenarios[s], "tv_per_s", 3.0 + s});
    out.push_back({scenarios[s], "air_g", 1.5 + 0.1 * s});
  }
  return out;
}

RunData make_closed_loop_run(const std::string& id, db::RunKind kind, std::size_t rows, bool with_gains,
                             double error_scale) {
  RunData run;
  run.info = info(id, kind, with_gains ? "smfc sine-low" : "pi sine-low");
  run.metrics = scenario_metrics(error_scale);
  run.parents = {{"id0001", "plant"}, {"tu0001", "controller"}};
  auto& log = run.samples;
  log.set_meta("rig", "reference-sim");
  log.set_meta("sample_period_s", "0.001");
  std::vector<std::string> names = {"t", "u1", "u2", "p1", "p2", "x", "f", "f_ref", "f_filt", "df", "idf", "s"};
  if (with_gains)
    for (const char* g : {"c1", "alpha1_1", "alpha2_1", "lambda_1", "alpha1_2", "alpha2_2", "lambda_2"}) names.push_back(g);
  for (const auto& n : names) log.add_column(n).resize(rows);
  for (std::size_t k = 0; k < rows; ++k) {
    const double t = 0.001 * static_cast<double>(k);
    const double ref = 150.0 - 100.0 * std::cos(2.0 * M_PI * 0.5 * t);
    const double f = ref - error_scale * (3.0 * std::sin(2.0 * M_PI * 0.5 * t) + 0.4 * std::sin(2.0 * M_PI * 37.0 * t));
    const double e = ref - f;
    auto set = [&](const char* n, double v) { log.add_column(n)[k] = v; };
    set("t", t);
    set("f_ref", ref);
    set("f", f);
    set("f_filt", f + 0.1 * std::sin(2.0 * M_PI * 5.0 * t));
    set("df", e);
    set("idf", 0.01 * e);
    set("s", 20.0 * 0.01 * e + e);
    set("u1", std::tanh(0.05 * e));
    set("u2", -std::tanh(0.05 * e));
    set("p1", 300000.0 + 1000.0 * f);
    set("p2", 300000.0 - 200.0 * f);
    set("x", 0.045 + 1e-4 * f);
    if (with_gains) {
      set("c1", 10.0 + std::abs(e));
      set("alpha1_1", 0.02 + 0.001 * std::abs(e));
      set("alpha2_1", 0.001 + 0.0001 * std::abs(e));
      set("lambda_1", 0.01 + 0.001 * std::abs(e));
      set("alpha1_2", 0.02 + 0.0012 * std::abs(e));
      set("alpha2_2", 0.001 + 0.00012 * std::abs(e));
      set("lambda_2", 0.01 + 0.0012 * std::abs(e));
    }
  }
  return run;
}

RunData make_identification_run(const std::string& id, std::size_t rows) {
  RunData run;
  run.info = info(id, db::RunKind::identification, "identify chirp+steps");
  run.parents = {{"ex0001", "estimation"}, {"ex0002", "validation"}};
  run.parameters = {{"stiffness_npm", 10250.0, 1000.0, 1e6, 35.0, false, "N/m"},
                    {"contact_m", 0.0402, 0.0, 0.1, 2e-5, false, "m"},
                    {"mass_kg", 1.2, 0.1, 1.2, 0.05, false, "kg"},  // ends on its upper bound
                    {"coulomb_n", 14.0, 0.0, 100.0, 1.1, false, "N"},
                    {"supply_pa", 600000.0, std::nullopt, std::nullopt, std::nullopt, true, "Pa"}};
  run.metrics = {{"", "fit_pct_f", 96.5}, {"", "fit_pct_p1", 98.1}, {"chirp", "fit_pct_f", 97.0}, {"steps", "fit_pct_f", 95.2}};
  // identification.json as pneuforce identify writes it, plus the per-log traces ("logs").
  nlohmann::json doc;
  doc["ok"] = true;
  doc["message"] = "";
  // Covariance of stiffness, contact, mass, coulomb: sd 35, 2e-5, 0.05, 1.1 and correlations
  // 0.85 (stiffness/contact), -0.7 (mass/coulomb).
  const double sd[] = {35.0, 2e-5, 0.05, 1.1};
  const double r[4][4] = {{1.0, 0.85, -0.2, 0.1}, {0.85, 1.0, -0.1, 0.05}, {-0.2, -0.1, 1.0, -0.7}, {0.1, 0.05, -0.7, 1.0}};
  nlohmann::json cov = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < 4; ++j) row.push_back(r[i][j] * sd[i] * sd[j]);
    cov.push_back(row);
  }
  doc["covariance"] = {{"names", {"stiffness_npm", "contact_m", "mass_kg", "coulomb_n"}}, {"matrix", cov}};
  doc["parameters"] = {{{"name", "stiffness_npm"}, {"start", 9000.0}, {"estimate", 10250.0}, {"ci95", {10180.0, 10320.0}},
                        {"undetermined", false}},
                       {{"name", "coulomb_n"}, {"start", 20.0}, {"estimate", 14.0}, {"ci95", {11.8, 16.2}}, {"undetermined", true}}};
  doc["undetermined"] = {"coulomb_n"};
  doc["stages"] = {{{"stage", "mechanics"}, {"iterations", 12}, {"initial_cost", 5e4}, {"final_cost", 812.5},
                    {"time_s", 2.5}, {"converged", true}, {"termination", "Function tolerance reached."}}};
  doc["fits"] = {{{"log", "chirp"}, {"role", "estimation"}, {"simulated_ok", true},
                  {"channels", {{"f", {{"fit_percent", 97.0}, {"rms", 0.8}, {"noise_sigma", 0.5}}},
                                {"p1", {{"fit_percent", 98.4}, {"rms", 410.0}, {"noise_sigma", 200.0}}}}}},
                 {{"log", "steps"}, {"role", "validation"}, {"simulated_ok", false},
                  {"channels", {{"f", {{"fit_percent", 95.2}, {"rms", nullptr}, {"noise_sigma", 0.5}}}}}}};
  doc["residuals"] = {{{"channel", "f"}, {"mean", 0.02}, {"std_dev", 1.1}, {"max_abs", 4.2}, {"outlier_fraction", 0.001}}};
  doc["logs"] = nlohmann::json::array();
  for (const char* name : {"chirp", "steps"}) {
    std::vector<double> t(rows), fm(rows), fs(rows), pm(rows), ps(rows);
    for (std::size_t k = 0; k < rows; ++k) {
      t[k] = 0.001 * static_cast<double>(k);
      fm[k] = 100.0 + 50.0 * std::sin(2.0 * M_PI * (0.5 + t[k]) * t[k]) + 0.8 * std::sin(977.0 * t[k]);
      fs[k] = 100.0 + 50.0 * std::sin(2.0 * M_PI * (0.5 + t[k]) * t[k]);
      pm[k] = 350000.0 + 40000.0 * std::sin(2.0 * M_PI * t[k]);
      ps[k] = pm[k] + 500.0 * std::cos(13.0 * t[k]);
    }
    doc["logs"].push_back({{"name", name}, {"run_id", std::string("ex-") + name}, {"role", "estimation"}, {"t", t},
                           {"channels", {{{"name", "f"}, {"unit", "N"}, {"measured", fm}, {"simulated", fs}},
                                         {{"name", "p1"}, {"unit", "Pa"}, {"measured", pm}, {"simulated", ps}}}}});
  }
  run.artifacts = {{"identification.json", "application/json", doc.dump()},
                   {"ceres-summary.txt", "text/plain", "Ceres Solver Report: Iterations: 23, Termination: CONVERGENCE"}};
  return run;
}

std::string smfc_toml(double b1, double b2, double gain_max) {
  // The layout of controller_config_to_toml (docs/controller.md).
  std::string out = "kind = \"smfc\"\nperiod_s = 0.001\nfilter_hz = 50.0\n\n[smfc]\neps = 20.0\nshare_valve_tuners = true\n";
  char buf[256];
  auto system = [&](const char* table, double scale) {
    std::snprintf(buf, sizeof buf,
                  "\n[%s]\ninput_scale = %g\nin_b1 = %.17g\nin_b2 = %.17g\nout_b1 = %.17g\nout_b2 = %.17g\n"
                  "gain_min = 0.0\ngain_max = %.17g\n",
                  table, scale, b1, b2, b1 * 0.9, b2 * 1.05 > 0.95 ? 0.95 : b2 * 1.05, gain_max);
    out += buf;
  };
  system("smfc.c1", 5.0);
  system("smfc.valve1.alpha1", 5.0);
  system("smfc.valve1.alpha2", 50.0);
  system("smfc.valve1.lambda", 100.0);
  out += "\n[smfc.valve1.beta]\nmode = \"ratio\"\nratio1 = -1.0\nratio2 = -1.0\n\n[friction]\nenabled = false\n";
  return out;
}

std::string store_run(db::Store& store, const RunData& run, const std::vector<db::LineageRecord>& parents) {
  db::NewRun n;
  n.kind = run.info.kind;
  n.name = run.info.name;
  n.config_json = run.info.config_json;
  const std::string id = store.create_run(n);
  if (!run.parameters.empty()) store.add_parameters(id, run.parameters);
  if (!run.metrics.empty()) store.add_metrics(id, run.metrics);
  for (const auto& a : run.artifacts) store.add_artifact(id, a);
  if (run.samples.rows() > 0) store.add_samples(id, run.samples);
  if (!parents.empty()) store.add_lineage(id, parents);
  store.finish_run(id, db::RunStatus::finished);
  return id;
}

RunData make_tuning_run(const std::string& id, std::size_t evaluations) {
  RunData run;
  run.info = info(id, db::RunKind::tuning, "tune smfc on identified plant");
  run.parents = {{"id0001", "plant"}};
  // As pneuforce tune stores them: tuned metrics per scenario, the start's under "start:".
  run.metrics = scenario_metrics(0.6);
  for (const auto& m : scenario_metrics(1.0)) run.metrics.push_back({"start:" + m.scenario, m.key, m.value});
  run.metrics.push_back({"", "cost", 1.04});
  run.metrics.push_back({"", "start_cost", 101.0});
  nlohmann::json history;
  std::vector<double> costs, best;
  for (std::size_t k = 0; k < evaluations; ++k) {
    const double cost = 100.0 * std::exp(-0.05 * static_cast<double>(k)) * (1.0 + 0.3 * std::sin(1.7 * k)) + 1.0;
    costs.push_back(cost);
    best.push_back(best.empty() ? cost : std::min(best.back(), cost));
  }
  history["cost"] = costs;
  history["best_cost"] = best;
  history["stages"] = {{{"stage", "global"}, {"algorithm", "GN_CRS2_LM"}, {"evaluations", evaluations / 2},
                        {"best_cost", 3.5}, {"time_s", 1.2}, {"result", "maxeval reached"}},
                       {{"stage", "local"}, {"algorithm", "LN_BOBYQA"}, {"evaluations", evaluations - evaluations / 2},
                        {"best_cost", best.empty() ? 0.0 : best.back()}, {"time_s", 0.4}, {"result", "xtol reached"}}};
  run.artifacts = {{"history.json", "application/json", history.dump()},
                   {"controller-start.toml", "application/toml", smfc_toml(1.0 / 3.0, 2.0 / 3.0, 1.0)},
                   {"controller.toml", "application/toml", smfc_toml(0.22, 0.71, 1.4)}};
  return run;
}

RunData make_deployment_run(const std::string& id, const std::string& scenario, const std::string& tuning_id,
                            double scale, std::size_t rows) {
  RunData run = make_closed_loop_run(id, db::RunKind::deployment, rows, true, scale);
  const bool tuned = !tuning_id.empty();
  run.info.name = "deploy smfc " + std::string(tuned ? "tuned in " + tuning_id : "built-in") + " " + scenario + " on reference-sim";
  run.info.config_json = R"({"controller":")" + std::string(tuned ? "run " + tuning_id : "smfc") +
                         R"(","controller_kind":"smfc","scenario":")" + scenario + R"("})";
  run.parents.clear();
  if (tuned) run.parents.push_back({tuning_id, "controller"});
  run.metrics.clear();
  const double base = 10.0 * scale;
  for (const char* key : {"rmse_n", "rmse_pct"}) run.metrics.push_back({scenario, key, base / 5.0});
  run.metrics.push_back({scenario, "iae_ns", base});
  run.metrics.push_back({scenario, "max_abs_n", 3.0 * base});
  run.artifacts = {{"controller.toml", "application/toml",
                    tuned ? smfc_toml(0.22, 0.71, 1.4) : smfc_toml(1.0 / 3.0, 2.0 / 3.0, 1.0)}};
  return run;
}

std::vector<RunData> make_chain(const std::map<std::string, double>& tuned_scale, const std::vector<std::string>& held_out,
                                double held_out_tuned_scale, std::size_t rows) {
  const char* const cases[] = {"cycloid", "sine-low", "sine-high", "cycloid-p3", "sine-low-p3", "sine-high-p3"};
  std::vector<RunData> runs = {make_identification_run("id0001", 200), make_tuning_run("tu0001", 20)};
  runs[1].parents = {{"id0001", "plant"}};
  int n = 0;
  auto scale_of = [&](const char* c) { return tuned_scale.count(c) ? tuned_scale.at(c) : 0.5; };
  for (const char* c : cases) runs.push_back(make_deployment_run("dt" + std::to_string(n++), c, "tu0001", scale_of(c), rows));
  for (const auto& c : held_out) runs.push_back(make_deployment_run("dt" + std::to_string(n++), c, "tu0001", held_out_tuned_scale, rows));
  for (const char* c : cases) runs.push_back(make_deployment_run("dh" + std::to_string(n++), c, "", 1.0, rows));
  for (const auto& c : held_out) runs.push_back(make_deployment_run("dh" + std::to_string(n++), c, "", 1.0, rows));
  return runs;
}

}  // namespace pneuforce::reports::testing
