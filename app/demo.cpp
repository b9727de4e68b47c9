#include "demo.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>

#include "child_process.hpp"
#include "command.hpp"
#include "pneuforce/controller/config.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/tune/presets.hpp"
#include "pneuforce/workflow/experiment.hpp"
#include "progress.hpp"

namespace pneuforce::app {

double ParameterCheck::error_pct() const { return truth != 0.0 ? 100.0 * (estimate / truth - 1.0) : 0.0; }
bool ParameterCheck::covered() const {
  return std::isfinite(ci_low) && std::isfinite(ci_high) && ci_low <= truth && truth <= ci_high;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

nlohmann::json run_stage(const std::vector<std::string>& args, const std::string& what) {
  const ChildResult r = run_self(args);
  if (r.exit_code != 0)
    throw CommandFailed(r.exit_code, "demo: " + what + " failed (exit " + std::to_string(r.exit_code) +
                                         "); the runs made so far stay in the database");
  auto doc = nlohmann::json::parse(r.out, nullptr, false);
  if (doc.is_discarded()) throw CommandFailed(1, "demo: " + what + " printed no JSON result");
  return doc;
}

std::string id_of(const nlohmann::json& doc) {
  for (const char* key : {"run_id", "id"})
    if (doc.is_object() && doc.contains(key) && doc[key].is_string()) return doc[key].get<std::string>();
  throw CommandFailed(1, "demo: a stage's JSON result names no run id");
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  if (!f) throw CommandFailed(1, "demo: cannot write " + path);
}

double number_or_nan(const nlohmann::json& v) { return v.is_number() ? v.get<double>() : kNaN; }

// The identified parameters against the rig's truth, from identify's JSON record.
std::vector<ParameterCheck> check_parameters(const nlohmann::json& record, const plant::Params& truth) {
  std::vector<ParameterCheck> out;
  for (const auto& p : record.value("parameters", nlohmann::json::array())) {
    const auto id = plant::find_param(p.value("name", ""));
    if (!id) continue;
    ParameterCheck c{p.value("name", ""),    p.value("unit", ""), truth[*id], p.value("estimate", 0.0), kNaN, kNaN,
                     p.value("fixed", false)};
    if (p.contains("ci95") && p["ci95"].is_array() && p["ci95"].size() == 2) {
      c.ci_low = number_or_nan(p["ci95"][0]);
      c.ci_high = number_or_nan(p["ci95"][1]);
    }
    out.push_back(c);
  }
  return out;
}

// The run-wide metrics of a tuning (improvement in and out of sample, on the model).
void read_tuning_metrics(const std::string& db_path, Tuning* t) {
  t->improvement_pct = t->holdout_improvement_pct = t->holdout_cost = kNaN;
  auto store = db::Store::open(db_path);
  for (const auto& m : store->metrics(t->run_id)) {
    if (!m.scenario.empty()) continue;
    if (m.key == "improvement_pct") t->improvement_pct = m.value;
    if (m.key == "holdout_improvement_pct") t->holdout_improvement_pct = m.value;
    if (m.key == "cost.holdout.tuned") t->holdout_cost = m.value;
  }
}

struct PresetRow {
  tune::Preset preset;
  const char* label;
};
// In the order they are tuned: the SMFC last, warm-started from the three tuned baselines.
constexpr PresetRow kTuned[] = {{tune::Preset::pi, "PI+eq"},
                                {tune::Preset::smc, "SMC+eq"},
                                {tune::Preset::model_based_smc, "MB-SMC"},
                                {tune::Preset::smfc, "SMFC+eq"}};
constexpr const char* kHandSet = "hand-set SMFC";

double sum_of(const Deployment& d, const std::vector<std::string>& cases, const char* metric) {
  double s = 0.0;
  for (const auto& c : cases) s += d.by_scenario.at(c)["metrics"].value(metric, kNaN);
  return s;
}

std::vector<Headline> headline_of(const DemoResult& r) {
  std::vector<Headline> out;
  const Deployment& reference = r.deployments.back();
  const double ref_out = sum_of(reference, r.held_out, "iae_ns");
  for (std::size_t i = 0; i < r.deployments.size(); ++i) {
    const Deployment& d = r.deployments[i];
    Headline h;
    h.label = d.label;
    h.in_iae_ns = sum_of(d, r.scenarios, "iae_ns");
    h.in_rmse_n = sum_of(d, r.scenarios, "rmse_n") / static_cast<double>(r.scenarios.size());
    h.out_iae_ns = sum_of(d, r.held_out, "iae_ns");
    h.out_rmse_n = sum_of(d, r.held_out, "rmse_n") / static_cast<double>(r.held_out.size());
    h.tuned_in_pct = i < r.tunings.size() ? r.tunings[i].improvement_pct : kNaN;
    h.tuned_out_pct = i < r.tunings.size() ? r.tunings[i].holdout_improvement_pct : kNaN;
    h.vs_default_out_pct = ref_out > 0.0 ? 100.0 * (h.out_iae_ns / ref_out - 1.0) : kNaN;
    out.push_back(h);
  }
  return out;
}

// The tunings' own held-out costs (model) against the rig's held-out sums, tuned rows only.
tune::RankAgreement model_vs_rig_of(const DemoResult& r) {
  std::vector<double> model, rig;
  for (std::size_t i = 0; i < r.tunings.size() && i < r.headline.size(); ++i) {
    model.push_back(r.tunings[i].holdout_cost);
    rig.push_back(r.headline[i].out_iae_ns);
  }
  return tune::rank_agreement(model, rig);
}

// What won (the lowest held-out summed IAE: out of sample is what a user gets) and where it
// lost (every case, in sample or held out, where another controller had a lower IAE).
std::string verdict_of(const DemoResult& r) {
  const auto best = std::min_element(r.headline.begin(), r.headline.end(),
                                     [](const Headline& a, const Headline& b) { return a.out_iae_ns < b.out_iae_ns; });
  const std::size_t w = static_cast<std::size_t>(best - r.headline.begin());
  const Deployment& winner = r.deployments[w];
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%s won: held-out summed IAE %.4g N s (%+.0f %% against the hand-set default SMFC), in sample %.4g N s",
                best->label.c_str(), best->out_iae_ns, best->vs_default_out_pct, best->in_iae_ns);
  std::string text = buf, losses;
  int lost = 0;
  std::vector<std::string> all = r.scenarios;
  all.insert(all.end(), r.held_out.begin(), r.held_out.end());
  for (const auto& c : all) {
    const double mine = winner.by_scenario.at(c)["metrics"].value("iae_ns", kNaN);
    std::size_t arg = w;
    double low = mine;
    for (std::size_t k = 0; k < r.deployments.size(); ++k) {
      const double v = r.deployments[k].by_scenario.at(c)["metrics"].value("iae_ns", kNaN);
      if (v < low) low = v, arg = k;
    }
    if (arg == w) continue;
    ++lost;
    std::snprintf(buf, sizeof buf, "%s%s to %s (%.3g vs %.3g N s)", losses.empty() ? "" : "; ", c.c_str(),
                  r.deployments[arg].label.c_str(), low, mine);
    losses += buf;
  }
  std::snprintf(buf, sizeof buf, "; it lost %d of %zu cases", lost, all.size());
  text += lost ? std::string(buf) + ": " + losses + "." : "; it had the lowest IAE in every case.";
  return text;
}

}  // namespace

