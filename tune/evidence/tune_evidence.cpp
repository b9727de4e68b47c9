// The tuning evidence of docs/tuning.md ("Evidence"), from one command:
//   build/tune/tune_evidence [--plant tests/data/lab_rig.toml] [--model FILE.toml]
//                            [--budget 3000] [--threads 2] [--compare-aggregates 1]
//                            [--common-baseline 0|1] [--reference-eq 0|1] [--tune-noisy 0|1] [--rounds 1|2]
//                            [--validation 0|1] [--validation-only 0|1] [--aggregate mean|regret|soft_max|geometric]
//                            [--per-case 1] [--per-case-gains-only 1] [--per-reference 1]
//                            [--tune-seed 7] [--restarts 1] [--noise-draws 1]
//                            [--judge-draws 1] [--xtol-rel 0] [--polish-min-gain 0]
//                            [--soft-max-temperature 0.05] [--soft-max-mean-weight 0]
//                            [--smfc-breakpoints 1|0] [--objective-extra NAME,NAME] [--out-dir DIR]
//                            [--share-valves 1|0] [--damping 1|0]
//                            [--deadband-inverse equivalent|total] [--equivalent 1|0] [--tune-beta 0|1]
//                            [--tuner-input paper|reference_rate] [--tuner-scale-nps 500]
//                            [--rate-tuners c1,alpha1,alpha2,lambda] [--rate-schedule 1]
//                            [--pareto-stage 1|0] [--pareto-regret-weight 10]
//                            [--pareto-budget 0|N|-1] [--pareto-aggregate regret] [--pareto-against-warm 0|1]
// tunes PI, SMC, the model-based SMC, the SMFC and the fixed-gain SMFC (all with equivalent
// control built on the model; with --equivalent 0 all but the model-based SMC feedback only) on
// the model at the same budget and objective, the SMFC
// warm-started from the tuned baselines, then runs every controller and the hand-set defaults
// on the simulated rig (the truth: --plant, with sensor noise and converters) on the six
// reference cases and the held-out set, and prints the tables and the bars as Markdown.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/controller/fuzzy_tuner.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/tune/objective.hpp"
#include "pneuforce/tune/presets.hpp"
#include "pneuforce/tune/rank_agreement.hpp"
#include "pneuforce/tune/tune.hpp"
#include "pneuforce/workflow/tune.hpp"

