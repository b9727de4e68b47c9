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
#include "pneuforce/plant/simulated_rig.hpp"

namespace pneuforce::identify {

struct ExperimentOptions {
  std::string design = "multisine";
  double duration_s = 20.0;
  double payload_kg = 0.0;
  std::uint64_t seed = 1;
  plant::Params truth = plant::simulated_rig_params();  // the simulated rig's own parameters
  double noise_scale = 1.0;                             // multiplies the spec's sensor noise
  double outlier_fraction = 0.0;                        // fraction of rows with one corrupted channel (sensor glitches)
  // Physics the model does not have (plant::Mismatch); recorded in the log's metadata as
  // `mismatch` (its to_string name) when not none.
  plant::Mismatch mismatch = plant::Mismatch::none;
  bool IsValid(std::string* error) const;
};

struct ExperimentResult {
  db::RigLog log;  // rig-log.md, with true states as extra columns
  bool ok = true;
  std::string failure;  // why not, when !ok
};

std::vector<std::string> experiment_designs();
// One line: what the design excites (for --help and the run's notes).
std::string describe_design(const std::string& design);
ExperimentResult run_experiment(const ExperimentOptions& options);

// A linear slide that is not a pneumatic cylinder: a mass on friction (viscous, Coulomb,
// static/Stribeck) moved by a known drive force, no valves, no contact. It is logged as a rig
// log the way a user would bring such data: the drive force as the pressure difference across
// the piston (p2 held at p2_pa, p1 = pa + (F + A2 (p2 - pa)) / A1), constant valve commands, a
// force channel that reads 0 (no sensor), a position encoder (quantized, no white noise) and
// pressure sensors with the rig's noise. The drive is a position servo on the true state plus a
// multisine, so that the slide sweeps the stroke at varied speeds and reverses often.
struct SlideOptions {
  double duration_s = 20.0;
  std::uint64_t seed = 1;
  plant::Params truth = default_truth();  // mass, friction, geometry (contact beyond the travel)
  double encoder_resolution_m = 1.0e-6;
  double pressure_noise_pa = 300.0;  // then 12-bit quantization over 0..1 MPa
  double p2_pa = 3.0e5;
  bool IsValid(std::string* error) const;
  // A 12 kg slide, B = 60 N s/m, Fc = 18 N, Fs = 22 N, vs = 0.01 m/s on a 0.4 m stroke with a
  // 40 mm bore and no rod (equal areas, a through-rod drive).
  static plant::Params default_truth();
};
db::RigLog simulated_slide_log(const SlideOptions& options);

}  // namespace pneuforce::identify