namespace {

// One demo run: each stage a method, in the order run() calls them; the progress line, the
// stage counter and the common arguments shared.
class DemoRun {
 public:
  explicit DemoRun(const DemoOptions& o)
      : o_(o), truth_(workflow::parse_sim_rig(o.rig, "--rig")), progress_(stage_list(o), o.quiet), seed_(o.seed) {
    result_.rig = o.rig;
  }

  DemoResult run() {
    mkdir(o_.out_dir.c_str(), 0755);
    for (const auto& design : o_.designs) result_.estimation.push_back(experiment(design));
    result_.validation = experiment(o_.validation_design);
    const plant::Params model = identify();
    for (const auto& row : kTuned) tune_preset(row, model);
    result_.deployments.push_back({kHandSet, "smfc", {}});
    const std::vector<std::string> deployment_ids = deploy_all();
    result_.headline = headline_of(result_);
    result_.model_vs_rig = model_vs_rig_of(result_);
    result_.verdict = verdict_of(result_);
    report(deployment_ids);
    result_.elapsed_s = progress_.elapsed_s();
    return result_;
  }

 private:
  static std::vector<std::pair<std::string, double>> stage_list(const DemoOptions& o) {
    std::vector<std::pair<std::string, double>> stages;
    for (const auto& [design, payload] : o.designs) stages.push_back({"experiment " + design, 1.0});
    stages.push_back({"experiment " + o.validation_design.first + " (validation)", 1.0});
    stages.push_back({"identify", 6.0});
    for (const auto& t : kTuned) stages.push_back({std::string("tune ") + t.label, 8.0});
    stages.push_back({"deploy", 4.0});
    stages.push_back({"report", 1.0});
    return stages;
  }