namespace {

using namespace pneuforce;
using tune::Preset;

struct Entry {
  std::string name;
  controller::ControllerConfig config;
  std::vector<tune::EpisodeScore> in_sample, held_out;  // on the truth, means over the judging draws
  const tune::TuneResult* tuning = nullptr;
  std::vector<double> in_sample_sums, held_out_sums;  // summed IAE of each judging draw
};

// Noise realisations every controller is judged on (--judge-draws): each case's metrics are their
// mean. Draw 0 is seed 1's noise, what a single judging run always had.
int judge_draws = 1;

// The simulated rig (noise, 12-bit converters, valve deadband and lag) with judge_draws noise
// realisations from seed 1: each case's metrics their mean, and every draw's episodes.
tune::Evaluation judged(const plant::Params& truth, const controller::ControllerConfig& c,
                        const std::vector<sim::Scenario>& scenarios, int threads) {
  tune::ObjectiveOptions o;
  o.scenarios = scenarios;
  o.rig = tune::RigMode::noisy;
  o.seed = 1;
  o.noise_draws = judge_draws;
  o.threads = threads;
  o.normalisation = tune::Normalisation::range_duration;
  tune::Objective objective({tune::PlantVariant{"truth", truth, 0.0}}, o);
  return objective.evaluate(c);
}

std::vector<tune::EpisodeScore> on_truth(const plant::Params& truth, const controller::ControllerConfig& c,
                                         const std::vector<sim::Scenario>& scenarios, int threads) {
  return judged(truth, c, scenarios, threads).episodes;
}

double sum_iae(const std::vector<tune::EpisodeScore>& e) {
  double s = 0.0;
  for (const auto& x : e) s += x.metrics.iae_ns;
  return s;
}

// The summed IAE of each judging draw (Evaluation::draws: draw-major, one block of episodes per draw).
std::vector<double> sums_per_draw(const tune::Evaluation& ev) {
  std::vector<double> sums;
  const std::size_t n = ev.episodes.size();
  for (std::size_t d = 0; n > 0 && (d + 1) * n <= ev.draws.size(); ++d) {
    double s = 0.0;
    for (std::size_t i = 0; i < n; ++i) s += ev.draws[d * n + i].metrics.iae_ns;
    sums.push_back(s);
  }
  return sums;
}

// Mean and standard error of the mean.
std::pair<double, double> mean_se(const std::vector<double>& x) {
  const double n = static_cast<double>(x.size());
  double m = 0.0, v = 0.0;
  for (double a : x) m += a / n;
  for (double a : x) v += (a - m) * (a - m);
  return {m, x.size() > 1 ? std::sqrt(v / (n - 1.0) / n) : 0.0};
}

// Mean and standard error of a - b over the draws both were judged on (the same noise in both).
std::pair<double, double> paired_difference(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> diff;
  for (std::size_t d = 0; d < a.size() && d < b.size(); ++d) diff.push_back(a[d] - b[d]);
  return mean_se(diff);
}

// Held-out sums over the judging draws: each controller's mean and its standard error, and the
// tuned SMFC's paired difference to each tuned controller (the same noise in both, so the
// difference's error is smaller than either sum's).
void judged_sums(const std::vector<Entry>& entries) {
  if (entries.back().held_out_sums.size() < 2) return;
  const Entry& smfc = entries.back();
  std::printf("\n#### Held out over %zu noise draws: summed IAE (N s), mean +- standard error\n\n",
              smfc.held_out_sums.size());
  std::printf("| controller | summed IAE | tuned SMFC minus it (paired) |\n|---|---|---|\n");
  for (const auto& e : entries) {
    const auto [m, se] = mean_se(e.held_out_sums);
    const auto [dm, dse] = paired_difference(smfc.held_out_sums, e.held_out_sums);
    if (&e == &smfc)
      std::printf("| %s | %.1f +- %.1f | - |\n", e.name.c_str(), m, se);
    else
      std::printf("| %s | %.1f +- %.1f | %+.1f +- %.1f |\n", e.name.c_str(), m, se, dm, dse);
  }
}

// Whether the tuning's own held-out cost (on the identified model, at the tuning's noise) ranks
// the tuned controllers as the simulated rig's held-out sums do (tune::rank_agreement).
void prediction(const std::vector<Entry>& entries) {
  std::vector<double> model, rig;
  for (const auto& e : entries)
    if (e.tuning) {
      model.push_back(e.tuning->summary.holdout_cost);
      rig.push_back(e.held_out_sums.empty() ? sum_iae(e.held_out) : mean_se(e.held_out_sums).first);
    }
  if (model.size() < 2) return;
  const tune::RankAgreement a = tune::rank_agreement(model, rig);
  if (a.model_lowest == tune::RankAgreement::npos || a.rig_lowest == tune::RankAgreement::npos) return;
  std::printf("\n#### The tuning's held-out cost (model) against the rig's held-out sums\n\n");
  std::printf(
      "- pairs of tuned controllers ordered alike: %d, opposite: %d (pairs within %.2f N s on the rig left out)\n",
      a.alike, a.opposite, tune::kRigTieNs);
  const double picked = rig[a.model_lowest], rig_best = rig[a.rig_lowest];
  std::printf("- the model's lowest held-out cost is the rig's lowest held-out sum: %s (%.1f against %.1f N s)\n",
              picked <= rig_best + tune::kRigTieNs ? "yes" : "no", picked, rig_best);
}

void table(const char* title, const std::vector<Entry>& entries, bool held_out) {
  std::printf("\n#### %s: IAE (N s) on the simulated rig\n\n| controller |", title);
  const auto& first = held_out ? entries[0].held_out : entries[0].in_sample;
  for (const auto& e : first) std::printf(" %s |", e.scenario.c_str());
  std::printf(" sum |\n|---|");
  for (std::size_t i = 0; i <= first.size(); ++i) std::printf("---|");
  std::printf("\n");
  for (const auto& en : entries) {
    const auto& ep = held_out ? en.held_out : en.in_sample;
    std::printf("| %s |", en.name.c_str());
    for (const auto& e : ep) std::printf(" %.2f%s |", e.metrics.iae_ns, e.ok ? "" : " (failed)");
    std::printf(" %.1f |\n", sum_iae(ep));
  }
  std::printf("\nRMSE (N):\n\n| controller |");
  for (const auto& e : first) std::printf(" %s |", e.scenario.c_str());
  std::printf("\n|---|");
  for (std::size_t i = 0; i < first.size(); ++i) std::printf("---|");
  std::printf("\n");
  for (const auto& en : entries) {
    const auto& ep = held_out ? en.held_out : en.in_sample;
    std::printf("| %s |", en.name.c_str());
    for (const auto& e : ep) std::printf(" %.2f |", e.metrics.rmse_n);
    std::printf("\n");
  }
}

// The SMFC's four fuzzy systems of valve 1, in the order of kSystemNames.
const char* const kSystemNames[4] = {"c1", "alpha1", "alpha2", "lambda"};
std::array<const controller::FuzzySystemConfig*, 4> valve1_systems(const controller::ControllerConfig& c) {
  return {&c.smfc.c1, &c.smfc.valve[0].alpha1, &c.smfc.valve[0].alpha2, &c.smfc.valve[0].lambda};
}

void memberships(const controller::ControllerConfig& before, const controller::ControllerConfig& after) {
  std::printf("\n#### SMFC memberships before -> after (valve 1; input scale, breakpoints, gain range)\n\n");
  std::printf(
      "| system | input_scale | in_b1 | in_b2 | out_b1 | out_b2 | gain_min | gain_max "
      "|\n|---|---|---|---|---|---|---|---|\n");
  const auto b = valve1_systems(before);
  const auto a = valve1_systems(after);
  for (int i = 0; i < 4; ++i)
    std::printf(
        "| %s | %.4g -> %.4g | %.3f -> %.3f | %.3f -> %.3f | %.3f -> %.3f | %.3f -> %.3f | %.4g -> %.4g | %.4g -> %.4g "
        "|\n",
        kSystemNames[i], b[i]->input_scale, a[i]->input_scale, b[i]->in_b1, a[i]->in_b1, b[i]->in_b2, a[i]->in_b2,
        b[i]->out_b1, a[i]->out_b1, b[i]->out_b2, a[i]->out_b2, b[i]->gain_min, a[i]->gain_min, b[i]->gain_max,
        a[i]->gain_max);
  std::printf("\neps %.4g -> %.4g\n", before.smfc.eps, after.smfc.eps);
}

// What the tuned breakpoints do: the tuned SMFC again with some of its membership breakpoints put
// back to the uniform partition (1/3, 2/3) and everything else kept, judged on the same noise
// draws as the tuned SMFC itself, so each difference is paired. A breakpoint that moved where it
// pays costs IAE when it is put back; one that moved where nothing depends on it costs nothing.
// Calls f on every fuzzy system of the SMFC whose bit is set in `systems` (bit k: c1, alpha1,
// alpha2, lambda), both valves' for the valve systems.
template <typename F>
void for_each_system(controller::SmfcConfig& c, unsigned systems, F f) {
  if (systems & 1u) f(c.c1);
  for (controller::ValveTunerConfig& v : c.valve) {
    if (systems & 2u) f(v.alpha1);
    if (systems & 4u) f(v.alpha2);
    if (systems & 8u) f(v.lambda);
  }
}

// inputs / outputs: which partitions go back to 1/3, 2/3.
controller::ControllerConfig uniform_breakpoints(controller::ControllerConfig c, unsigned systems, bool inputs,
                                                 bool outputs) {
  for_each_system(c.smfc, systems, [&](controller::FuzzySystemConfig& f) {
    if (inputs) f.in_b1 = 1.0 / 3.0, f.in_b2 = 2.0 / 3.0;
    if (outputs) f.out_b1 = 1.0 / 3.0, f.out_b2 = 2.0 / 3.0;
  });
  return c;
}

// The tuned schedules of valve 1: each system's gain at inputs across its scale, with the tuned
// breakpoints and with the same scale and range but uniform breakpoints (1/3, 2/3), so the
// difference is what the breakpoints' move does to the gain.
void schedules(const controller::ControllerConfig& tuned) {
  const double z[] = {0.0, 0.05, 0.1, 0.2, 0.35, 0.5, 0.75, 1.0};
  std::printf(
      "\n#### The tuned schedules (valve 1): gain at input z x input_scale, tuned breakpoints / uniform "
      "breakpoints\n\n| system | input_scale |");
  for (double x : z) std::printf(" z = %.2f |", x);
  std::printf("\n|---|---|");
  for (std::size_t i = 0; i < std::size(z); ++i) std::printf("---|");
  std::printf("\n");
  const controller::ControllerConfig uniform = uniform_breakpoints(tuned, 0xfu, true, true);
  const auto t = valve1_systems(tuned);
  const auto u = valve1_systems(uniform);
  for (int i = 0; i < 4; ++i) {
    const controller::FuzzyGainTuner a(*t[i]), b(*u[i]);
    std::printf("| %s | %.4g |", kSystemNames[i], t[i]->input_scale);
    for (double x : z) {
      const double input = x * t[i]->input_scale;
      std::printf(" %.4g / %.4g |", a.gain(input), b.gain(input));
    }
    std::printf("\n");
  }
}

controller::ControllerConfig closed_ranges(controller::ControllerConfig c) {
  for_each_system(c.smfc, 0xfu,
                  [](controller::FuzzySystemConfig& f) { f.gain_min = f.gain_max = 0.5 * (f.gain_min + f.gain_max); });
  return c;
}

void breakpoint_ablation(const plant::Params& truth, const Entry& tuned, const std::vector<sim::Scenario>& in_sample,
                         const std::vector<sim::Scenario>& held_out, int threads) {
  const controller::ControllerConfig& t = tuned.config;
  // The last row closes every gain range at its midpoint, the fuzzy systems then constant: what
  // the breakpoints can do is bounded by what the schedule they shape does.
  const std::pair<const char*, controller::ControllerConfig> variants[] = {
      {"every breakpoint uniform", uniform_breakpoints(t, 0xfu, true, true)},
      {"input partitions uniform", uniform_breakpoints(t, 0xfu, true, false)},
      {"output partitions uniform", uniform_breakpoints(t, 0xfu, false, true)},
      {"c1's uniform", uniform_breakpoints(t, 1u, true, true)},
      {"alpha1's uniform", uniform_breakpoints(t, 2u, true, true)},
      {"alpha2's uniform", uniform_breakpoints(t, 4u, true, true)},
      {"lambda's uniform", uniform_breakpoints(t, 8u, true, true)},
      {"every gain range closed at its midpoint (no adaptation)", closed_ranges(t)}};
  std::printf(
      "\n#### What the tuned breakpoints do: the tuned SMFC with breakpoints put back to 1/3, 2/3\n\n"
      "Summed IAE (N s) on the simulated rig over the judging draws; change against the tuned SMFC, paired "
      "(mean +- standard error over the draws; positive: the tuned breakpoints pay).\n\n"
      "| variant | in sample | change | held out | change |\n|---|---|---|---|---|\n");
  const auto [mi, mise] = mean_se(tuned.in_sample_sums);
  const auto [mo, mose] = mean_se(tuned.held_out_sums);
  std::printf("| tuned SMFC as tuned | %.1f +- %.1f | - | %.1f +- %.1f | - |\n", mi, mise, mo, mose);
  for (const auto& [name, c] : variants) {
    const std::vector<double> in = sums_per_draw(judged(truth, c, in_sample, threads));
    const std::vector<double> out = sums_per_draw(judged(truth, c, held_out, threads));
    const auto [a, ase] = mean_se(in);
    const auto [da, dase] = paired_difference(in, tuned.in_sample_sums);
    const auto [b, bse] = mean_se(out);
    const auto [db, dbse] = paired_difference(out, tuned.held_out_sums);
    std::printf("| %s | %.1f +- %.1f | %+.2f +- %.2f | %.1f +- %.1f | %+.2f +- %.2f |\n", name, a, ase, da, dase, b,
                bse, db, dbse);
  }
}

// The objective's case aggregates side by side: the SMFC with equivalent control tuned from the
// hand-set start (no warm starts: the objective alone decides) at the same budget with mean,
// regret and soft_max; per-case IAE on the truth, in sample and held out.
int compare_aggregates(const plant::Params& truth, const plant::Params& model, long long budget, int threads) {
  const auto in_sample = sim::reference_scenarios();
  const auto held_out = tune::default_holdout_scenarios();
  std::vector<Entry> entries;
  const tune::TunePreset pr = tune::make_preset(Preset::smfc, model, true);
  entries.push_back({"start (hand-set SMFC + eq)", pr.start, {}, {}, nullptr, {}, {}});
  std::vector<tune::TuneResult> results;
  results.reserve(3);
  for (tune::CaseAggregate a :
       {tune::CaseAggregate::mean, tune::CaseAggregate::regret, tune::CaseAggregate::soft_max}) {
    tune::TuneOptions o;
    o.start = pr.start;
    o.parameters = pr.parameters;
    o.budget = budget;
    o.objective.threads = threads;
    o.objective.case_aggregate = a;
    results.push_back(tune::tune(model, o));
    std::fprintf(stderr, "%s: %s\n", tune::to_string(a), results.back().summary.BriefReport().c_str());
    entries.push_back(
        {std::string("tuned with ") + tune::to_string(a), results.back().best, {}, {}, &results.back(), {}, {}});
  }
  for (auto& e : entries) {
    e.in_sample = on_truth(truth, e.config, in_sample, threads);
    e.held_out = on_truth(truth, e.config, held_out, threads);
  }
  std::printf("### Case aggregates compared: SMFC + eq from the hand-set start, budget %lld\n", budget);
  table("In sample", entries, false);
  table("Held out", entries, true);
  std::printf(
      "\n| aggregate | in-sample cases worse than the start | held-out cases worse than the start |\n|---|---|---|\n");
  for (std::size_t i = 1; i < entries.size(); ++i) {
    int worse_in = 0, worse_out = 0;
    for (std::size_t k = 0; k < entries[i].in_sample.size(); ++k)
      worse_in += entries[i].in_sample[k].metrics.iae_ns > entries[0].in_sample[k].metrics.iae_ns;
    for (std::size_t k = 0; k < entries[i].held_out.size(); ++k)
      worse_out += entries[i].held_out[k].metrics.iae_ns > entries[0].held_out[k].metrics.iae_ns;
    std::printf("| %s | %d of 6 | %d of 4 |\n", entries[i].name.c_str(), worse_in, worse_out);
  }
  return 0;
}

// The run's options (the defaults are the documented evidence run, docs/tuning.md; each switch
// is an ablation).
struct EvidenceOptions {
  std::string plant_file = "tests/data/lab_rig.toml", model_file;
  long long budget = 3000;  // TuneOptions' default
  int threads = 2;
  bool aggregates = false;
  bool common_baseline = true;   // every controller's case ratios against the hand-set SMFC + eq
  bool reference_eq = true;      // every term normalised by the hand-set SMFC + eq's same term
  int rounds = 1;                // 2: again from each result, against the per-case best of round 1
  bool validation = true;        // candidates chosen on the default validation set (pneuforce tune's default)
  bool tune_noisy = true;        // tune with the rig's noise and converters (seed 7; judged with seed 1)
  bool validation_only = false;  // candidates scored on the validation cases alone
  bool train_extra = false;      // the validation cases join the objective instead of choosing
  std::vector<sim::Scenario> objective_extra;  // cases the objective has besides the six
  std::uint64_t tune_seed = 7;                 // the noise of the tuning objective (the judging seed is 1)
  int noise_draws = 1;                         // noise realisations per evaluation of the tuning objective
  int restarts = 3;                            // independent searches per controller (pneuforce tune's default)
  bool per_case = false;                       // also: the SMC tuned on each case alone (what one gain set costs)
  bool per_case_gains_only = false;            // there: only c1, alpha1, alpha2, lambda (what the SMFC schedules)
  bool per_reference = false;                  // there: the cases of one reference tuned together (payloads apart)
  bool smfc_breakpoints = true;                // 0: the SMFC's breakpoints stay uniform (an ablation of tuning them)
  bool share_valves = true;  // 0: both SMFCs tune valve 2's systems apart from valve 1's (the paper's per-valve gains)
  tune::CaseAggregate aggregate = tune::ObjectiveOptions{}.case_aggregate;
  double soft_max_temperature = 0.05;  // ObjectiveOptions' default (a literal, as below)
  double soft_max_mean_weight = 0.0;   // ObjectiveOptions' default
  // The local searches' stopping rule, TuneOptions' defaults (0: by the rig). Literals, not
  // TuneOptions{}.xtol_rel: cppcheck reads that temporary as uninitialised (legacyUninitvar).
  double xtol_rel = 0.0;
  double polish_min_gain = 0.0;
  bool pareto_stage = true;     // TuneOptions::pareto_stage for every controller, as pneuforce tune
  long long pareto_budget = 0;  // a Pareto round for every controller from its result (regret against itself); < 0:
                                // what round 1 left of --budget
  double pareto_regret_weight = 10.0;                                  // the Pareto round's regret weight
  tune::CaseAggregate pareto_aggregate = tune::CaseAggregate::regret;  // soft_max: a plain second round (ablation)
  bool pareto_against_warm = false;  // 1: that round's yardstick is the per-case best of the result and its warm starts
  bool tune_beta = false;  // 1: the SMC's and the SMFCs' beta ratios tuned too (the PI and model-based SMC have none)
  bool damping = true;     // 0: the active damping stays off (the controllers of before it)
  bool equivalent = true;  // 0: PI, SMC and the SMFCs feedback only (the model-based SMC keeps its model)
  controller::DeadbandInverse deadband_inverse = controller::DeadbandInverse::equivalent;  // of every tuned start
  std::string out_dir;  // every tuned controller written to DIR/<preset>.toml (empty: none)
  // reference_rate: the SMFC's four tuners schedule on |dFr/dt|, from this input scale.
  controller::TunerInput tuner_input = controller::TunerInput::paper;
  double tuner_scale_nps = 500.0;
  bool rate_schedule = false;  // the SMFC's eps and damping scheduled on the reference's filtered rate
  std::vector<std::string> rate_tuners = {"c1", "alpha1", "alpha2", "lambda"};  // the tuners it applies to
};

// A case aggregate's name into `out`; false (after one line on stderr) for an unknown one.
bool aggregate_option(const char* option, const char* value, tune::CaseAggregate& out) {
  const auto a = tune::parse_case_aggregate(value);
  if (!a) {
    std::fprintf(stderr, "%s: expected mean, regret, soft_max or geometric, got %s\n", option, value);
    return false;
  }
  out = *a;
  return true;
}

// false (after one line on stderr) for a lone word, an unknown option or an unknown aggregate.
bool parse_options(int argc, char** argv, EvidenceOptions& e) {
  // Options come in pairs; a lone word (--help, or an option without its value) is refused.
  if (argc % 2 == 0) {
    std::fprintf(stderr,
                 "usage: tune_evidence [--OPTION VALUE]... (the options are listed at the top of "
                 "tune/evidence/tune_evidence.cpp and in docs/tuning.md)\n");
    return false;
  }
  for (int i = 1; i + 1 < argc; i += 2) {
    const char* k = argv[i];
    const char* v = argv[i + 1];
    auto is = [k](const char* name) { return !std::strcmp(k, name); };
    if (is("--plant"))
      e.plant_file = v;
    else if (is("--model"))
      e.model_file = v;
    else if (is("--budget"))
      e.budget = std::stoll(v);
    else if (is("--threads"))
      e.threads = std::stoi(v);
    else if (is("--common-baseline"))
      e.common_baseline = std::stoi(v) != 0;
    else if (is("--reference-eq"))
      e.reference_eq = std::stoi(v) != 0;
    else if (is("--rounds"))
      e.rounds = std::stoi(v);
    else if (is("--validation"))
      e.validation = std::stoi(v) != 0;
    else if (is("--validation-only"))
      e.validation_only = std::stoi(v) != 0;
    else if (is("--tune-noisy"))
      e.tune_noisy = std::stoi(v) != 0;
    else if (is("--objective-extra"))
      e.objective_extra = sim::scenarios_by_name({v});
    else if (is("--train-extra"))
      e.train_extra = std::stoi(v) != 0;
    else if (is("--restarts"))
      e.restarts = std::stoi(v);
    else if (is("--noise-draws"))
      e.noise_draws = std::stoi(v);
    else if (is("--judge-draws"))
      judge_draws = std::stoi(v);
    else if (is("--xtol-rel"))
      e.xtol_rel = std::stod(v);
    else if (is("--polish-min-gain"))
      e.polish_min_gain = std::stod(v);
    else if (is("--smfc-breakpoints"))
      e.smfc_breakpoints = std::stoi(v) != 0;
    else if (is("--share-valves"))
      e.share_valves = std::stoi(v) != 0;
    else if (is("--soft-max-temperature"))
      e.soft_max_temperature = std::stod(v);
    else if (is("--soft-max-mean-weight"))
      e.soft_max_mean_weight = std::stod(v);
    else if (is("--tune-seed"))
      e.tune_seed = std::stoull(v);
    else if (is("--per-case"))
      e.per_case = std::stoi(v) != 0;
    else if (is("--per-case-gains-only"))
      e.per_case_gains_only = std::stoi(v) != 0;
    else if (is("--per-reference"))
      e.per_reference = std::stoi(v) != 0;
    else if (is("--pareto-stage"))
      e.pareto_stage = std::stoi(v) != 0;
    else if (is("--pareto-budget"))
      e.pareto_budget = std::stoll(v);
    else if (is("--pareto-regret-weight"))
      e.pareto_regret_weight = std::stod(v);
    else if (is("--pareto-aggregate")) {
      if (!aggregate_option(k, v, e.pareto_aggregate)) return false;
    } else if (is("--pareto-against-warm"))
      e.pareto_against_warm = std::stoi(v) != 0;
    else if (is("--tune-beta"))
      e.tune_beta = std::stoi(v) != 0;
    else if (is("--damping"))
      e.damping = std::stoi(v) != 0;
    else if (is("--equivalent"))
      e.equivalent = std::stoi(v) != 0;
    else if (is("--out-dir"))
      e.out_dir = v;
    else if (is("--deadband-inverse")) {
      const auto d = controller::parse_deadband_inverse(v);
      if (!d) {
        std::fprintf(stderr, "--deadband-inverse: expected equivalent or total, got %s\n", v);
        return false;
      }
      e.deadband_inverse = *d;
    } else if (is("--tuner-input")) {
      const auto t = controller::parse_tuner_input(v);
      if (!t) {
        std::fprintf(stderr, "--tuner-input: expected paper or reference_rate, got %s\n", v);
        return false;
      }
      e.tuner_input = *t;
    } else if (is("--tuner-scale-nps"))
      e.tuner_scale_nps = std::stod(v);
    else if (is("--rate-schedule"))
      e.rate_schedule = std::stoi(v) != 0;
    else if (is("--rate-tuners")) {
      e.rate_tuners.clear();
      for (std::string_view rest = v; !rest.empty();) {
        const auto comma = rest.find(',');
        const std::string name(rest.substr(0, comma));
        if (name != "c1" && name != "alpha1" && name != "alpha2" && name != "lambda") {
          std::fprintf(stderr, "--rate-tuners: expected c1, alpha1, alpha2 or lambda, got %s\n", name.c_str());
          return false;
        }
        e.rate_tuners.push_back(name);
        rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
      }
    } else if (is("--aggregate")) {
      if (!aggregate_option(k, v, e.aggregate)) return false;
    } else if (is("--compare-aggregates"))
      e.aggregates = std::stoi(v) != 0;
    else {
      std::fprintf(stderr, "unknown option %s\n", k);
      return false;
    }
  }
  return true;
}

// The objective every tuning of the run shares.
void apply_objective(const EvidenceOptions& e, const controller::ControllerConfig& handset_eq, tune::TuneOptions& o) {
  o.objective.threads = e.threads;
  o.objective.case_aggregate = e.aggregate;
  o.objective.soft_max_temperature = e.soft_max_temperature;
  o.objective.soft_max_mean_weight = e.soft_max_mean_weight;
  if (e.reference_eq) o.objective.reference = handset_eq;
  if (e.tune_noisy) {
    o.objective.rig = tune::RigMode::noisy;
    o.objective.seed = e.tune_seed;  // not the judging seed
    o.objective.noise_draws = e.noise_draws;
  }
}

const Preset kOrder[] = {Preset::pi, Preset::smc, Preset::model_based_smc, Preset::smfc_fixed_gains, Preset::smfc};

// Every controller tuned on the model at the same budget and objective, each warm-started from
// the tunings before it. Round 1: every controller from its hand-set start against the common
// yardstick. Round 2 (--rounds 2): every controller again from its own round-1 result, the
// yardstick now the per-case best of all round-1 results (one function for all: "as close to the
// best known on every case as it can get"); each controller's two rounds together stay within
// the budget.
std::map<Preset, tune::TuneResult> tune_every_controller(const EvidenceOptions& e, const plant::Params& model,
                                                         const controller::ControllerConfig& handset_eq) {
  std::map<Preset, tune::TuneResult> tuned;
  std::map<Preset, long long> used;
  std::map<Preset, double> seconds;
  std::vector<controller::ControllerConfig> yardstick = {handset_eq};
  // pareto: the round after round 1, from `from`; `also_against` joins that round's yardstick
  // (--pareto-against-warm).
  auto run = [&](Preset p, std::vector<controller::ControllerConfig> warm, long long b,
                 const controller::ControllerConfig* from, bool pareto = false,
                 const std::vector<controller::ControllerConfig>& also_against = {}) {
    const tune::TunePreset pr = tune::make_preset(p, model, e.equivalent);
    tune::TuneOptions o;
    o.start = from ? *from : pr.start;
    controller::equivalent_of(o.start).deadband_inverse = e.deadband_inverse;
    // From the constant schedule of the start: its eps and damping at rest and in motion.
    if (p == Preset::smfc && !from && e.rate_schedule)
      o.start = tune::with_constant_rate_schedule(o.start, controller::RateScheduleConfig{});
    if (p == Preset::smfc && !from && e.tuner_input != controller::TunerInput::paper) {
      auto wants = [&](const char* name) {
        return std::find(e.rate_tuners.begin(), e.rate_tuners.end(), name) != e.rate_tuners.end();
      };
      auto put = [&](controller::FuzzySystemConfig& f) {
        f.input = e.tuner_input;
        f.input_scale = e.tuner_scale_nps;
      };
      if (wants("c1")) put(o.start.smfc.c1);
      for (controller::ValveTunerConfig& v : o.start.smfc.valve) {
        if (wants("alpha1")) put(v.alpha1);
        if (wants("alpha2")) put(v.alpha2);
        if (wants("lambda")) put(v.lambda);
      }
    }
    o.parameters = pr.parameters;
    o.parameters.beta = e.tune_beta;
    o.parameters.damping = e.damping;
    if (p == Preset::smfc || p == Preset::smfc_fixed_gains) o.parameters.share_valves = e.share_valves;
    if (p == Preset::smfc && !e.smfc_breakpoints)
      for (tune::SystemSelection* q :
           {&o.parameters.c1, &o.parameters.alpha1, &o.parameters.alpha2, &o.parameters.lambda})
        q->in_breakpoints = q->out_breakpoints = false;
    o.budget = b;
    apply_objective(e, handset_eq, o);
    o.warm_starts = std::move(warm);
    o.restarts = e.restarts;
    o.pareto_stage = e.pareto_stage;
    o.pareto_regret_weight = e.pareto_regret_weight;
    o.xtol_rel = e.xtol_rel;
    o.polish_min_gain = e.polish_min_gain;
    if (e.common_baseline) o.baselines = yardstick;
    if (pareto) {
      // The library's Pareto stage run after every controller's round 1, with its aggregate.
      o = tune::pareto_stage_options(o, *from, b);
      o.objective.case_aggregate = e.pareto_aggregate;
      o.baselines.insert(o.baselines.end(), also_against.begin(), also_against.end());
    }
    for (const auto& x : e.objective_extra) o.objective.scenarios.push_back(x);
    if (e.train_extra) {
      o.objective.scenarios = sim::reference_scenarios();
      for (const auto& v : tune::default_validation_scenarios()) o.objective.scenarios.push_back(v);
    } else if (e.validation) {
      o.validation = tune::default_validation_scenarios();
      o.validation_cases_only = e.validation_only;
    }
    tuned[p] = tune::tune(model, o);
    used[p] += tuned[p].summary.evaluations;
    seconds[p] += tuned[p].summary.time_s;
    std::fprintf(stderr, "%s: %s\n", tune::to_string(p), tuned[p].summary.BriefReport().c_str());
  };
  // Feedback only (--equivalent 0), the model-based SMC warm-starts nothing: it would bring its
  // equivalent control into a controller that is compared without one.
  auto warm_of = [&](Preset p) {
    std::vector<Preset> from;
    if (p == Preset::smc) from = {Preset::pi};
    if (p == Preset::smfc_fixed_gains) from = {Preset::smc, Preset::model_based_smc, Preset::pi};
    if (p == Preset::smfc) from = {Preset::smc, Preset::model_based_smc, Preset::pi, Preset::smfc_fixed_gains};
    std::vector<controller::ControllerConfig> warm;
    for (Preset w : from)
      if (e.equivalent || w != Preset::model_based_smc) warm.push_back(tuned[w].best);
    return warm;
  };
  const long long budget = e.budget;
  for (Preset p : kOrder) run(p, warm_of(p), e.rounds > 1 ? budget / 2 : budget, nullptr);
  if (e.rounds > 1) {
    for (Preset p : kOrder) yardstick.push_back(tuned[p].best);
    std::map<Preset, controller::ControllerConfig> first;
    for (Preset p : kOrder) first[p] = tuned[p].best;
    for (Preset p : kOrder) {
      std::vector<controller::ControllerConfig> warm = warm_of(p);
      if (budget - used[p] > 0) run(p, std::move(warm), budget - used[p], &first[p]);
    }
  }
  if (e.pareto_budget != 0) {
    std::map<Preset, controller::ControllerConfig> first;
    std::map<Preset, std::vector<controller::ControllerConfig>> against;  // round-1 results, before any round 2
    for (Preset p : kOrder) first[p] = tuned[p].best;
    if (e.pareto_against_warm)
      for (Preset p : kOrder) against[p] = warm_of(p);
    for (Preset p : kOrder) {
      const long long b = e.pareto_budget > 0 ? e.pareto_budget : budget - used[p];
      if (b > 0) run(p, {}, b, &first[p], true, against[p]);
    }
  }
  for (Preset p : kOrder) {
    tuned[p].summary.evaluations = used[p];
    tuned[p].summary.time_s = seconds[p];
  }
  return tuned;
}

// The cases tuned together: each alone, or (by_reference) the cases that share a reference and
// differ in payload ("sine-high" and "sine-high-p3"), what a schedule that sees only the
// reference could tell apart.
std::vector<std::vector<std::size_t>> case_groups(const std::vector<sim::Scenario>& cases, bool by_reference) {
  std::vector<std::vector<std::size_t>> groups;
  if (!by_reference) {
    for (std::size_t k = 0; k < cases.size(); ++k) groups.push_back({k});
    return groups;
  }
  std::vector<std::string> keys;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    std::string key = cases[k].name;
    if (const std::size_t p = key.rfind("-p"); p != std::string::npos) key.resize(p);
    const auto it = std::find(keys.begin(), keys.end(), key);
    if (it == keys.end()) {
      keys.push_back(key);
      groups.push_back({k});
    } else {
      groups[static_cast<std::size_t>(it - keys.begin())].push_back(k);
    }
  }
  return groups;
}

