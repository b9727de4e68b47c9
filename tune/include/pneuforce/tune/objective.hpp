#pragma once
// The tuning objective (docs/tuning.md, "Objective"): a controller is simulated in closed loop
// on every scenario of a set and every plant variant, and scored per episode as
//   cost = w_error*E/E0 + w_chattering*TV/TV0 + w_air*A/A0
// where E is IAE, ISE or ITAE, TV is tv_per_s, A is air_g, and E0, TV0, A0 normalise each term
// (by the reference controller's own metrics on that scenario, or by reference range and
// duration). An episode that goes non-finite, hits an end stop or breaks a rig limit costs a
// large finite penalty instead. The episodes of one evaluation run in parallel on a pool
// created once; each job writes only its own slot, so the cost is the same whatever the thread
// timing, and the noise seed of each episode depends only on the seed and the job.
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string_view>
#include <string>
#include <vector>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/sim/metrics.hpp"
#include "pneuforce/sim/scenario.hpp"

namespace pneuforce::tune {

enum class ErrorMetric { iae, ise, itae };
enum class Normalisation { reference_controller, range_duration };
enum class Aggregate { mean, mean_plus_k_std, worst };
// How the per-case costs of one plant become one number (docs/tuning.md, "Objective: cases").
// With baselines set (Objective::set_baselines, tune() sets them to the start controller's
// costs) every case enters as its ratio r = c / c_start, so that 1 means "as good as the start"
// on that case whatever its difficulty:
//   mean      mean(r)                                   (trades: +20 % on one case is paid for by -4 % on five)
//   (default: soft_max, chosen on the comparison in docs/tuning.md)
//   regret    mean(r) + regret_weight*mean(max(r - 1, 0))   (a case made worse costs (1 + w) times its loss)
//   soft_max  T*log(mean(exp(r/T))), T = soft_max_temperature   (-> max(r) as T -> 0, mean(r) as T -> inf)
//   geometric exp(mean(log r)) + regret_weight*mean(max(r - 1, 0))   (a 10 % gain counts the same on
//             every case, however far below the yardstick it already is; a case worse than the
//             yardstick is paid as under regret)
// Without baselines the per-case costs are averaged (mean) whatever is chosen.
enum class CaseAggregate { mean, regret, soft_max, geometric };
// How the plant is simulated:
//   ideal  the rig's ideal mode: the plant alone (valve deadband and lag dropped, exact sensors);
//   model  the plant as its parameters say, valve deadband and lag included, exact sensors
//          (no noise, no quantization): deterministic, and faithful to an identified valve;
//   noisy  the simulated rig's sensors (Gaussian noise, 12-bit converters) too, seeded.
enum class RigMode { ideal, model, noisy };
const char* to_string(ErrorMetric metric);
const char* to_string(Normalisation normalisation);
const char* to_string(Aggregate aggregate);
const char* to_string(RigMode mode);
const char* to_string(CaseAggregate aggregate);
std::optional<CaseAggregate> parse_case_aggregate(std::string_view name);

// The case aggregate of `ratios` (see CaseAggregate); exposed for tests and the documentation.
double aggregate_cases(std::span<const double> ratios, CaseAggregate aggregate, double regret_weight,
                       double soft_max_temperature, double soft_max_mean_weight = 0.0);

struct ObjectiveOptions {
  std::vector<sim::Scenario> scenarios = sim::reference_scenarios();
  ErrorMetric error_metric = ErrorMetric::iae;
  Normalisation normalisation = Normalisation::reference_controller;
  // The controller every term is divided by (normalisation reference_controller): the
  // built-in PI, stable on all six reference cases, so that PI, SMC and SMFC tunings share one
  // yardstick (a cost of error_weight + chattering_weight + air_weight = as good as it). Where
  // the reference itself fails a scenario, that scenario falls back to range_duration.
  controller::ControllerConfig reference = controller::builtin_controller_config("pi");
  double error_weight = 1.0;
  double chattering_weight = 0.1;
  double air_weight = 0.1;
  // range_duration: TV0 and A0 (A0 = air_scale_g_per_s * duration).
  double chattering_scale_per_s = 20.0;
  double air_scale_g_per_s = 1.0;
  // noisy: each episode's noise is seeded by seed and the episode's index.
  RigMode rig = RigMode::model;
  std::uint64_t seed = 1;
  // noisy: every episode is simulated with this many noise realisations and scored on their
  // mean (docs/tuning.md, "Noise draws"). On this plant a fixed controller's cost moves by
  // 10 % between realisations, because whether a hold ends in stick-slip hunting depends on the
  // noise; one realisation lets the search tune to the luck of it. Draw d has the noise a single
  // draw has at seed + 1000 d, so 1 reproduces earlier runs.
  int noise_draws = 1;
  // A failed episode costs failure_cost*(2 - fraction of the duration simulated): large,
  // finite, and smaller for a controller that lasts longer (a slope for the optimiser).
  double failure_cost = 100.0;
  // Rig limit: a force error beyond this (the force left the sensor's useful range or
  // the contact was lost for good) fails the episode.
  double max_error_n = 300.0;
  int threads = 0;  // 0: every core
  Aggregate aggregate = Aggregate::mean;
  double k_std = 1.0;                                      // mean_plus_k_std
  CaseAggregate case_aggregate = CaseAggregate::soft_max;  // chosen on measurements (docs/tuning.md)
  double regret_weight = 4.0;                              // regret: weight of the loss on a case made worse
  double soft_max_temperature = 0.05;                      // soft_max: T, in units of the ratio
  double soft_max_mean_weight = 0.0;                       // soft_max: + this * mean(r)

