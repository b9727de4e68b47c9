// pneuforce demo: the whole workbench on a simulated lab rig unlike its defaults (the chain in
// demo.hpp): identified against true values, each controller tuned and deployed in and out of
// sample, then the headline table and the verdict (last, where the eye lands), and the details.
#include <iostream>
#include <memory>

#include "command.hpp"
#include "demo.hpp"
#include "demo_view.hpp"

namespace pneuforce::app {
namespace {

void run(const DemoOptions& o) {
  const DemoResult r = run_demo(o);
  if (o.json)
    std::cout << demo_json(r, o).dump(2) << "\n";
  else
    print_demo(r, o);
}

void setup(CLI::App& root) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = root.add_subcommand("demo",
                                      "The whole chain on a simulated lab rig: experiments, identify, tune, deploy in "
                                      "and out of sample, verdict, report");
  cmd->add_option("--out-dir", o->out_dir, "Folder for the report and the identified/tuned files")
      ->capture_default_str();
  cmd->add_option("--rig", o->rig, "Simulated rig of the experiments and deployments (sim, sim:lab)")
      ->capture_default_str();
  cmd->add_option("--budget", o->budget,
                  "Objective evaluations per tuning, one search (default 0: pneuforce tune's default, 3000 in three "
                  "restarts)")
      ->check(whole_number_at_least(0))
      ->capture_default_str();
  cmd->add_option("--global", o->global_algorithm, "Global search of each tuning (default: tune's)");
  cmd->add_option("--experiment-s", o->experiment_s, "Length of each identification experiment, s")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the experiments and the searches")->capture_default_str();
  add_db_option(cmd, &o->db);
  add_json_option(cmd, &o->json);
  add_quiet_option(cmd, &o->quiet);
  cmd->callback([o] { run(*o); });
}

const bool registered = register_command("demo", setup);

}  // namespace
}  // namespace pneuforce::app
