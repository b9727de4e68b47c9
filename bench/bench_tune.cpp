// Tuning throughput (docs/benchmarks.md, "Tuning"): closed-loop episodes per second, on one
// core and through the objective's pool on every core, and the time of 2,000 evaluations of
// the six-case objective. The objective path is the one tune() runs: rig mode "model" (the
// simulated rig's plant with its valve deadband and lag, exact sensors), metrics only
// (record = false), a controller built from its configuration per evaluation.
#include <benchmark/benchmark.h>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/sim/episode.hpp"
#include "pneuforce/tune/objective.hpp"

namespace {

using pneuforce::controller::builtin_controller_config;
namespace tune = pneuforce::tune;
namespace sim = pneuforce::sim;

std::vector<tune::PlantVariant> nominal() {
  return {tune::PlantVariant{"nominal", pneuforce::plant::simulated_rig_params(), 0.0}};
}

const char* kind_of(const benchmark::State& state) {
  static const char* kinds[] = {"pi", "smc", "smfc"};
  return kinds[state.range(0)];
}

// One 10-second episode (sine-low) on one core.
void BM_Episode10s(benchmark::State& state) {
  auto controller = pneuforce::controller::make_controller(builtin_controller_config(kind_of(state)));
  const sim::Scenario scenario = *sim::find_scenario("sine-low");
  sim::EpisodeOptions options;
  options.record = false;
  for (auto* ch : {&options.rig.sensors.force, &options.rig.sensors.pressure, &options.rig.sensors.position,
                   &options.rig.sensors.command}) {
    ch->noise_sigma = 0.0;  // as the objective's "model" mode
    ch->bits = 52;
  }
  for (auto _ : state) {
    const auto r = sim::run_closed_loop(pneuforce::plant::simulated_rig_params(), *controller, scenario, options);
    benchmark::DoNotOptimize(r.metrics.iae_ns);
  }
  state.SetLabel(kind_of(state));
  state.counters["episodes_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Episode10s)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// Eight 10-second episodes per evaluation through the objective's pool on two threads.
void BM_ParallelEpisodes10s(benchmark::State& state) {
  tune::ObjectiveOptions o;
  o.scenarios.assign(8, *sim::find_scenario("sine-low"));
  o.normalisation = tune::Normalisation::range_duration;
  o.threads = 2;
  tune::Objective objective(nominal(), o);
  const auto config = builtin_controller_config(kind_of(state));
  for (auto _ : state) benchmark::DoNotOptimize(objective.cost(config));
  state.SetLabel(std::string(kind_of(state)) + ", 2 threads");
  state.counters["episodes_per_s"] =
      benchmark::Counter(8.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ParallelEpisodes10s)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The default objective: the six reference cases (38 s simulated), two threads.
void BM_SixCaseObjective(benchmark::State& state) {
  tune::ObjectiveOptions o;
  o.threads = 2;
  tune::Objective objective(nominal(), o);
  const auto config = builtin_controller_config(kind_of(state));
  for (auto _ : state) benchmark::DoNotOptimize(objective.cost(config));
  state.SetLabel(std::string(kind_of(state)) + ", 2 threads");
  state.counters["evals_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["s_per_2000_evals"] = benchmark::Counter(static_cast<double>(state.iterations()) / 2000.0,
                                                          benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_SixCaseObjective)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
