#pragma once
// Plant variants for robust tuning (docs/tuning.md, "Robust tuning"): draws from the
// identification's uncertainty theta = theta_hat + sigma_scale*L*z (L the Cholesky factor of
// the covariance, z standard normal from a seeded generator that is identical on every
// platform), each clamped to the parameter's physical bounds, plus a payload from a list.
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pneuforce/plant/params.hpp"
#include "pneuforce/tune/objective.hpp"

namespace pneuforce::tune {

struct PlantUncertainty {
  std::vector<plant::ParamId> ids;  // rows and columns of the covariance
  Eigen::MatrixXd covariance;       // SI units

  bool empty() const { return ids.empty(); }
  // Square, symmetric, matching ids, finite, non-negative diagonal.
  bool IsValid(std::string* error) const;
  // Independent parameters with these standard errors.
  static PlantUncertainty from_std_errors(const std::vector<plant::ParamId>& ids,
                                          const std::vector<double>& std_errors);
  // Without an identification: relative_std times the value of every parameter the spec
  // identifies by default, independent.
  static PlantUncertainty relative(const plant::Params& nominal, double relative_std);
};

struct RobustOptions {
  int variants = 0;  // draws besides the nominal plant (0: nominal only)
  Aggregate aggregate = Aggregate::mean_plus_k_std;
  double k_std = 1.0;
  std::vector<double> payloads_kg{0.0};  // extra payload of each draw, picked uniformly
  double sigma_scale = 1.0;              // draws at sigma_scale standard deviations
  double relative_std = 0.1;             // used when the plant comes without a covariance
  std::uint64_t seed = 1;
  bool IsValid(std::string* error) const;
};

// The nominal plant (variant 0, no extra payload) followed by options.variants draws.
std::vector<PlantVariant> draw_variants(const plant::Params& nominal, const PlantUncertainty& uncertainty,
                                        const RobustOptions& options);

}  // namespace pneuforce::tune