// What one gain set costs: the SMC tuned on each in-sample case alone (from the jointly tuned
// SMC, the same objective otherwise), judged on that case on the truth. The gap between the
// joint and the per-case optimum bounds what a schedule that knew the case, and gave it one gain
// set, could buy; a schedule within a case is what the SMFC against its fixed-gain ablation shows.
void per_case_study(const EvidenceOptions& e, const plant::Params& truth, const plant::Params& model,
                    const controller::ControllerConfig& handset_eq, const controller::ControllerConfig& joint,
                    const std::vector<sim::Scenario>& in_sample) {
  const int threads = e.threads;
  const long long budget = e.budget;
  const std::vector<tune::EpisodeScore> joint_on_truth = on_truth(truth, joint, in_sample, threads);
  std::printf(
      "joint SMC: c1 %.3g, alpha1 %.3g, alpha2 %.3g, lambda %.3g, eps %.3g, ratios %.2f %.2f; eq gain %.3g preview "
      "%.3g ms friction %.3g deadband %.3g; damping %.3g 1/s above %.3g Hz\n\n",
      joint.smc.c1, joint.smc.alpha1, joint.smc.alpha2, joint.smc.lambda, joint.smc.eps, joint.smc.beta.ratio1,
      joint.smc.beta.ratio2, joint.smc.equivalent.gain, 1e3 * joint.smc.equivalent.preview_s,
      joint.smc.equivalent.friction_share, joint.smc.equivalent.deadband_share, joint.smc.equivalent.damping_per_s,
      joint.smc.equivalent.damping_washout_hz);
  std::printf("### What one gain set costs: the SMC tuned on each %s alone (budget %lld each%s)\n\n",
              e.per_reference ? "reference (its payloads together)" : "case", budget / 2,
              e.per_case_gains_only ? "; c1, alpha1, alpha2 and lambda only, the rest the joint SMC's" : "");
  std::printf(
      "| case | joint SMC IAE (N s) | per-case SMC IAE (N s) | change | evaluations | status | c1, alpha1, alpha2, "
      "lambda, eps, ratio1, ratio2; eq gain, preview, friction, deadband; damping |\n|---|---|---|---|---|---|---|\n");
  const tune::TunePreset pr = tune::make_preset(Preset::smc, model, e.equivalent);
  double joint_sum = 0.0, oracle_sum = 0.0;
  for (const std::vector<std::size_t>& group : case_groups(in_sample, e.per_reference)) {
    std::vector<sim::Scenario> cases;
    std::string names;
    double theirs = 0.0;
    for (std::size_t k : group) {
      cases.push_back(in_sample[k]);
      names += (names.empty() ? "" : " + ") + in_sample[k].name;
      theirs += joint_on_truth[k].metrics.iae_ns;
    }
    tune::TuneOptions o;
    o.start = joint;
    o.parameters = pr.parameters;
    o.parameters.beta = e.tune_beta;
    o.parameters.damping = e.damping;  // the joint SMC's terms, so the gap is the schedule's alone
    if (e.per_case_gains_only) o.parameters.eps = o.parameters.equivalent = o.parameters.damping = false;
    o.restarts = e.restarts;
    o.budget = budget / 2;
    apply_objective(e, handset_eq, o);
    o.objective.scenarios = cases;
    o.holdout.clear();
    const tune::TuneResult r = tune::tune(model, o);
    double mine = 0.0;
    for (const tune::EpisodeScore& x : on_truth(truth, r.best, cases, threads)) mine += x.metrics.iae_ns;
    joint_sum += theirs;
    oracle_sum += std::min(mine, theirs);
    const controller::SmcConfig& g = r.best.smc;
    std::printf(
        "| %s | %.2f | %.2f | %+.1f %% | %lld | %s | %.3g, %.3g, %.3g, %.3g, %.3g, %.2f, %.2f; eq %.3g, %.3g ms, "
        "%.3g, %.3g; damping %.3g 1/s above %.3g Hz |\n",
        names.c_str(), theirs, mine, 100.0 * (mine / theirs - 1.0), r.summary.evaluations,
        tune::to_string(r.summary.status), g.c1, g.alpha1, g.alpha2, g.lambda, g.eps, g.beta.ratio1, g.beta.ratio2,
        g.equivalent.gain, 1e3 * g.equivalent.preview_s, g.equivalent.friction_share, g.equivalent.deadband_share,
        g.equivalent.damping_per_s, g.equivalent.damping_washout_hz);
    std::fflush(stdout);
  }
  // A group whose own tuning ends worse on the rig counts at the joint value: the best a schedule
  // that could pick between the two could do.
  std::printf("\nIn sample, summed IAE on the rig: joint SMC %.2f N s, each %s its own best %.2f N s (%+.1f %%)\n\n",
              joint_sum, e.per_reference ? "reference" : "case", oracle_sum, 100.0 * (oracle_sum / joint_sum - 1.0));
}

