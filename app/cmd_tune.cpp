// pneuforce tune: tunes a controller on an identified plant (a run of the database or a
// parameter TOML), stores the tuning as a run and writes the tuned controller (docs/tuning.md).
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>

#include "command.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/db/stop_signal.hpp"
#include "pneuforce/db/store.hpp"
#include "pneuforce/workflow/tune.hpp"

namespace pneuforce::app {
namespace {

struct TuneCommandOptions {
  workflow::TuneChoices choices;
  std::string plant, out, db_path;
  bool json = false, quiet = false;
};

void print_progress(const tune::TuneProgress& p) {
  std::fprintf(stderr, "tune: %-6s %6lld/%lld evaluations  best %.6g  elapsed %.1f s  ETA %.1f s\n", p.stage.c_str(),
               p.evaluations, p.budget, p.best_cost, p.elapsed_s, p.eta_s);
}

void run(const TuneCommandOptions& o) {
  std::unique_ptr<db::Store> store = db::Store::open(o.db_path);
  workflow::TuneRequest request{o.plant, workflow::tune_options(o.choices), o.out, {}};
  auto last = std::chrono::steady_clock::now() - std::chrono::seconds(10);
  if (!o.quiet)
    request.progress = [&](const tune::TuneProgress& p) {
      const auto now = std::chrono::steady_clock::now();
      if (now - last > std::chrono::seconds(1) || p.evaluations == p.budget) print_progress(p), last = now;
    };
  const workflow::TuneOutcome out = workflow::run_tuning(*store, std::move(request), o.quiet ? nullptr : stderr);
  if (o.json)
    std::cout << workflow::outcome_json(out) << "\n";
  else
    std::cout << out.result.summary.FullReport();
  if (!o.quiet) {
    std::fprintf(stderr, "tune: %s\n", out.result.summary.BriefReport().c_str());
    for (const auto& w : out.written) std::fprintf(stderr, "tune: wrote %s\n", w.c_str());
    std::fprintf(stderr, "tune: stored as run %s in %s\n", out.run_id.c_str(), store->path().c_str());
  }
  if (out.termination == workflow::Termination::interrupted)
    throw CommandFailed(130, "tune: " + db::stop_reason() + "; the best so far is stored in run " + out.run_id);
}

void setup(CLI::App& root) {
  auto o = std::make_shared<TuneCommandOptions>();
  CLI::App* cmd =
      root.add_subcommand("tune", "Tune a controller on an identified plant with NLopt and store the tuning run");
  cmd->add_option("--plant", o->plant,
                  "Identification run id, a plant parameter TOML file, or reference, simulated-rig")
      ->required();
  cmd->add_option("--warm-start", o->choices.warm_starts,
                  "A tuned controller TOML to start from too, embedded in this kind (repeatable; an SMC is an SMFC "
                  "with fixed gains)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--yardstick", o->choices.yardstick,
                  "Each case's cost against: reference (default: the hand-set SMFC with equivalent control, the "
                  "same for every controller) or start (the start scores 1)")
      ->check(CLI::IsMember({"reference", "start"}));
  cmd->add_option("--controller", o->choices.controller,
                  "What to tune (docs/tuning.md, \"Presets\"): smfc, pi, smc, model-based-smc or smfc-fixed-gains")
      ->check(CLI::IsMember({"smfc", "pi", "smc", "model-based-smc", "smfc-fixed-gains"}))
      ->capture_default_str()
      ->each([o](const std::string&) { o->choices.controller_given = true; });
  cmd->add_flag("--no-equivalent", o->choices.no_equivalent,
                "Feedback only: no equivalent control from the plant (the model-based SMC always has it)");
  cmd->add_option("--holdout", o->choices.holdout,
                  "Held-out scenarios scored at the start and the end, never searched "
                  "(comma separated, or none; default sine-1hz, sine-3hz, multisine, smooth-steps at 1.5 kg)")
      ->delimiter(',');
  cmd->add_option("--validation", o->choices.validation,
                  "Validation scenarios that choose among the local searches' results, never searched "
                  "(comma separated, or none; default smooth-steps-p0.5, multisine-p2.5, sine-1.5hz-p2.5)")
      ->delimiter(',');
  cmd->add_option("--start", o->choices.start,
                  "Start from this controller TOML (default: the kind's built-in defaults)");
  cmd->add_option("--scenarios", o->choices.scenarios,
                  "Scenarios of the objective (comma separated; default the six reference cases)")
      ->delimiter(',');
  cmd->add_option("--budget", o->choices.budget, "Objective evaluations in all (default 3000)");
  cmd->add_option("--restarts", o->choices.restarts,
                  "Independent searches sharing the budget, each with its own noise seed; the best on the "
                  "in-sample + validation cases is kept (default 3)")
      ->check(whole_number_at_least(1));
  cmd->add_flag("--no-pareto-stage", o->choices.no_pareto_stage,
                "Skip the Pareto stage: what the search leaves of the budget is not spent lowering the other "
                "cases against its result");
  cmd->add_option("--robust", o->choices.robust,
                  "Plant variants drawn from the identification covariance (0: nominal only)");
  cmd->add_option("--time-limit", o->choices.time_limit_s, "Stop after this many seconds, keeping the best (0: none)");
  cmd->add_option("--global", o->choices.global,
                  "Global algorithm: GN_CRS2_LM, GN_ISRES, GN_DIRECT_L, G_MLSL_LDS or none");
  cmd->add_option("--local", o->choices.local, "Local polish: LN_BOBYQA, LN_SBPLX, LN_NELDERMEAD or none");
  cmd->add_flag("--noise", o->choices.noise, "Simulate with the rig's sensor noise and 12-bit converters (seeded)");
  cmd->add_option("--noise-draws", o->choices.noise_draws,
                  "With --noise: noise realisations each evaluation is scored on (their mean)")
      ->check(CLI::Range(1, 1000));
  cmd->add_flag("--ideal", o->choices.ideal, "Simulate the plant alone: no valve deadband or lag, exact sensors");
  cmd->add_option("--config", o->choices.config,
                  "Tuning configuration TOML ([search], [objective], [parameters], [robust])");
  cmd->add_option("--out", o->out,
                  "Write the tuned controller to PREFIX.toml (and each fuzzy system to PREFIX.<system>.fll/.fis)");
  cmd->add_option("--seed", o->choices.seed, "Seed of the search, the noise and the robust draws")
      ->each([o](const std::string&) { o->choices.seed_given = true; });
  add_db_option(cmd, &o->db_path);
  add_json_option(cmd, &o->json);
  add_quiet_option(cmd, &o->quiet);
  cmd->callback([o] { run(*o); });
}

const bool registered = register_command("tune", setup);

}  // namespace
}  // namespace pneuforce::app
