#pragma once
// A deployment as runs of the database: the controller resolved (built-in, file or tuning run),
// the predicting model found through the lineage, the scenarios selected, the rig's checks made
// (rig/deploy.hpp) before anything is created, then one deployment run per scenario with every
// sample, the scenario metrics, the loop's timing, lineage to the tuning run and the
// sim-to-real gap. A signal ends the deployment after the scenario it interrupted.
#include <cstdio>
#include <string>
#include <vector>

#include "pneuforce/db/store.hpp"
#include "pneuforce/rig/deploy.hpp"

namespace pneuforce::workflow {

struct DeployRequest {
  std::string controller;              // "pi | smc | smfc | FILE.toml | RUN_ID"
  std::vector<std::string> scenarios;  // sim::scenarios_by_name; or
  std::string reference_csv;           // a reference t,f_ref
  double payload_kg = -1.0;            // < 0: the scenario's
  rig::DeployOptions rig;              // rig.controller is set from `controller`

  bool IsValid(std::string* error) const;
};

// The scenarios of a request (a CSV reference starts the simulated rig where it starts).
std::vector<sim::Scenario> select_scenarios(const DeployRequest& request);

// Throws InputError for bad options or a refused envelope, before any run is created.
std::vector<rig::DeploySummary> deploy(const DeployRequest& request, db::Store& store, std::FILE* progress);

}  // namespace pneuforce::workflow