// Every controller of the run (the hand-set ones and the tunings) judged on the rig.
std::vector<Entry> judge_every_controller(const plant::Params& truth, const controller::ControllerConfig& handset_eq,
                                          const std::map<Preset, tune::TuneResult>& tuned,
                                          const std::vector<sim::Scenario>& in_sample,
                                          const std::vector<sim::Scenario>& held_out, int threads) {
  std::vector<Entry> entries;
  const auto hand = controller::builtin_controller_config("smfc");
  entries.push_back({"hand-set SMFC, feedback only", hand, {}, {}, nullptr, {}, {}});
  const bool eq =
      controller::equivalent_of(handset_eq).enabled;  // --equivalent 0: every row feedback only but the model-based SMC
  const char* yardstick = eq ? "hand-set SMFC + equivalent control" : "hand-set SMFC, feedback only (the yardstick)";
  entries.push_back({yardstick, handset_eq, {}, {}, nullptr, {}, {}});
  const std::string with = eq ? " + eq" : ", feedback only";
  const std::pair<Preset, std::string> names[] = {
      {Preset::pi, "tuned PI" + with},
      {Preset::smc, "tuned SMC" + with},
      {Preset::model_based_smc, "tuned model-based SMC"},
      {Preset::smfc_fixed_gains, "tuned SMFC, fixed gains" + with + " (ablation)"},
      {Preset::smfc, "tuned SMFC" + with}};
  for (const auto& [p, name] : names) entries.push_back({name, tuned.at(p).best, {}, {}, &tuned.at(p), {}, {}});
  for (auto& en : entries) {
    const tune::Evaluation in = judged(truth, en.config, in_sample, threads);
    en.in_sample = in.episodes;
    en.in_sample_sums = sums_per_draw(in);
    const tune::Evaluation ev = judged(truth, en.config, held_out, threads);
    en.held_out = ev.episodes;
    en.held_out_sums = sums_per_draw(ev);
  }
  return entries;
}

