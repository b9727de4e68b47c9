#pragma once
// The identification's uncertainty from the fitted problem's Jacobian and residuals: per channel
// class residual statistics (variance, correlation time), the parameters' information with the
// segment states marginalised out, and the covariances fit.cpp reports (model-based, per-channel
// sandwich, cluster sandwich). No autodiff here: the Jacobian comes from fit.cpp.
#include <string>
#include <vector>

#include <ceres/crs_matrix.h>

#include "internal.hpp"

namespace pneuforce::identify::detail {

// Where a residual block's rows sit and what they are: `samples` samples of `channels`
// channels (interleaved per sample), then `continuity` continuity rows.
struct BlockRows {
  int first_row = 0, samples = 0, channels = 0, continuity = 0;
  Stage stage{};
  bool output_error = true;  // false: the mechanics' equation error
  int log = 0;
};

// mechanics f, motion (equation error); valves p1, p2; joint f, p1, p2, x; continuity;
// mechanics f, x (output error)
inline constexpr int kChannelClasses = 11;
inline constexpr int kContinuityClass = 8;
int channel_class(const BlockRows& b, int channel);
std::string channel_class_name(int c);

// Per channel class: residual moments, outliers, and the lagged products within each block
// (the autocorrelation for the correlation time).
struct ClassStats {
  static constexpr int kMaxLag = 200;
  double sum = 0, sum2 = 0, max_abs = 0;
  long long n = 0, outliers = 0;
  std::vector<double> lag_sum = std::vector<double>(kMaxLag + 1, 0.0);
  // Sokal's window: sum the autocorrelation until it first drops below 0.05.
  double correlation_time() const {
    if (sum2 <= 0.0) return 1.0;
    double tau = 1.0;
    for (int lag = 1; lag <= kMaxLag; ++lag) {
      const double rho = lag_sum[lag] / sum2;
      if (rho < 0.05) break;
      tau += 2.0 * rho;
    }
    return tau;
  }
};

std::vector<ClassStats> class_statistics(const std::vector<BlockRows>& layout, const std::vector<double>& r);

struct CovarianceSettings {
  bool pooled_joint = false;  // the joint stage: every channel weighted by the pooled scale
  double min_reciprocal_condition_number = 1e-12;
  int num_threads = 1;
  double period_s = 1e-3;  // the logs' sample period (the cluster sandwich's cluster length)
};

// Fills out's covariance_z, sandwich_z, clusters, undetermined, residuals and the residual
// summary from the problem's Jacobian (tangent columns: the free parameters, then
// `state_cols` segment-state columns) and residuals with their block layout. false (and
// out->message) when ceres::Covariance fails.
bool parameter_covariance(const ceres::CRSMatrix& jac, const std::vector<double>& residuals,
                          const std::vector<BlockRows>& layout, const std::vector<FreeParameter>& free, int state_cols,
                          const CovarianceSettings& settings, FitOutput* out);

}  // namespace pneuforce::identify::detail
