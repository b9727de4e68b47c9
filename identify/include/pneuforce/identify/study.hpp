#pragma once
// Monte Carlo calibration of the identification's intervals (issue 14): the same experiment
// repeated with independent noise seeds, and per free parameter the spread of the estimates
// against the standard errors the identification reported for them.
//   mechanics  a simulated slide (simulated_slide_log), stages = mechanics, mass, viscous and
//              Coulomb free; with a plain linear least-squares cross-check (IDIM-LS) and its
//              instrumental-variable version (IDIM-IV) per seed
//   joint      the default three-stage fit of three simulated-rig logs (multisine,
//              random-steps with 3 kg, chirp) from a truth 30 % away from the start values
#include <cstdint>
#include <string>
#include <vector>

#include "pneuforce/identify/identify.hpp"

namespace pneuforce::identify {

enum class StudyCase { mechanics, joint };

struct StudyOptions {
  StudyCase study = StudyCase::mechanics;
  int seeds = 30;
  double duration_s = 20.0;  // per log
  std::uint64_t first_seed = 1;
  // When not empty, these seeds instead of first_seed .. first_seed + seeds - 1 (seeds is then
  // their count): the seeds a change can affect, rerun alone.
  std::vector<std::uint64_t> seed_list;
  int num_threads = 2;
  double stop_fraction_of_std_error = IdentifyOptions{}.stop_fraction_of_std_error;  // passed to IdentifyOptions
  bool friction_grid = IdentifyOptions{}.friction_grid;            // passed to IdentifyOptions (joint)
  bool segment_repair = IdentifyOptions{}.segment_repair;          // passed to IdentifyOptions (joint)
  bool drop_force_at_rail = IdentifyOptions{}.drop_force_at_rail;  // passed to IdentifyOptions
  bool friction_restart = IdentifyOptions{}.friction_restart;      // passed to IdentifyOptions
  // When set, every seed's estimates are appended to this CSV file (one row per free parameter:
  // seed, name, truth, estimate, std error, model, robust, ci low, ci high, correlation time).
  std::string per_seed_csv;
  // Each seed's passes (method, iterations, cost, time) and its low-speed friction on stderr.
  bool verbose = false;
  bool IsValid(std::string* error) const;
};

struct CoverageRow {
  std::string name;
  double truth = 0.0;
  double mean_estimate = 0.0;
  double empirical_std = 0.0;   // of the estimates over the seeds
  double mean_std_error = 0.0;  // the reported standard error, averaged over the seeds
  double ratio = 0.0;           // mean_std_error / empirical_std: 1 when the errors mean what they say
  double coverage = 0.0;        // fraction of the seeds whose 95 % interval holds the truth
  // The IDIM-LS cross-check (mechanics only; 0 otherwise): plain least squares on the filtered
  // force balance, its mean estimate and mean (textbook) standard error.
  double ls_mean_estimate = 0.0, ls_mean_std_error = 0.0, ls_empirical_std = 0.0;
  // Seeds whose identification and LS estimates differ by less than 2 combined standard errors.
  double agreement = 0.0;
  // The IDIM-IV cross-check (mechanics only): least squares with the filtered friction and
  // instruments from the model simulated with the previous estimate; over the seeds where it
  // converged, as the LS columns above.
  double iv_mean_estimate = 0.0, iv_mean_std_error = 0.0, iv_empirical_std = 0.0, iv_agreement = 0.0;
};

struct StudyResult {
  std::vector<CoverageRow> rows;
  int runs = 0, failed = 0;      // identifications run, and those that did not succeed
  int iv_failed = 0;             // seeds whose IDIM-IV left the stroke or did not converge
  int iv_iterations = 0;         // the most simulations one IDIM-IV needed
  double mean_time_s = 0.0;      // per identification
  std::string failure_messages;  // the first few
  // The table in Markdown, with the command line that made it.
  std::string markdown(const std::string& command) const;
};

StudyResult run_study(const StudyOptions& options);

// A hidden rig far from the identification's start: most parameters 30 % off, the critical ratio
// and polytropic index moved (the truth of the study, the benchmark and the accuracy test).
plant::Params far_truth();

// The joint study's three experiments of one seed on `truth`: multisine, random-steps with 3 kg
// and chirp, each `duration_s` long, noise seeds 1000 seed + 0, 1, 2. Throws InputError when an
// experiment fails.
std::vector<db::RigLog> joint_study_logs(const plant::Params& truth, double duration_s, std::uint64_t seed);

}  // namespace pneuforce::identify
