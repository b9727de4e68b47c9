#include "pneuforce/tune/robust.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "pneuforce/core/error.hpp"
#include "pneuforce/plant/simulated_rig.hpp"

namespace pneuforce::tune {

bool PlantUncertainty::IsValid(std::string* error) const {
  auto refuse = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  const auto n = static_cast<Eigen::Index>(ids.size());
  if (covariance.rows() != n || covariance.cols() != n)
    return refuse("covariance: expected " + std::to_string(n) + "x" + std::to_string(n) + " for the parameter list");
  if (!covariance.allFinite()) return refuse("covariance: not finite");
  for (Eigen::Index i = 0; i < n; ++i) {
    if (covariance(i, i) < 0.0)
      return refuse("covariance: negative variance of " +
                    std::string(plant::param_info(ids[static_cast<std::size_t>(i)]).name));
    for (Eigen::Index j = 0; j < i; ++j)
      if (std::abs(covariance(i, j) - covariance(j, i)) >
          1e-9 * std::sqrt(covariance(i, i) * covariance(j, j)) + 1e-300)
        return refuse("covariance: not symmetric");
  }
  return true;
}

PlantUncertainty PlantUncertainty::from_std_errors(const std::vector<plant::ParamId>& ids,
                                                   const std::vector<double>& std_errors) {
  PlantUncertainty u;
  u.ids = ids;
  u.covariance = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(ids.size()), static_cast<Eigen::Index>(ids.size()));
  for (std::size_t i = 0; i < ids.size() && i < std_errors.size(); ++i)
    u.covariance(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i)) = std_errors[i] * std_errors[i];
  return u;
}

PlantUncertainty PlantUncertainty::relative(const plant::Params& nominal, double relative_std) {
  std::vector<plant::ParamId> ids;
  std::vector<double> stds;
  for (const auto& info : plant::param_table())
    if (info.identified_by_default) {
      ids.push_back(info.id);
      stds.push_back(relative_std * std::abs(nominal[info.id]));
    }
  return from_std_errors(ids, stds);
}

bool RobustOptions::IsValid(std::string* error) const {
  auto refuse = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (variants < 0) return refuse("variants: must be >= 0");
  if (!(std::isfinite(k_std) && k_std >= 0.0)) return refuse("k_std: must be a finite number >= 0");
  if (payloads_kg.empty()) return refuse("payloads_kg: at least one payload (0 for none)");
  for (double p : payloads_kg)
    if (!(std::isfinite(p) && p >= 0.0)) return refuse("payloads_kg: every payload must be a finite number >= 0");
  if (!(std::isfinite(sigma_scale) && sigma_scale >= 0.0)) return refuse("sigma_scale: must be a finite number >= 0");
  if (!(std::isfinite(relative_std) && relative_std >= 0.0))
    return refuse("relative_std: must be a finite number >= 0");
  return true;
}

namespace {
// L with L*L^T = covariance: Cholesky when positive definite; otherwise (a parameter the data
// did not determine leaves a singular covariance) the symmetric square root with the negative
// eigenvalues of round-off set to zero.
Eigen::MatrixXd factor(const Eigen::MatrixXd& covariance) {
  Eigen::LLT<Eigen::MatrixXd> llt(covariance);
  if (llt.info() == Eigen::Success) return llt.matrixL();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(covariance);
  const Eigen::VectorXd root = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return eig.eigenvectors() * root.asDiagonal();
}
}  // namespace

std::vector<PlantVariant> draw_variants(const plant::Params& nominal, const PlantUncertainty& uncertainty,
                                        const RobustOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("tune robust: " + why);
  if (!uncertainty.IsValid(&why)) throw InputError("tune robust: " + why);
  std::vector<PlantVariant> out{PlantVariant{"nominal", nominal, 0.0}};
  if (options.variants == 0) return out;
  const Eigen::MatrixXd l = factor(uncertainty.covariance);
  plant::NormalSource rng(options.seed);
  const auto n = static_cast<Eigen::Index>(uncertainty.ids.size());
  Eigen::VectorXd z(n);
  for (int d = 0; d < options.variants; ++d) {
    PlantVariant v{"draw-" + std::to_string(d + 1), nominal, 0.0};
    // A draw that is not physical after clamping (e.g. static below Coulomb friction) is
    // drawn again; the sequence stays a function of the seed.
    for (int attempt = 0; attempt < 50; ++attempt) {
      for (Eigen::Index i = 0; i < n; ++i) z(i) = rng.normal();
      const Eigen::VectorXd dx = options.sigma_scale * (l * z);
      v.params = nominal;
      for (Eigen::Index i = 0; i < n; ++i) {
        const plant::ParamInfo& info = plant::param_info(uncertainty.ids[static_cast<std::size_t>(i)]);
        v.params[info.id] = std::clamp(nominal[info.id] + dx(i), info.lower, info.upper);
      }
      if (plant::is_valid(v.params, nullptr)) break;
      v.params = nominal;
    }
    const auto pick = static_cast<std::size_t>(rng.uniform() * static_cast<double>(options.payloads_kg.size()));
    v.payload_offset_kg = options.payloads_kg[std::min(pick, options.payloads_kg.size() - 1)];
    out.push_back(std::move(v));
  }
  return out;
}

}  // namespace pneuforce::tune
