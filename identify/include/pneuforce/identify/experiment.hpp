#pragma once
// Identification experiments on the simulated rig, each under a safe closed loop so that the
// piston stays inside the stroke (and, for the contact designs, in contact):
//   chirp          PI tracking a force chirp + a differential command chirp 1..40 Hz
//   multisine      PI tracking a force multisine + a command multisine 2..45 Hz
//   random-steps   PI tracking random force steps + a random-binary command dither
//   free-motion    out of contact: a position loop on measured x and p1, p2 moving the piston
// docs/identification.md says what each excites and why.
#include <cstdint>
#include <string>
#include <vector>

#include "pneuforce/db/rig_log.hpp"
#include "pneuforce/plant/params.hpp"

namespace pneuforce::identify {

struct ExperimentOptions {
  std::string design = "multisine";
  double duration_s = 20.0;
  double payload_kg = 0.0;
  std::uint64_t seed = 1;
  plant::Params truth = plant::simulated_rig_params();  // the simulated rig's own parameters
  double noise_scale = 1.0;       // multiplies the spec's sensor noise
  double outlier_fraction = 0.0;  // fraction of rows with one corrupted channel (sensor glitches)
  bool IsValid(std::string* error) const;
};

struct ExperimentResult {
  db::RigLog log;                 // rig-log.md, with true states as extra columns
  bool ok = true;
  std::string failure;            // why not, when !ok
};

std::vector<std::string> experiment_designs();
// One line: what the design excites (for --help and the run's notes).
std::string describe_design(const std::string& design);
ExperimentResult run_experiment(const ExperimentOptions& options);

}  // namespace pneuforce::identify
