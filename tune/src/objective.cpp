#include "pneuforce/tune/objective.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <thread>

#include "pneuforce/core/error.hpp"
#include "pneuforce/plant/simulated_rig.hpp"
#include "pneuforce/sim/episode.hpp"
#include "worker_pool.hpp"

namespace pneuforce::tune {

const char* to_string(ErrorMetric metric) {
  switch (metric) {
    case ErrorMetric::iae:
      return "iae";
    case ErrorMetric::ise:
      return "ise";
    case ErrorMetric::itae:
      return "itae";
  }
  return "?";
}

const char* to_string(Normalisation normalisation) {
  return normalisation == Normalisation::reference_controller ? "reference" : "range";
}

const char* to_string(Aggregate aggregate) {
  switch (aggregate) {
    case Aggregate::mean:
      return "mean";
    case Aggregate::mean_plus_k_std:
      return "mean+k*std";
    case Aggregate::worst:
      return "worst";
  }
  return "?";
}

const char* to_string(RigMode mode) {
  switch (mode) {
    case RigMode::ideal:
      return "ideal";
    case RigMode::model:
      return "model";
    case RigMode::noisy:
      return "noisy";
  }
  return "?";
}

const char* to_string(CaseAggregate aggregate) {
  switch (aggregate) {
    case CaseAggregate::mean:
      return "mean";
    case CaseAggregate::regret:
      return "regret";
    case CaseAggregate::soft_max:
      return "soft_max";
    case CaseAggregate::geometric:
      return "geometric";
  }
  return "?";
}

std::optional<CaseAggregate> parse_case_aggregate(std::string_view name) {
  for (CaseAggregate a :
       {CaseAggregate::mean, CaseAggregate::regret, CaseAggregate::soft_max, CaseAggregate::geometric})
    if (name == to_string(a)) return a;
  return std::nullopt;
}

double aggregate_cases(std::span<const double> ratios, CaseAggregate aggregate, double regret_weight,
                       double soft_max_temperature, double soft_max_mean_weight) {
  if (ratios.empty()) return 0.0;
  const double n = static_cast<double>(ratios.size());
  double mean = 0.0, regret = 0.0, top = ratios[0], log_mean = 0.0;
  for (double r : ratios) {
    mean += r / n;
    log_mean += std::log(std::max(r, 1e-300)) / n;  // ratios are positive (floors); never log(0)
    regret += std::max(r - 1.0, 0.0) / n;
    top = std::max(top, r);
  }
  switch (aggregate) {
    case CaseAggregate::mean:
      return mean;
    case CaseAggregate::regret:
      return mean + regret_weight * regret;
    case CaseAggregate::geometric:
      return std::exp(log_mean) + regret_weight * regret;
    case CaseAggregate::soft_max: {
      // Shifted by the maximum so that exp never overflows (ratios of failed cases reach 1e2+).
      const double t = soft_max_temperature;
      double sum = 0.0;
      for (double r : ratios) sum += std::exp((r - top) / t) / n;
      // Divided by 1 + w so that the start still scores 1 against itself.
      return (top + t * std::log(sum) + soft_max_mean_weight * mean) / (1.0 + soft_max_mean_weight);
    }
  }
  return mean;
}

double error_of(const sim::Metrics& m, ErrorMetric metric) {
  switch (metric) {
    case ErrorMetric::iae:
      return m.iae_ns;
    case ErrorMetric::ise:
      return m.ise_n2s;
    case ErrorMetric::itae:
      return m.itae_ns2;
  }
  return m.iae_ns;
}

bool ObjectiveOptions::IsValid(std::string* error) const {
  auto refuse = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (scenarios.empty()) return refuse("scenarios: at least one scenario is needed");
  for (const auto& s : scenarios)
    if (!(s.duration_s > 0.0 && std::isfinite(s.duration_s)))
      return refuse("scenarios: '" + s.name + "' has no positive duration");
  for (auto [v, key] : {std::pair{error_weight, "error_weight"}, std::pair{chattering_weight, "chattering_weight"},
                        std::pair{air_weight, "air_weight"}})
    if (!(std::isfinite(v) && v >= 0.0)) return refuse(std::string(key) + ": must be a finite number >= 0");
  if (!(error_weight + chattering_weight + air_weight > 0.0))
    return refuse("error_weight: at least one weight must be > 0");
  for (auto [v, key] :
       {std::pair{chattering_scale_per_s, "chattering_scale_per_s"}, std::pair{air_scale_g_per_s, "air_scale_g_per_s"},
        std::pair{failure_cost, "failure_cost"}, std::pair{max_error_n, "max_error_n"}})
    if (!(std::isfinite(v) && v > 0.0)) return refuse(std::string(key) + ": must be a finite number > 0");
  if (threads < 0) return refuse("threads: must be >= 0 (0: every core)");
  if (noise_draws < 1) return refuse("noise_draws: must be >= 1");
  if (noise_draws > 1 && rig != RigMode::noisy)
    return refuse("noise_draws: more than one draw needs rig = noisy (without noise every draw is the same episode)");
  if (!(std::isfinite(k_std) && k_std >= 0.0)) return refuse("k_std: must be a finite number >= 0");
  if (!(std::isfinite(regret_weight) && regret_weight >= 0.0))
    return refuse("regret_weight: must be a finite number >= 0");
  if (!(std::isfinite(soft_max_temperature) && soft_max_temperature >= 1e-4))
    return refuse("soft_max_temperature: must be a finite number >= 1e-4");
  if (!(std::isfinite(soft_max_mean_weight) && soft_max_mean_weight >= 0.0))
    return refuse("soft_max_mean_weight: must be a finite number >= 0");
  std::string why;
  if (normalisation == Normalisation::reference_controller && !reference.IsValid(&why))
    return refuse("reference: " + why);
  return true;
}

struct Objective::Pool {
  explicit Pool(int threads) : workers(threads), controllers(static_cast<std::size_t>(workers.size())) {}
  WorkerPool workers;
  std::vector<std::unique_ptr<controller::Controller>> controllers;  // one per worker
};

namespace {
// Seed offset between noise draws: above any restart's offset (restart k tunes at seed + k).
constexpr std::uint64_t kDrawSeedStride = 1000;

int resolve_threads(int requested) {
  if (requested > 0) return requested;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

double reference_range(const sim::Scenario& s, double period_s) {
  const long long n = static_cast<long long>(std::llround(s.duration_s / period_s));
  double lo = s.at(0.0).f, hi = lo;
  for (long long k = 1; k < n; ++k) {
    const double f = s.at(static_cast<double>(k) * period_s).f;
    lo = std::min(lo, f);
    hi = std::max(hi, f);
  }
  return std::max(hi - lo, 1.0);
}

double range_error_scale(const sim::Scenario& s, ErrorMetric metric) {
  const double r = reference_range(s, 1.0e-3), t = s.duration_s;
  switch (metric) {
    case ErrorMetric::iae:
      return r * t;
    case ErrorMetric::ise:
      return r * r * t;
    case ErrorMetric::itae:
      return r * t * t / 2.0;
  }
  return r * t;
}
}  // namespace

Objective::Objective(std::vector<PlantVariant> variants, const ObjectiveOptions& options)
    : options_(options), variants_(std::move(variants)) {
  std::string why;
  if (!options_.IsValid(&why)) throw InputError("tune objective: " + why);
  if (variants_.empty()) throw InputError("tune objective: at least one plant is needed");
  for (const auto& v : variants_)
    if (!plant::is_valid(v.params, &why)) throw InputError("tune objective: plant " + v.name + ": " + why);
  pool_ = std::make_unique<Pool>(resolve_threads(options_.threads));

  // Range scales first: they are also the fallback where the reference itself fails.
  for (const auto& s : options_.scenarios) {
    const double duration = s.duration_s;
    scales_.push_back(Scale{range_error_scale(s, options_.error_metric), options_.chattering_scale_per_s,
                            options_.air_scale_g_per_s * duration});
  }
  if (options_.normalisation == Normalisation::reference_controller) {
    std::vector<PlantVariant> all = std::move(variants_);
    variants_.assign(all.begin(), all.begin() + 1);
    std::vector<EpisodeScore> reference_draws;
    run_episodes(options_.reference, reference_scores_, reference_draws);
    variants_ = std::move(all);
    for (std::size_t i = 0; i < scales_.size(); ++i) {
      const EpisodeScore& r = reference_scores_[i];
      if (!r.ok) continue;
      // Floors keep a term finite when the reference is (nearly) perfect on it.
      Scale& sc = scales_[i];
      sc.error = std::max(error_of(r.metrics, options_.error_metric), 1e-3 * sc.error);
      sc.chattering = std::max(r.metrics.tv_per_s, 1e-3 * sc.chattering);
      sc.air = std::max(r.metrics.air_g, 1e-3 * sc.air);
    }
    for (std::size_t i = 0; i < reference_scores_.size(); ++i)
      reference_scores_[i].cost = score(reference_scores_[i], i);
  }
}

Objective::~Objective() = default;

int Objective::threads() const { return pool_->workers.size(); }

// Longest episodes first: the six reference cases last 4 to 10 s, and handed out in their own
// order two threads finish 1 s apart (20 s against 19 s of work each). The slot, and so the
// noise seed and the sums, stay those of the job's own index. Sorted once per job count (the
// reference's nominal-only run has fewer jobs than an evaluation).
const std::vector<int>& Objective::ordered_jobs(int jobs) {
  if (static_cast<int>(job_order_.size()) == jobs) return job_order_;
  const std::size_t n_scen = options_.scenarios.size();
  job_order_.resize(static_cast<std::size_t>(jobs));
  for (int j = 0; j < jobs; ++j) job_order_[static_cast<std::size_t>(j)] = j;
  std::stable_sort(job_order_.begin(), job_order_.end(), [&](int a, int b) {
    return options_.scenarios[static_cast<std::size_t>(a) % n_scen].duration_s >
           options_.scenarios[static_cast<std::size_t>(b) % n_scen].duration_s;
  });
  return job_order_;
}

void Objective::run_episodes(const controller::ControllerConfig& config, std::vector<EpisodeScore>& out,
                             std::vector<EpisodeScore>& draws) {
  const std::size_t n_scen = options_.scenarios.size();
  const std::size_t episodes = variants_.size() * n_scen;
  const int jobs = static_cast<int>(episodes) * options_.noise_draws;
  out.assign(episodes, EpisodeScore{});
  // With several draws every job writes its own slot of `draws`, reduced below in a fixed order.
  draws.clear();
  std::vector<EpisodeScore>& slots = options_.noise_draws > 1 ? draws : out;
  slots.assign(static_cast<std::size_t>(jobs), EpisodeScore{});
  std::string why;
  const bool valid = config.IsValid(&why);
  std::unique_ptr<controller::Controller> prototype;
  if (valid) {
    prototype = controller::make_controller(config);
    // Each worker owns its controller: clones are made here, on one thread, not per episode.
    for (auto& c : pool_->controllers) c = prototype->clone();
  }
  const std::vector<int>& order = ordered_jobs(jobs);
  const WorkerPool::Job job = [&](int worker, int k) {
    const int j = order[static_cast<std::size_t>(k)];
    const std::size_t episode = static_cast<std::size_t>(j) % episodes;
    const std::size_t draw = static_cast<std::size_t>(j) / episodes;
    const std::size_t v = episode / n_scen, s = episode % n_scen;
    EpisodeScore& e = slots[static_cast<std::size_t>(j)];
    e.scenario = options_.scenarios[s].name;
    e.variant = static_cast<int>(v);
    if (!valid) {
      e.ok = false;
      e.failure = "invalid controller: " + why;
      e.simulated_fraction = 0.0;
      e.cost = score(e, s);
      return;
    }
    sim::Scenario scenario = options_.scenarios[s];
    scenario.payload_kg += variants_[v].payload_offset_kg;
    sim::EpisodeOptions eo;
    eo.record = false;
    eo.rig.ideal = options_.rig == RigMode::ideal;
    if (options_.rig == RigMode::model) {
      // Exact sensors: the controller reads the true state; the D/A so fine that its
      // quantization is below round-off.
      eo.exact_sensors = true;
      for (plant::Channel* ch :
           {&eo.rig.sensors.force, &eo.rig.sensors.pressure, &eo.rig.sensors.position, &eo.rig.sensors.command}) {
        ch->noise_sigma = 0.0;
        ch->bits = 52;
      }
    }
    // The seed depends on the job only: the same noise whatever thread runs it.
    // Draw d has the noise a single draw has at seed + 1000 d (draw 0: the seed's own).
    eo.rig.seed = (options_.seed + kDrawSeedStride * draw) * 1000003ULL + static_cast<std::uint64_t>(episode);
    try {
      const sim::EpisodeResult r = sim::run_closed_loop(
          variants_[v].params, *pool_->controllers[static_cast<std::size_t>(worker)], scenario, eo);
      e.metrics = r.metrics;
      e.ok = r.ok;
      e.failure = r.failure;
      e.simulated_fraction = std::clamp(r.simulated_s / scenario.duration_s, 0.0, 1.0);
      if (e.ok && !(r.metrics.max_abs_n <= options_.max_error_n)) {
        e.ok = false;
        e.failure = "force error beyond max_error_n (" + std::to_string(options_.max_error_n) + " N)";
      }
      e.cost = score(e, s);
    } catch (const std::exception& ex) {
      e.ok = false;
      e.failure = std::string("simulation threw: ") + ex.what();
      e.simulated_fraction = 0.0;
      e.cost = score(e, s);
    }
  };
  pool_->workers.run(jobs, job);
  if (options_.noise_draws > 1) mean_over_draws(draws, out);
}

// Each episode's metrics become their mean over the draws (the cost is linear in them, so its
// score is the mean cost); the largest error is the largest of any draw. One failed draw fails
// the episode, at the shortest simulated fraction.
void Objective::mean_over_draws(const std::vector<EpisodeScore>& draws, std::vector<EpisodeScore>& out) const {
  const std::size_t episodes = out.size();
  const double n = static_cast<double>(options_.noise_draws);
  for (std::size_t i = 0; i < episodes; ++i) {
    EpisodeScore& e = out[i];
    e = EpisodeScore{draws[i].scenario, draws[i].variant, sim::Metrics{}, true, {}, 1.0, 0.0};
    for (int d = 0; d < options_.noise_draws; ++d) {
      const EpisodeScore& x = draws[static_cast<std::size_t>(d) * episodes + i];
      sim::Metrics& m = e.metrics;
      m.rmse_n += x.metrics.rmse_n / n;
      m.rmse_pct += x.metrics.rmse_pct / n;
      m.iae_ns += x.metrics.iae_ns / n;
      m.ise_n2s += x.metrics.ise_n2s / n;
      m.itae_ns2 += x.metrics.itae_ns2 / n;
      m.tv_per_s += x.metrics.tv_per_s / n;
      m.air_g += x.metrics.air_g / n;
      m.max_abs_n = std::max(m.max_abs_n, x.metrics.max_abs_n);
      if (!x.ok && e.ok) {
        e.ok = false;
        e.failure = "noise draw " + std::to_string(d + 1) + ": " + x.failure;
      }
      e.simulated_fraction = std::min(e.simulated_fraction, x.simulated_fraction);
    }
    e.cost = score(e, i % options_.scenarios.size());
  }
}

double Objective::score(const EpisodeScore& e, std::size_t scenario) const {
  if (!e.ok) return options_.failure_cost * (2.0 - e.simulated_fraction);
  const Scale& sc = scales_[scenario];
  const double cost = options_.error_weight * error_of(e.metrics, options_.error_metric) / sc.error +
                      options_.chattering_weight * e.metrics.tv_per_s / sc.chattering +
                      options_.air_weight * e.metrics.air_g / sc.air;
  // Never above the penalty, never NaN: a finite ordering even for absurd controllers.
  return std::isfinite(cost) ? std::min(cost, options_.failure_cost) : 2.0 * options_.failure_cost;
}

Evaluation Objective::evaluate(const controller::ControllerConfig& config) {
  Evaluation ev;
  run_episodes(config, ev.episodes, ev.draws);
  ++evaluations_;
  aggregate(ev);
  return ev;
}

void Objective::set_baselines(const Evaluation& baseline) {
  if (baseline.episodes.size() != variants_.size() * options_.scenarios.size())
    throw std::invalid_argument("Objective::set_baselines: the evaluation has another shape");
  baselines_.clear();
  for (const auto& e : baseline.episodes) baselines_.push_back(e.cost);
}

void Objective::aggregate(Evaluation& ev) const {
  const std::size_t n_scen = options_.scenarios.size();
  ev.variant_costs.assign(variants_.size(), 0.0);
  ev.failures = 0;
  std::vector<double> ratios(n_scen);
  for (std::size_t v = 0; v < variants_.size(); ++v) {
    for (std::size_t s = 0; s < n_scen; ++s) {
      const std::size_t j = v * n_scen + s;
      // kRatioFloor keeps a case the baseline does perfectly (cost 0: a reference that never
      // moves) at ratio 1 for a candidate that is as perfect, instead of 0/0.
      constexpr double kRatioFloor = 1e-6;
      ratios[s] = baselines_.empty() ? ev.episodes[j].cost
                                     : (ev.episodes[j].cost + kRatioFloor) / (baselines_[j] + kRatioFloor);
      if (!ev.episodes[j].ok) ++ev.failures;
    }
    // Without baselines there is no "worse than the start" to penalise: the plain mean.
    ev.variant_costs[v] =
        aggregate_cases(ratios, baselines_.empty() ? CaseAggregate::mean : options_.case_aggregate,
                        options_.regret_weight, options_.soft_max_temperature, options_.soft_max_mean_weight);
  }
  // Reductions in a fixed order: the result does not depend on which thread ran what.
  const double n = static_cast<double>(ev.variant_costs.size());
  const double mean = std::accumulate(ev.variant_costs.begin(), ev.variant_costs.end(), 0.0) / n;
  double var = 0.0;
  for (double c : ev.variant_costs) var += (c - mean) * (c - mean);
  const double std_dev = std::sqrt(var / n);
  switch (options_.aggregate) {
    case Aggregate::mean:
      ev.cost = mean;
      break;
    case Aggregate::mean_plus_k_std:
      ev.cost = mean + options_.k_std * std_dev;
      break;
    case Aggregate::worst:
      ev.cost = *std::max_element(ev.variant_costs.begin(), ev.variant_costs.end());
      break;
  }
}

}  // namespace pneuforce::tune
