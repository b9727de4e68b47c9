// The rig loop's cost per control period on this machine: the whole period (sim backend read,
// supervisor, SMFC step, rate limit, write and plant advance, push into the database's sample
// ring) run by run_loop at fast pace, and its parts on their own. At 1 kHz the budget is
// 1000 us; what a real rig adds is the card's conversion time and the kernel's wake-up latency
// (docs/rig.md).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "pneuforce/controller/factory.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/plant/params.hpp"
#include "pneuforce/rig/loop.hpp"
#include "pneuforce/rig/sim_backend.hpp"
#include "pneuforce/rig/supervisor.hpp"
#include "pneuforce/sim/scenario.hpp"

using namespace pneuforce;

namespace {

sim::Scenario one_second_sine() {
  sim::Scenario s = *sim::find_scenario("sine-high");
  s.duration_s = 1.0;
  return s;
}

// Whole periods through run_loop: 1000 per benchmark iteration, with the real sample writer.
void BM_RigLoopPeriod_SimSmfc(benchmark::State& state) {
  const std::string path = (std::filesystem::temp_directory_path() / "pneuforce-bench-rig.db").string();
  std::filesystem::remove(path);
  auto store = db::Store::open(path);
  const std::string id = store->create_run({db::RunKind::deployment, "bench", "{}", std::nullopt, ""});
  auto writer = store->open_sample_writer(id, rig::sample_columns(false));
  const sim::Scenario scenario = one_second_sine();
  const auto smfc = controller::make_builtin_controller("smfc");
  rig::LoopOptions options;
  options.pace = rig::Pace::fast;
  options.ramp_in_s = options.ramp_out_s = 0.0;
  rig::Limits limits;
  limits.max_consecutive_overruns = 0;  // a benchmark host may be busy; never trip on it
  long long periods = 0;
  for (auto _ : state) {
    state.PauseTiming();
    rig::SimBackendOptions o;
    o.initial_force_n = scenario.f0_n;
    rig::SimBackend backend(plant::simulated_rig_params(), o);
    backend.configure();
    rig::Supervisor supervisor(limits, 1e-3, false);
    auto c = smfc->clone();
    state.ResumeTiming();
    const rig::LoopResult r = rig::run_loop({backend, c.get(), supervisor, writer.get(), nullptr}, scenario, options);
    benchmark::DoNotOptimize(r.metrics.rmse_n);
    periods += r.timing.periods;
  }
  writer->flush();
  // CPU seconds per control period (Google Benchmark's rates are per CPU second).
  state.counters["cpu_per_period"] =
      benchmark::Counter(static_cast<double>(periods), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  store->finish_run(id, db::RunStatus::finished);
  std::filesystem::remove(path);
}
BENCHMARK(BM_RigLoopPeriod_SimSmfc)->Unit(benchmark::kMillisecond);

// The controller's share: one SMFC step on a moving measurement.
void BM_SmfcStep(benchmark::State& state) {
  auto c = controller::make_builtin_controller("smfc");
  const sim::Scenario scenario = one_second_sine();
  c->reset({0.0, 50.0, 3.3e5, 3.0e5, 0.045}, scenario.at(0.0));
  long long k = 0;
  for (auto _ : state) {
    const double t = static_cast<double>(k++ % 1000) * 1e-3;
    const controller::Reference r = scenario.at(t);
    benchmark::DoNotOptimize(c->step({t, r.f - 5.0, 3.3e5, 3.0e5, 0.045}, r));
  }
}
BENCHMARK(BM_SmfcStep);

// The simulated rig's share: read the sensors, write the commands, advance the plant 1 ms.
void BM_SimBackendReadWrite(benchmark::State& state) {
  rig::SimBackendOptions o;
  o.initial_force_n = 150.0;
  rig::SimBackend backend(plant::simulated_rig_params(), o);
  backend.configure();
  backend.activate();
  long long k = 0;
  rig::RigSample s;
  for (auto _ : state) {
    if (k % 10000 == 0) {  // a fresh contact now and then, so the state never settles
      backend.configure();
      backend.activate();
      k = 0;
    }
    const double t = static_cast<double>(k) * 1e-3;
    backend.read(t, &s);
    const double u = 0.1 * ((k / 250) % 2 ? 1.0 : -1.0);
    backend.write(t, {u, -u});
    ++k;
    benchmark::DoNotOptimize(s.f);
  }
}
BENCHMARK(BM_SimBackendReadWrite);

// The supervisor's share: every per-period check on a healthy sample.
void BM_SupervisorPeriod(benchmark::State& state) {
  rig::Supervisor supervisor(rig::Limits{}, 1e-3, false);
  supervisor.reset({});
  long long k = 0;
  for (auto _ : state) {
    rig::RigSample s;
    s.t = static_cast<double>(k) * 1e-3;
    s.f = 150.0 + static_cast<double>(k % 7);
    s.p1 = 3.5e5 + static_cast<double>(k % 5) * 244.0;
    s.p2 = 3.0e5 + static_cast<double>(k % 3) * 244.0;
    s.x = 0.045;
    rig::RigCommand c{0.1, -0.1};
    benchmark::DoNotOptimize(supervisor.check_sample(s));
    benchmark::DoNotOptimize(supervisor.limit_command(&c, s.t));
    benchmark::DoNotOptimize(supervisor.check_valves(s, c));
    ++k;
  }
}
BENCHMARK(BM_SupervisorPeriod);

}  // namespace

BENCHMARK_MAIN();
