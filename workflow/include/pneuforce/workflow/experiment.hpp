#pragma once
// An identification experiment on the simulated rig as an experiment run: its samples, its
// configuration and the truth it was made from (as fixed parameters).
#include <cstdio>
#include <string>

#include "pneuforce/db/store.hpp"
#include "pneuforce/identify/experiment.hpp"
#include "pneuforce/plant/params.hpp"

namespace pneuforce::workflow {

struct ExperimentRequest {
  identify::ExperimentOptions options;
  std::string rig = "sim";  // "sim" or "sim:NAME" (parse_sim_rig); real rigs' logs are imported
  std::string truth_path;   // where options.truth came from ("" = the spec's simulated rig)
  std::string out_csv;      // also write the rig log here
};

struct ExperimentOutcome {
  std::string run_id;
  identify::ExperimentResult result;
};

// "sim" (the spec's simulated rig) or "sim:NAME" for a named simulated rig
// (plant::sim_rig_names()); its truth. InputError naming `option` and listing the names otherwise.
plant::Params parse_sim_rig(const std::string& rig, const std::string& option);

// The run ends finished when the experiment ran, failed with its failure otherwise.
ExperimentOutcome run_experiment(db::Store& store, const ExperimentRequest& request, std::FILE* progress);

}  // namespace pneuforce::workflow