// The run's header and its table of tunings (terms, evaluations, time, status, costs).
void print_runs(const EvidenceOptions& e, const std::vector<Entry>& entries) {
  tune::TuneOptions rule_of;  // the stopping rule the tunings resolved
  rule_of.xtol_rel = e.xtol_rel;
  rule_of.polish_min_gain = e.polish_min_gain;
  if (e.tune_noisy) rule_of.objective.rig = tune::RigMode::noisy;
  const tune::StoppingRule rule = tune::stopping_rule(rule_of);
  std::printf(
      "### Evidence: plant %s, model %s, budget %lld, restarts %d, tuning noise seed %llu with %d draw(s), judged "
      "on %d draw(s), local xtol_rel %g, polish continued above a %g relative gain, cases aggregated by %s (soft max "
      "T %g, plus %g x the mean)\n\n",
      e.plant_file.c_str(), e.model_file.empty() ? "(the truth)" : e.model_file.c_str(), e.budget, e.restarts,
      static_cast<unsigned long long>(e.tune_seed), e.noise_draws, judge_draws, rule.xtol_rel, rule.polish_min_gain,
      tune::to_string(e.aggregate), e.soft_max_temperature, e.soft_max_mean_weight);
  std::printf(
      "| controller | terms | evaluations | time (s) | status | cost in sample | cost held out "
      "|\n|---|---|---|---|---|---|---|\n");
  for (const auto& en : entries) {
    if (en.tuning) {
      const auto& s = en.tuning->summary;
      std::printf("| %s | %s | %lld | %.1f | %s | %.4f | %.4f |\n", en.name.c_str(), s.tuned_terms.c_str(),
                  s.evaluations, s.time_s, tune::to_string(s.status), s.best_cost, s.holdout_cost);
    } else {
      std::printf("| %s | %s | - | - | - | - | - |\n", en.name.c_str(), tune::controller_terms(en.config).c_str());
    }
  }
}

