// Tuning throughput (docs/benchmarks.md, "Tuning"): closed-loop episodes per second, on one
// core and through the objective's pool on every core, and the time of 2,000 evaluations of
// the six-case objective. The objective path is the one tune() runs: rig mode "model" (the
// simulated rig's plant with its valve deadband and lag, exact sensors), metrics only
// (record = false), a controller built from its configuration per evaluation.
#include <benchmark/benchmark.h>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/sim/episode.hpp"
#include "pneuforce/tune/objective.hpp"
#include "pneuforce/tune/presets.hpp"

namespace {

using pneuforce::controller::builtin_controller_config;
namespace tune = pneuforce::tune;
namespace sim = pneuforce::sim;

std::vector<tune::PlantVariant> nominal() {
  return {tune::PlantVariant{"nominal", pneuforce::plant::simulated_rig_params(), 0.0}};
}

const char* kind_of(const benchmark::State& state) {
  static const char* kinds[] = {"pi", "smc", "smfc", "smfc+eq", "smfc+eq+damping"};
  return kinds[state.range(0)];
}

// 0-2: the built-in PI, SMC, SMFC; 3: the SMFC with equivalent control (a tuning's start); 4: the
// same with the active damping on (what a tuning evaluates once its damping is above 0).
pneuforce::controller::ControllerConfig config_of(const benchmark::State& state) {
  if (state.range(0) >= 3) {
    auto c = tune::make_preset(tune::Preset::smfc, pneuforce::plant::simulated_rig_params(), true).start;
    if (state.range(0) == 4) c.smfc.equivalent.damping_per_s = 10.0;
    return c;
  }
  return builtin_controller_config(kind_of(state));
}

// One 10-second episode (sine-low) on one core; second argument 1: exact sensors (the
// objective's model mode since they exist), 0: 52-bit noise-free sensors read through the rig.
void BM_Episode10s(benchmark::State& state) {
  auto controller = pneuforce::controller::make_controller(config_of(state));
  const sim::Scenario scenario = *sim::find_scenario("sine-low");
  sim::EpisodeOptions options;
  options.record = false;
  options.exact_sensors = state.range(1) != 0;
  for (auto* ch : {&options.rig.sensors.force, &options.rig.sensors.pressure, &options.rig.sensors.position,
                   &options.rig.sensors.command}) {
    ch->noise_sigma = 0.0;  // as the objective's "model" mode
    ch->bits = 52;
  }
  for (auto _ : state) {
    const auto r = sim::run_closed_loop(pneuforce::plant::simulated_rig_params(), *controller, scenario, options);
    benchmark::DoNotOptimize(r.metrics.iae_ns);
  }
  state.SetLabel(std::string(kind_of(state)) + (options.exact_sensors ? ", exact sensors" : ", sensors read"));
  state.counters["episodes_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Episode10s)->ArgsProduct({{0, 1, 2, 3}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime();

// Eight 10-second episodes per evaluation through the objective's pool on two threads.
void BM_ParallelEpisodes10s(benchmark::State& state) {
  tune::ObjectiveOptions o;
  o.scenarios.assign(8, *sim::find_scenario("sine-low"));
  o.normalisation = tune::Normalisation::range_duration;
  o.threads = 2;
  tune::Objective objective(nominal(), o);
  const auto config = config_of(state);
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
  const auto config = config_of(state);
  for (auto _ : state) benchmark::DoNotOptimize(objective.cost(config));
  state.SetLabel(std::string(kind_of(state)) + ", 2 threads");
  state.counters["evals_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["s_per_2000_evals"] = benchmark::Counter(static_cast<double>(state.iterations()) / 2000.0,
                                                          benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_SixCaseObjective)->Arg(0)->Arg(1)->Arg(2)->Arg(3)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
