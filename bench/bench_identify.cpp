// Wall time of a whole identification (the three stages, covariance, free-run fits) on
// simulated-rig logs from a truth 30 % away from the start values, with Ceres on 2 threads.
#include <cmath>
#include <cstdio>
#include <cstdlib>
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
// range(2): the speed options, a bit mask: 1 the valves stage as equation error, 2 the friction
// grid, 4 start at the truth (a diagnostic), 8 the joint state pass, 16 the friction restart (on by default:
// opts 25 is the default configuration, opts 9 the same without the restart); range(3): the joint
// stage's coarse segment stride (1: off). PNEUFORCE_BENCH_REPORT=1 prints each result's brief report and its errors
// against the truth on stderr.
void BM_IdentifyThreeLogs(benchmark::State& state) {
  const auto estimation = logs(static_cast<double>(state.range(0)));
  id::IdentifyOptions options;
  options.parameters[static_cast<int>(ParamId::polytropic_n)].start = 1.04;
  options.num_threads = 2;
  options.stop_fraction_of_std_error = static_cast<double>(state.range(1)) / 1000.0;
  options.valves_equation_error = (state.range(2) & 1) != 0;
  options.friction_grid = (state.range(2) & 2) != 0;
  options.joint_state_pass = (state.range(2) & 8) != 0;
  options.friction_restart = (state.range(2) & 16) != 0;
  options.coarse_segment_stride = static_cast<int>(state.range(3));
  if ((state.range(2) & 4) != 0)  // diagnostic: start every free parameter at the truth
    for (int i = 0; i < pneuforce::plant::kParamCount; ++i)
      if (options.parameters[i].free) options.parameters[i].start = id::far_truth().values[i];
  if (std::getenv("PNEUFORCE_BENCH_PROGRESS"))
    options.progress = [](const id::ProgressEvent& e) {
      std::fprintf(stderr, "%s %d cost %.6g step %.3g at %.1f s\n", id::to_string(e.stage), e.iteration, e.cost,
                   e.step_norm, e.elapsed_s);
    };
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
      std::string name = id::to_string(s.stage);
      if (s.method == "equation error") name += "_ee";
      if (s.method.find("states only") != std::string::npos) name += "_states";
      const std::size_t part = s.method.find("first 1/");
      if (part != std::string::npos) name += "_1/" + s.method.substr(part + 8, s.method.find(' ', part + 8) - part - 8);
      state.counters[name + "_s"] = s.time_s;
      state.counters[name + "_iterations"] = s.iterations;
    }
    if (std::getenv("PNEUFORCE_BENCH_REPORT")) {
      const auto truth = id::far_truth();
      int covered = 0, free = 0;
      std::fprintf(stderr, "%s\n", r.summary.BriefReport().c_str());
      for (const auto& e : r.estimates) {
        if (e.fixed) continue;
        ++free;
        const double t = truth[e.id];
        const bool in = t >= e.ci_low && t <= e.ci_high;
        covered += in ? 1 : 0;
        std::fprintf(stderr, "  %-16s error %+8.3f %%  se %7.3f %%  (error/se %+6.2f) %s\n", e.name.c_str(),
                     100.0 * (e.estimate / t - 1.0), 100.0 * e.std_error / t, (e.estimate - t) / e.std_error,
                     in ? "" : "MISS");
      }
      std::fprintf(stderr, "  covered %d / %d\n", covered, free);
      for (const auto& s : r.summary.stages) {
        std::fprintf(stderr, "  -- %s (%s)\n", id::to_string(s.stage), s.method.c_str());
        std::size_t at = 0;
        while (at < s.full_report.size()) {
          const std::size_t eol = s.full_report.find('\n', at);
          const std::string line = s.full_report.substr(at, eol - at);
          if (line.find("evaluation") != std::string::npos || line.find("steps") != std::string::npos ||
              line.find("Linear solver  ") != std::string::npos || line.find("Total") != std::string::npos)
            std::fprintf(stderr, "  %s\n", line.c_str());
          if (eol == std::string::npos) break;
          at = eol + 1;
        }
      }
    }
    benchmark::DoNotOptimize(r.params);
  }
  state.counters["solver_iterations"] = iterations;
  state.counters["stages_capped"] = capped;
  state.counters["ok"] = ok ? 1 : 0;
  state.counters["samples"] = 3.0 * static_cast<double>(state.range(0)) * 1000.0;
}
BENCHMARK(BM_IdentifyThreeLogs)
    ->ArgNames({"s", "stop", "opts", "stride"})
    // Everything off (the fit before issue 14's speed work), the defaults without the friction restart, the
    // defaults (20 s), the defaults without the restart and with the grid.
    ->Args({5, 0, 0, 1})
    ->Args({20, 0, 0, 1})
    ->Args({5, 100, 9, 4})
    ->Args({20, 100, 9, 4})
    ->Args({20, 100, 25, 4})
    ->Args({5, 100, 11, 4})
    ->Args({20, 100, 11, 4})
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
