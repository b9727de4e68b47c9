// Real-time factor of the plant: a 10 s closed-loop sine-low episode on the simulated rig (lag,
// deadband, noise, 12-bit quantization) under the PI baseline, simulated seconds per CPU second,
// one thread; with the production integrator (IntegratorOptions{}) and, for comparison, RK4 at
// 100 us. Plus one plant period of each, on commands like the closed loop's.
#include <benchmark/benchmark.h>

#include <cmath>

#include "pneuforce/controller/pi.hpp"
#include "pneuforce/plant/integrator.hpp"
#include "pneuforce/sim/episode.hpp"

using namespace pneuforce;

namespace {
plant::IntegratorOptions rk4_100us() {
  plant::IntegratorOptions o;
  o.method = plant::Method::rk4;
  o.max_step_s = 1.0e-4;
  return o;
}

void closed_loop_sine_low(benchmark::State& state, const plant::IntegratorOptions& integrator) {
  const plant::Params truth = plant::simulated_rig_params();
  const sim::Scenario scenario = *sim::find_scenario("sine-low");
  sim::EpisodeOptions options;
  options.record = false;
  options.rig.integrator = integrator;
  controller::PiController pi(controller::PiConfig{});
  double simulated = 0.0;
  for (auto _ : state) {
    auto result = sim::run_closed_loop(truth, pi, scenario, options);
    benchmark::DoNotOptimize(result.metrics.iae_ns);
    simulated += result.simulated_s;
  }
  state.counters["realtime_factor"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}

// Commands of the size and rhythm PI sends (a 0.5 Hz swing plus a period-to-period flip), from
// a fresh contact every 10 s so that the state never settles into denormal territory.
void plant_period(benchmark::State& state, const plant::IntegratorOptions& integrator) {
  const plant::Model<double> model(plant::simulated_rig_params());
  plant::Data<double> data;
  const plant::State<double> start = plant::initial_state(model, 50.0);
  plant::reset(data, start);
  long long k = 0;
  for (auto _ : state) {
    if (k % 10000 == 0) plant::reset(data, start);
    const double t = 1.0e-3 * static_cast<double>(k % 10000);
    const double u = 0.05 * std::sin(3.14159265358979 * t) + ((k & 1) ? 0.01 : -0.01);
    plant::step(model, data, u, -u, 1.0e-3, integrator);
    benchmark::DoNotOptimize(data.state.x);
    ++k;
  }
}
}  // namespace

static void BM_ClosedLoopSineLow(benchmark::State& state) { closed_loop_sine_low(state, {}); }
BENCHMARK(BM_ClosedLoopSineLow)->Unit(benchmark::kMillisecond);

static void BM_ClosedLoopSineLowRk4_100us(benchmark::State& state) { closed_loop_sine_low(state, rk4_100us()); }
BENCHMARK(BM_ClosedLoopSineLowRk4_100us)->Unit(benchmark::kMillisecond);

static void BM_PlantPeriod(benchmark::State& state) { plant_period(state, {}); }
BENCHMARK(BM_PlantPeriod);

static void BM_PlantPeriodRk4_100us(benchmark::State& state) { plant_period(state, rk4_100us()); }
BENCHMARK(BM_PlantPeriodRk4_100us);

BENCHMARK_MAIN();
