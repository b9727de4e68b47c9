#pragma once
// Every fuzzy system of a controller as a fuzzylite FLL engine and as a MATLAB FIS file, so
// that other tools evaluate the same tuners: the input range is [0, input_scale] with the clamp
// (fuzzylite lock-range; a FIS cannot state it: clamp to Range before evalfis), the output range is
// [gain_min, gain_max], the sets are the normalized partitions scaled to those ranges (the
// centroid commutes with that affine map). The input is the absolute value of the signal:
// the controller takes abs() before the fuzzy system, the files start after it.
#include <string>
#include <vector>

#include "pneuforce/controller/config.hpp"

namespace pneuforce::controller {

struct NamedFuzzySystem {
  std::string name;    // "c1", "alpha1_1", "alpha2_1", "lambda_1" (and "_2" for valve 2)
  std::string input;   // "abs_idf", "abs_df", "abs_s"
  std::string output;  // "c1", "alpha1", "alpha2", "lambda"
  FuzzySystemConfig config;
};

// The SMFC's systems in the order above; valve 2's only when it has its own tuners.
// PI and SMC have none (empty list).
std::vector<NamedFuzzySystem> fuzzy_systems(const ControllerConfig& config);

// fuzzylite 6 FLL, centroid at the given resolution (samples over the output range).
std::string to_fll(const NamedFuzzySystem& system, int centroid_resolution = 10000);
// MATLAB FIS (Version 2.0, Mamdani, min/max/min/max/centroid, trimf sets).
std::string to_fis(const NamedFuzzySystem& system);

}  // namespace pneuforce::controller