// The bars of issue 13, from the judged entries (the tuned baselines are entries 2-4).
void print_bars(const std::vector<Entry>& entries) {
  const Entry& smfc = entries.back();
  const Entry& hand_entry = entries[0];
  double best_baseline = 1e300;
  for (std::size_t i = 2; i <= 4; ++i) best_baseline = std::min(best_baseline, sum_iae(entries[i].held_out));
  const double h_smfc = sum_iae(smfc.held_out), h_hand = sum_iae(hand_entry.held_out);
  std::printf("\n#### Bars\n\n");
  std::printf("- held out, summed IAE: tuned SMFC %.1f N s vs hand-set %.1f (%.1f %% lower; bar >= 40 %%): %s\n",
              h_smfc, h_hand, 100.0 * (1.0 - h_smfc / h_hand), h_smfc <= 0.6 * h_hand ? "met" : "NOT met");
  std::printf("- held out, summed IAE below the best tuned baseline (%.1f N s): %s\n", best_baseline,
              h_smfc < best_baseline ? "met" : "NOT met");
  int no_worse = 0, within = 0;
  for (std::size_t k = 0; k < smfc.held_out.size(); ++k) {
    double best = 1e300;
    for (std::size_t i = 2; i <= 4; ++i) best = std::min(best, entries[i].held_out[k].metrics.iae_ns);
    no_worse += smfc.held_out[k].metrics.iae_ns <= hand_entry.held_out[k].metrics.iae_ns;
    within += smfc.held_out[k].metrics.iae_ns <= 1.05 * best;
  }
  std::printf(
      "- held out, per case no worse than hand-set: %d of %zu; within 5 %% of the best tuned baseline: %d of %zu\n",
      no_worse, smfc.held_out.size(), within, smfc.held_out.size());
  // Lowest among the hand-set controllers and the tuned baselines (PI, SMC, model-based SMC),
  // strictly: an SMFC that converged onto the SMC it embeds ties it and wins nothing. The
  // fixed-gain SMFC is this controller with one feature removed (the ablation), not a peer.
  int wins = 0, ties = 0;
  for (std::size_t k = 0; k < smfc.in_sample.size(); ++k) {
    bool lower = true, tie = false;
    for (std::size_t i = 0; i <= 4; ++i) {
      const double mine = smfc.in_sample[k].metrics.iae_ns, theirs = entries[i].in_sample[k].metrics.iae_ns;
      lower = lower && mine <= theirs;
      tie = tie || mine == theirs;
    }
    wins += lower && !tie;
    ties += lower && tie;
  }
  std::printf("- in sample, tuned SMFC lowest IAE on %d of 6 cases (bar >= 5); tied for lowest on %d\n", wins, ties);
  std::printf("- sine-high RMSE %.2f N (bar <= 6); sine-high-p3 RMSE %.2f N (bar <= 12)\n",
              smfc.in_sample[2].metrics.rmse_n, smfc.in_sample[5].metrics.rmse_n);
}

