// Wall time of a whole identification (the three stages, covariance, free-run fits) on
// simulated-rig logs from a truth 30 % away from the start values, with Ceres on 2 threads.
#include <string>

#include <benchmark/benchmark.h>

#include "pneuforce/identify/experiment.hpp"
#include "pneuforce/identify/identify.hpp"
#include "pneuforce/identify/study.hpp"

namespace {
using pneuforce::plant::ParamId;
namespace id = pneuforce::identify;

std::vector<pneuforce::db::RigLog> logs(double duration_s) {
  std::vector<pneuforce::db::RigLog> out;
  const char* designs[3] = {"multisine", "random-steps", "chirp"};
  for (int i = 0; i < 3; ++i) {
    id::ExperimentOptions o;
    o.design = designs[i];
    o.duration_s = duration_s;
    o.payload_kg = i == 1 ? 3.0 : 0.0;
    o.seed = 21 + i;
    o.truth = id::far_truth();
    out.push_back(id::run_experiment(o).log);
  }
  return out;
}

// range(1): the statistical stopping rule's fraction of a standard error, in thousandths (0: off).
void BM_IdentifyThreeLogs(benchmark::State& state) {
  const auto estimation = logs(static_cast<double>(state.range(0)));
  id::IdentifyOptions options;
  options.parameters[static_cast<int>(ParamId::polytropic_n)].start = 1.04;
  options.num_threads = 2;
  options.stop_fraction_of_std_error = static_cast<double>(state.range(1)) / 1000.0;
  int capped = 0;
  int iterations = 0;
  bool ok = true;
  for (auto _ : state) {
    const auto r = id::identify(estimation, {}, options);
    ok = ok && r.summary.ok;
    iterations = 0;
    capped = 0;
    for (const auto& s : r.summary.stages) {
      iterations += s.iterations;
      capped += s.termination_type == id::Termination::iteration_cap ? 1 : 0;
      state.counters[std::string(id::to_string(s.stage)) + "_s"] = s.time_s;
      state.counters[std::string(id::to_string(s.stage)) + "_iterations"] = s.iterations;
    }
    benchmark::DoNotOptimize(r.params);
  }
  state.counters["solver_iterations"] = iterations;
  state.counters["stages_capped"] = capped;
  state.counters["ok"] = ok ? 1 : 0;
  state.counters["samples"] = 3.0 * static_cast<double>(state.range(0)) * 1000.0;
}
BENCHMARK(BM_IdentifyThreeLogs)
    ->Args({5, 0})
    ->Args({5, 100})
    ->Args({20, 0})
    ->Args({20, 100})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