  std::vector<std::string> with(std::vector<std::string> args) const {
    args.insert(args.end(), {"--db", o_.db, "--json", "--quiet"});
    return args;
  }

  std::string experiment(const std::pair<std::string, double>& design) {
    char detail[160];
    std::snprintf(detail, sizeof detail, "%s, %g s, payload %g kg on %s", design.first.c_str(), o_.experiment_s,
                  design.second, o_.rig.c_str());
    progress_.begin(stage_, detail);
    const auto doc = run_stage(
        with({"experiment", "--rig", o_.rig, "--design", design.first, "--duration", std::to_string(o_.experiment_s),
              "--payload", std::to_string(design.second), "--seed", std::to_string(seed_++)}),
        "experiment " + design.first);
    progress_.end("run " + id_of(doc));
    ++stage_;
    return id_of(doc);
  }

  // The valve's lag and deadband are stated as known (a datasheet's values); the spec's
  // identified-by-default set is free, starting at the built-in values.
  plant::Params identify() {
    progress_.begin(stage_, std::to_string(result_.estimation.size()) + " logs, validated on " + result_.validation);
    const std::string identify_config = o_.out_dir + "/identify.toml";
    write_text(identify_config,
               "# The demo's identification: the valve's lag and deadband known, the rest as the "
               "defaults.\n[parameters]\nvalve_lag_s = " +
                   controller::exact_double(truth_[plant::ParamId::valve_lag_s]) +
                   "\nvalve_deadband = " + controller::exact_double(truth_[plant::ParamId::valve_deadband]) + "\n");
    std::vector<std::string> identify_args = {"identify"};
    identify_args.insert(identify_args.end(), result_.estimation.begin(), result_.estimation.end());
    identify_args.insert(identify_args.end(), {"--validate", result_.validation, "--config", identify_config, "--out",
                                               o_.out_dir + "/plant.toml"});
    const auto identified = run_stage(with(identify_args), "identify");
    result_.identification = id_of(identified);
    result_.parameters = check_parameters(identified, truth_);
    const plant::Params model = plant::load_params_toml(o_.out_dir + "/plant.toml", plant::simulated_rig_params());
    progress_.end("run " + result_.identification + ", parameters in " + o_.out_dir + "/plant.toml");
    ++stage_;
    return model;
  }