  bool IsValid(std::string* error) const;
};

// One plant the objective simulates: the nominal model or a draw from its uncertainty.
struct PlantVariant {
  std::string name;  // "nominal", "draw-3"
  plant::Params params;
  double payload_offset_kg = 0.0;  // added to every scenario's payload
};

struct EpisodeScore {
  std::string scenario;
  int variant = 0;
  sim::Metrics metrics;
  bool ok = true;
  std::string failure;
  double simulated_fraction = 1.0;  // of the scenario's duration (< 1 when it failed early)
  double cost = 0.0;
};

struct Evaluation {
  double cost = 0.0;                   // the aggregate over variants
  std::vector<double> variant_costs;   // the case aggregate over scenarios, per variant
  std::vector<EpisodeScore> episodes;  // variant-major, scenario order; with noise draws their means
  // noise_draws > 1: every draw's episodes, draw-major (draw d at index d * episodes.size() + i);
  // empty with one draw.
  std::vector<EpisodeScore> draws;
  int failures = 0;
};

class Objective {
 public:
  // Builds the pool and, for reference_controller normalisation, scores the reference on the
  // first (nominal) variant. Throws InputError for options that are not valid.
  Objective(std::vector<PlantVariant> variants, const ObjectiveOptions& options);
  ~Objective();
  Objective(const Objective&) = delete;
  Objective& operator=(const Objective&) = delete;

  Evaluation evaluate(const controller::ControllerConfig& config);
  double cost(const controller::ControllerConfig& config) { return evaluate(config).cost; }
  // Per-episode baselines (usually the start controller's evaluation): from now on each case
  // enters the aggregate as its ratio (c + 1e-6)/(c_baseline + 1e-6) (so 0/0 is 1). Throws
  // std::invalid_argument when the shape does not match.
  void set_baselines(const Evaluation& baseline);
  const std::vector<double>& baselines() const { return baselines_; }
  // Recomputes ev.cost and ev.variant_costs from its episodes (after set_baselines).
  void aggregate(Evaluation& ev) const;

  const ObjectiveOptions& options() const { return options_; }
  const std::vector<PlantVariant>& variants() const { return variants_; }
  // The reference controller's episodes on the nominal plant (empty for range_duration).
  const std::vector<EpisodeScore>& reference_scores() const { return reference_scores_; }
  int threads() const;
  long long evaluations() const { return evaluations_; }

 private:
  struct Scale {
    double error, chattering, air;
  };
  // Fills `out` (one per episode); with noise draws `draws` gets every draw's and `out` their means.
  void run_episodes(const controller::ControllerConfig& config, std::vector<EpisodeScore>& out,
                    std::vector<EpisodeScore>& draws);
  void mean_over_draws(const std::vector<EpisodeScore>& draws, std::vector<EpisodeScore>& out) const;
  double score(const EpisodeScore& e, std::size_t scenario) const;
  const std::vector<int>& ordered_jobs(int jobs);

  ObjectiveOptions options_;
  std::vector<PlantVariant> variants_;
  std::vector<Scale> scales_;   // per scenario
  std::vector<int> job_order_;  // jobs, longest episode first (ordered_jobs)
  std::vector<EpisodeScore> reference_scores_;
  std::vector<double> baselines_;  // per episode (variant-major), empty: raw costs
  struct Pool;
  std::unique_ptr<Pool> pool_;
  long long evaluations_ = 0;
};

// The error metric of a run by name.
double error_of(const sim::Metrics& m, ErrorMetric metric);

}  // namespace pneuforce::tune
