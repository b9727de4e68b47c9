// One Mamdani evaluation and one controller step (SMFC with shared and with separate valve
// tuners, with and without the equivalent control, SMC, PI), in ns. The inputs cycle through a precomputed noisy
// sequence so that every branch of the centroid and of the law is taken, as in a run.
#include <cmath>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "pneuforce/controller/config.hpp"
#include "pneuforce/controller/fuzzy_tuner.hpp"
#include "pneuforce/controller/sliding_mode.hpp"

namespace {

using namespace pneuforce::controller;

std::vector<double> inputs(std::size_t n) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> z(n);
  for (double& v : z) v = u(rng);
  return z;
}

void BM_MamdaniEvaluate(benchmark::State& state) {
  FuzzySystemConfig c;
  if (state.range(0) == 1) {  // a tuned-looking, non-uniform partition
    c.in_b1 = 0.12;
    c.in_b2 = 0.55;
    c.out_b1 = 0.4;
    c.out_b2 = 0.71;
  }
  const auto system = make_four_set_system(c);
  const auto z = inputs(4096);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(system.evaluate(z[k]));
    k = (k + 1) & 4095;
  }
  state.SetLabel(state.range(0) == 1 ? "non-uniform partition" : "uniform partition");
}
BENCHMARK(BM_MamdaniEvaluate)->Arg(0)->Arg(1);

struct Run {
  std::vector<Measurement> m;
  std::vector<Reference> r;
};

Run sine_run(std::size_t n) {
  std::mt19937_64 rng(2);
  std::normal_distribution<double> noise(0.0, 5.0);
  Run run;
  for (std::size_t k = 0; k < n; ++k) {
    const double t = k * 1e-3;
    Reference r;
    r.f = 150.0 - 100.0 * std::cos(2.0 * M_PI * 2.0 * t);
    const double w = 2.0 * M_PI * 2.0;
    r.df = 100.0 * w * std::sin(w * t);
    r.ddf = 100.0 * w * w * std::cos(w * t);
    r.dddf = -100.0 * w * w * w * std::sin(w * t);
    r.has_derivatives = true;
    Measurement m;
    m.t = t;
    m.f = r.f - 20.0 * std::sin(2.0 * M_PI * 2.0 * t - 0.3) + noise(rng);
    m.x = 0.04 + m.f / 1e4;
    // Chamber pressures near the static balance (the equivalent control reads them).
    m.p2 = 3.0e5 + 300.0 * noise(rng);
    m.p1 = 101325.0 + (m.f + 6.28e-4 * (m.p2 - 101325.0)) / 8.04e-4;
    run.m.push_back(m);
    run.r.push_back(r);
  }
  return run;
}

void bench_step(benchmark::State& state, Controller& c) {
  const Run run = sine_run(8192);
  c.reset(run.m[0], run.r[0]);
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(c.step(run.m[k], run.r[k]));
    if (++k == run.m.size()) {
      k = 0;
      c.reset(run.m[0], run.r[0]);
    }
  }
}

void BM_SmfcStepShared(benchmark::State& state) {
  SmfcController c(SmfcConfig{});
  bench_step(state, c);
  state.SetLabel("4 tuners (valve 2 shares valve 1's)");
}
BENCHMARK(BM_SmfcStepShared);

void BM_SmfcStepSeparate(benchmark::State& state) {
  SmfcConfig config;
  config.share_valve_tuners = false;
  config.friction.enabled = state.range(0) == 1;
  SmfcController c(config);
  bench_step(state, c);
  state.SetLabel(config.friction.enabled ? "7 tuners, friction compensation on" : "7 tuners (c1 + 3 per valve)");
}
BENCHMARK(BM_SmfcStepSeparate)->Arg(0)->Arg(1);

// u = u_eq + u_fuzzy: the plant inverse (preview, motion, friction, chamber flows, two flow-law
// and deadband inverses) on top of the fuzzy law.
void BM_SmfcStepEquivalent(benchmark::State& state) {
  SmfcConfig config;
  config.share_valve_tuners = state.range(0) == 0;
  config.equivalent.enabled = true;
  SmfcController c(config);
  bench_step(state, c);
  state.SetLabel(config.share_valve_tuners ? "4 tuners + equivalent control" : "7 tuners + equivalent control");
}
BENCHMARK(BM_SmfcStepEquivalent)->Arg(0)->Arg(1);

// The same with the active damping on (the net force error washed out, two more flow-law
// inverses per step).
void BM_SmfcStepEquivalentDamped(benchmark::State& state) {
  SmfcConfig config;
  config.equivalent.enabled = true;
  config.equivalent.damping_per_s = 10.0;
  SmfcController c(config);
  bench_step(state, c);
  state.SetLabel("4 tuners + equivalent control + active damping");
}
BENCHMARK(BM_SmfcStepEquivalentDamped);

// The same with its eps and damping on the reference's filtered rate (one filter step, two
// interpolations and a call that sets the damping).
void BM_SmfcStepRateScheduled(benchmark::State& state) {
  SmfcConfig config;
  config.equivalent.enabled = true;
  config.rate_schedule = {.enabled = true,
                          .eps_at_rest = 30.0,
                          .eps_in_motion = 5.0,
                          .damping_at_rest_per_s = 2.0,
                          .damping_in_motion_per_s = 30.0};
  SmfcController c(config);
  bench_step(state, c);
  state.SetLabel("4 tuners + equivalent control + rate-scheduled eps and damping");
}
BENCHMARK(BM_SmfcStepRateScheduled);

void BM_PiStepEquivalent(benchmark::State& state) {
  PiConfig config;
  config.equivalent.enabled = true;
  PiController c(config);
  bench_step(state, c);
  state.SetLabel("PI + equivalent control");
}
BENCHMARK(BM_PiStepEquivalent);

void BM_SmcStep(benchmark::State& state) {
  SmcController c(SmcConfig{});
  bench_step(state, c);
}
BENCHMARK(BM_SmcStep);

void BM_PiStep(benchmark::State& state) {
  PiController c(PiConfig{});
  bench_step(state, c);
}
BENCHMARK(BM_PiStep);

}  // namespace

BENCHMARK_MAIN();