  // One preset tuned on the identified model; the SMFC warm-started from the tunings before it.
  void tune_preset(const PresetRow& row, const plant::Params& model) {
    const std::string name = tune::to_string(row.preset);
    progress_.begin(stage_,
                    (o_.budget > 0 ? "budget " + std::to_string(o_.budget) + ", one search" : "tune's default budget") +
                        " on the identified model, with equivalent control");
    const tune::TunePreset preset = tune::make_preset(row.preset, model, true);
    const std::string start = o_.out_dir + "/start-" + name + ".toml", config = o_.out_dir + "/tune-" + name + ".toml";
    write_text(start, controller::controller_config_to_toml(preset.start));
    write_text(config, std::string("# what is tuned for the ") + name +
                           " preset (tune/presets.hpp)\n[parameters]\nsmc_alpha = " +
                           (preset.parameters.smc_alpha ? "true" : "false") +
                           "\nfixed_gains = " + (preset.parameters.fixed_gains ? "true" : "false") + "\n");
    std::vector<std::string> args = {"tune", "--plant", result_.identification, "--start", start, "--config", config};
    args.insert(args.end(), {"--seed", std::to_string(o_.seed), "--out", o_.out_dir + "/tuned-" + name});
    // A budget of its own is one search; the default is tune's (three restarts share it).
    if (o_.budget > 0) args.insert(args.end(), {"--budget", std::to_string(o_.budget), "--restarts", "1"});
    if (!o_.global_algorithm.empty()) args.insert(args.end(), {"--global", o_.global_algorithm});
    // The demo's rig is simulated, so its sensor noise is known: tune with it (docs/tuning.md).
    args.push_back("--noise");
    if (row.preset == tune::Preset::smfc)
      for (const auto& done : result_.tunings)
        args.insert(args.end(), {"--warm-start", o_.out_dir + "/tuned-" + done.preset + ".toml"});
    const auto doc = run_stage(with(args), "tune " + name);
    Tuning t{row.label, name, id_of(doc), doc.value("start_cost", 0.0),  doc.value("best_cost", 0.0),
             0.0,       0.0,  0.0,        doc.value("evaluations", 0LL), doc.value("termination", "")};
    read_tuning_metrics(o_.db, &t);
    result_.tunings.push_back(t);
    result_.deployments.push_back({row.label, t.run_id, {}});
    char outcome[200];
    std::snprintf(outcome, sizeof outcome, "run %s, cost %.4g -> %.4g (%s, %lld evaluations)", t.run_id.c_str(),
                  t.start_cost, t.best_cost, t.termination.c_str(), t.evaluations);
    progress_.end(outcome);
    ++stage_;
  }

  // Every controller on the six reference cases and the held-out ones; the deployment run ids.
  std::vector<std::string> deploy_all() {
    progress_.begin(stage_, std::to_string(result_.deployments.size()) + " controllers x (6 reference + " +
                                std::to_string(o_.held_out.size()) + " held-out cases) on " + o_.rig);
    std::vector<std::string> deployment_ids;
    for (auto& d : result_.deployments) {
      std::vector<std::string> args = {"deploy", "--controller", d.source,     "--rig", o_.rig,
                                       "--pace", "fast",         "--scenario", "all"};
      for (const auto& h : o_.held_out) args.insert(args.end(), {"--scenario", h});
      const auto doc = run_stage(with(args), "deploy " + d.label);
      for (const auto& summary : doc) {
        const std::string scenario = summary.value("scenario", "");
        const bool held = std::find(o_.held_out.begin(), o_.held_out.end(), scenario) != o_.held_out.end();
        auto& list = held ? result_.held_out : result_.scenarios;
        if (std::find(list.begin(), list.end(), scenario) == list.end()) list.push_back(scenario);
        d.by_scenario[scenario] = summary;
        deployment_ids.push_back(summary.value("run_id", ""));
        if (summary.value("status", "") != "finished")
          throw CommandFailed(1, "demo: deployment of " + d.label + " on " + scenario + " ended " +
                                     summary.value("status", "") + ": " + summary.value("reason", ""));
      }
    }
    if (result_.held_out.size() != o_.held_out.size() || result_.scenarios.empty())
      throw CommandFailed(1, "demo: deploy did not run every reference and held-out case");
    progress_.end(std::to_string(deployment_ids.size()) + " deployment runs");
    ++stage_;
    return deployment_ids;
  }

  // The whole chain on one page: the identification, the tunings, then the deployments. 50
  // deployments at the report's default 2,400 points per trace make 12 MB; 1,200 (600
  // min/max buckets, about one per pixel of a chart) keep the page under 8 MB and the peaks.
  void report(const std::vector<std::string>& deployment_ids) {
    progress_.begin(stage_, "HTML");
    result_.report_path = o_.out_dir + "/report.html";
    std::vector<std::string> report_args = {"report", result_.identification, "--max-points", "1200"};
    for (const auto& t : result_.tunings) report_args.push_back(t.run_id);
    report_args.insert(report_args.end(), deployment_ids.begin(), deployment_ids.end());
    report_args.insert(report_args.end(), {"--out", result_.report_path});
    run_stage(with(report_args), "report");
    progress_.end(result_.report_path);
  }

  const DemoOptions& o_;
  const plant::Params truth_;
  StageProgress progress_;
  std::size_t stage_ = 0;
  std::uint64_t seed_;
  DemoResult result_;
};

}  // namespace

DemoResult run_demo(const DemoOptions& o) { return DemoRun(o).run(); }

}  // namespace pneuforce::app