// Every tuned controller as pneuforce tune --out writes it (DIR/<preset>.toml and its fuzzy
// systems' .fll/.fis), so that any of them can be simulated, deployed or tuned further. false
// after a line on stderr.
bool write_tuned(const std::string& dir, const std::map<Preset, tune::TuneResult>& tuned) {
  try {
    for (const auto& [p, r] : tuned)
      for (const std::string& path : workflow::write_tuned_controller(dir + "/" + tune::to_string(p), r.best))
        std::fprintf(stderr, "wrote %s\n", path.c_str());
  } catch (const InputError& e) {
    std::fprintf(stderr, "--out-dir: %s\n", e.what());
    return false;
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  EvidenceOptions e;
  if (!parse_options(argc, argv, e)) return 2;
  const plant::Params truth = plant::load_params_toml(e.plant_file, plant::simulated_rig_params());
  // The model tuned on: the identified plant when given, else the truth (development runs).
  const plant::Params model =
      e.model_file.empty() ? truth : plant::load_params_toml(e.model_file, plant::simulated_rig_params());
  if (e.aggregates) return compare_aggregates(truth, model, e.budget, e.threads);
  // The hand-set SMFC with equivalent control on the model (feedback only with --equivalent 0):
  // the yardstick, the reference and a row.
  const controller::ControllerConfig handset_eq = tune::make_preset(Preset::smfc, model, e.equivalent).start;
  const auto in_sample = sim::reference_scenarios();
  const auto held_out = tune::default_holdout_scenarios();
  const std::map<Preset, tune::TuneResult> tuned = tune_every_controller(e, model, handset_eq);
  if (!e.out_dir.empty() && !write_tuned(e.out_dir, tuned)) return 1;
  if (e.per_case) per_case_study(e, truth, model, handset_eq, tuned.at(Preset::smc).best, in_sample);
  const std::vector<Entry> entries = judge_every_controller(truth, handset_eq, tuned, in_sample, held_out, e.threads);
  print_runs(e, entries);
  table("In sample (the six reference cases)", entries, false);
  table("Held out (never seen by the objective)", entries, true);
  judged_sums(entries);
  prediction(entries);
  memberships(tuned.at(Preset::smfc).start, tuned.at(Preset::smfc).best);
  schedules(tuned.at(Preset::smfc).best);
  breakpoint_ablation(truth, entries.back(), in_sample, held_out, e.threads);
  print_bars(entries);
  return 0;
}
