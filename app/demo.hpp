#pragma once
// The demo's chain: identification experiments on the simulated rig, identification, tuning of
// the SMFC and of the PI and SMC baselines on the identified model, deployment of all of them
// and of the paper-default SMFC on the six reference cases, and a report. Every step is a run
// in the database made by the same command a user would type (this binary as a child), so
// that the lineage and the numbers are the ones those commands give.
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

namespace pneuforce::app {

struct DemoOptions {
  std::string db, out_dir = "pneuforce-demo";
  // The designs and payloads of the identification evidence (docs/identification.md): the
  // 3 kg random steps make the mass and the friction visible; validation on an unseen payload.
  std::vector<std::pair<std::string, double>> designs{{"multisine", 0.0}, {"random-steps", 3.0}, {"chirp", 0.0}};
  std::pair<std::string, double> validation_design{"multisine", 1.0};
  double experiment_s = 10.0;
  // A modest budget, spent on a local polish from each kind's hand-set start: docs/tuning.md
  // shows the global search wasting a small budget in the SMFC's 29 dimensions.
  long long budget = 300;
  std::string global_algorithm = "none";
  std::uint64_t seed = 1;
  bool json = false, quiet = false;
};

struct Deployment {
  std::string label, source;                          // label in the table; --controller argument
  std::map<std::string, nlohmann::json> by_scenario;  // scenario -> deploy's JSON summary
};

struct DemoResult {
  std::vector<std::string> estimation;  // experiment runs
  std::string validation, identification, report_path;
  std::vector<Deployment> deployments;
  std::vector<std::string> scenarios;  // in the order deploy ran them
  double elapsed_s = 0.0;
};

// Throws CommandFailed naming the stage that failed; the runs made so far stay in the database.
DemoResult run_demo(const DemoOptions& options);

}  // namespace pneuforce::app
