#include "covariance.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <ceres/ceres.h>

namespace pneuforce::identify::detail {

int channel_class(const BlockRows& b, int channel) {
  if (b.stage == Stage::mechanics) return b.output_error ? 9 + channel : channel;
  return b.stage == Stage::valves ? 2 + channel : 4 + channel;
}

std::string channel_class_name(int c) {
  static const char* names[kChannelClasses] = {"mechanics f", "mechanics motion", "valves p1",  "valves p2",
                                               "joint f",     "joint p1",         "joint p2",   "joint x",
                                               "continuity",  "mechanics f",      "mechanics x"};
  return names[c];
}

std::vector<ClassStats> class_statistics(const std::vector<BlockRows>& layout, const std::vector<double>& r) {
  std::vector<ClassStats> acc(kChannelClasses);
  for (const BlockRows& b : layout) {
    for (int ch = 0; ch < b.channels; ++ch) {
      ClassStats& a = acc[channel_class(b, ch)];
      const double* base = r.data() + b.first_row + ch;
      for (int k = 0; k < b.samples; ++k) {
        const double v = base[static_cast<std::ptrdiff_t>(k) * b.channels];
        a.sum += v, a.sum2 += v * v, a.max_abs = std::max(a.max_abs, std::abs(v)), ++a.n;
        a.outliers += std::abs(v) > 5.0 ? 1 : 0;
      }
      for (int lag = 1; lag <= ClassStats::kMaxLag && lag < b.samples; ++lag) {
        double s = 0.0;
        for (int k = 0; k + lag < b.samples; ++k)
          s += base[static_cast<std::ptrdiff_t>(k) * b.channels] *
               base[static_cast<std::ptrdiff_t>(k + lag) * b.channels];
        a.lag_sum[lag] += s;
      }
    }
    ClassStats& c = acc[kContinuityClass];
    for (int i = 0; i < b.continuity; ++i) {
      const double v = r[b.first_row + b.samples * b.channels + i];
      c.sum += v, c.sum2 += v * v, c.max_abs = std::max(c.max_abs, std::abs(v)), ++c.n;
    }
  }
  return acc;
}

namespace {

// The marginal information of the free parameters as a linear residual L (z - z0), so that
// ceres::Covariance (DENSE_SVD, rank-deficiency aware) runs on a problem of the parameters'
// size instead of the full Jacobian with every segment state.
class MarginalPrior final : public ceres::CostFunction {
 public:
  explicit MarginalPrior(Eigen::MatrixXd sqrt_information) : l_(std::move(sqrt_information)) {
    set_num_residuals(static_cast<int>(l_.rows()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(l_.cols()));
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Map<const Eigen::VectorXd> z(parameters[0], l_.cols());
    Eigen::Map<Eigen::VectorXd>(residuals, l_.rows()) = l_ * z;
    if (jacobians && jacobians[0])
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[0], l_.rows(),
                                                                                         l_.cols()) = l_;
    return true;
  }

 private:
  Eigen::MatrixXd l_;
};

// S^-1 (sum over data rows of v_c tau_c j j^T) S^-1: the covariance of the unit-weight joint
// estimator when each channel class c has white-equivalent residual variance v_c tau_c, with
// S^-1 the (pseudo-)inverse of its marginal information and j a data row's marginal Jacobian
// (the segment states eliminated: j_theta - W^T j_state). The continuity rows are in S (they
// tie the states) but not in the meat: they are constraints, not measurements. Where the
// classes' variances differ (on the study's seeds the encoder's residual variance is 0.26-0.74
// of its estimated noise's, the force's and the pressures' 0.73-1.28), one pooled variance
// misstates every parameter's interval (those the other channels determine came out 1.3-1.5x
// too wide).
Eigen::MatrixXd channel_sandwich(const ceres::CRSMatrix& jac, const std::vector<BlockRows>& layout,
                                 const std::vector<ClassStats>& acc, double dof_share, const Eigen::MatrixXd& s_inv,
                                 const Eigen::MatrixXd& w, int nf, int z_cols) {
  std::vector<double> v(kChannelClasses, 0.0);
  for (int c = 0; c < kChannelClasses; ++c)
    if (c != kContinuityClass && acc[c].n > 0)
      v[c] = acc[c].sum2 / (static_cast<double>(acc[c].n) * dof_share) * acc[c].correlation_time();
  Eigen::MatrixXd meat = Eigen::MatrixXd::Zero(nf, nf);
  Eigen::VectorXd j(nf);
  for (const BlockRows& b : layout)
    for (int k = 0; k < b.samples; ++k)
      for (int ch = 0; ch < b.channels; ++ch) {
        const int r = b.first_row + k * b.channels + ch;
        const double vc = v[channel_class(b, ch)];
        if (vc == 0.0) continue;
        j.setZero();
        for (int i = jac.rows[r]; i < jac.rows[r + 1]; ++i) {
          const int col = jac.cols[i];
          if (col >= z_cols)
            j -= jac.values[i] * w.row(col - z_cols).transpose();
          else if (col < nf)
            j(col) += jac.values[i];
        }
        meat.selfadjointView<Eigen::Lower>().rankUpdate(j, vc);
      }
  meat = meat.selfadjointView<Eigen::Lower>();
  const Eigen::MatrixXd c = s_inv * meat * s_inv;
  return 0.5 * (c + c.transpose());
}

// The cluster-robust ("sandwich") covariance with one cluster per residual block (a segment,
// or a mechanics chunk of 0.5 s): the spread of the blocks' weighted score contributions,
// mapped through the marginal inverse information. It stays honest when the residuals are
// coloured or the model is slightly wrong, where the model-based one would be too narrow.
Eigen::MatrixXd cluster_sandwich(const ceres::CRSMatrix& jac, const std::vector<double>& r,
                                 const std::vector<double>& row_weight, const std::vector<BlockRows>& layout,
                                 const Eigen::MatrixXd& s_inv, const Eigen::MatrixXd& w, int nf, int z_cols,
                                 double period_s, int* clusters) {
  const int state_cols = static_cast<int>(w.rows());
  Eigen::MatrixXd meat = Eigen::MatrixXd::Zero(nf, nf);
  Eigen::VectorXd g_theta = Eigen::VectorXd::Zero(nf), g_state = Eigen::VectorXd::Zero(state_cols);
  // Clusters of consecutive blocks of one log, about kClusterS long: neighbouring segments
  // share a state through their continuity residuals and a coloured residual runs across the
  // boundary, so single segments would be correlated clusters (too narrow a sandwich). Shorter
  // clusters when the data are too few for 3 per free parameter.
  constexpr double kClusterS = 2.0;
  long long total = 0;
  for (const BlockRows& b : layout) total += b.samples;
  const long long target =
      std::max<long long>(1, std::min<long long>(std::llround(kClusterS / period_s), total / std::max(1, 3 * nf)));
  int count = 0;
  long long in_cluster = 0;
  auto close = [&]() {
    const Eigen::VectorXd u = s_inv * (g_theta - w.transpose() * g_state);
    meat += u * u.transpose();
    ++count;
    g_theta.setZero();
    g_state.setZero();
    in_cluster = 0;
  };
  for (std::size_t bi = 0; bi < layout.size(); ++bi) {
    const BlockRows& b = layout[bi];
    const int rows = b.samples * b.channels + b.continuity;
    for (int k = b.first_row; k < b.first_row + rows; ++k)
      for (int i = jac.rows[k]; i < jac.rows[k + 1]; ++i) {
        const int col = jac.cols[i];
        const double v = row_weight[k] * jac.values[i] * r[k];
        if (col < z_cols) {
          if (col < nf) g_theta(col) += v;
        } else {
          g_state(col - z_cols) += v;
        }
      }
    in_cluster += b.samples;
    // The parameters' rows of H^-1 applied to the score: S^-1 (g_theta - W^T g_state).
    const bool log_ends = bi + 1 == layout.size() || layout[bi + 1].log != b.log || layout[bi + 1].stage != b.stage;
    if (in_cluster >= target || log_ends) close();
  }
  *clusters = count;
  return count > 1 ? Eigen::MatrixXd(meat * (static_cast<double>(count) / (count - 1))) : meat;
}

// The residuals' weights: each channel class's residual statistics (into out->residuals and the
// residual summary) and the weight of every row.
struct ChannelWeighting {
  std::vector<ClassStats> acc;
  double dof_share = 1.0, pooled = 0.0, tau_max = 1.0;
  std::vector<double> row_weight;
};

ChannelWeighting weigh_channels(const std::vector<double>& residuals, const std::vector<BlockRows>& layout, int n,
                                bool pooled_joint, FitOutput* out) {
  // Each channel weighted by its own residual variance and correlation time: a channel the
  // model fits to its noise (or exactly, a constant one) must not borrow the scale of one it
  // does not, and a smoothed regressor's coloured equation error must not be counted as white.
  ChannelWeighting cw;
  cw.acc = class_statistics(layout, residuals);
  const std::vector<ClassStats>& acc = cw.acc;
  long long data_rows = 0;
  double data_sum2 = 0.0, tau_max = 1.0;
  for (int c = 0; c < kChannelClasses; ++c)
    if (c != kContinuityClass && acc[c].sum2 > 0.0)
      data_rows += acc[c].n, data_sum2 += acc[c].sum2, tau_max = std::max(tau_max, acc[c].correlation_time());
  const double dof_share = std::max(0.05, 1.0 - static_cast<double>(n) / std::max<long long>(1, data_rows));
  const double pooled = data_sum2 / std::max(1.0, static_cast<double>(data_rows) * dof_share);
  std::vector<double> weight(kChannelClasses, 0.0);
  for (int c = 0; c < kChannelClasses; ++c) {
    const ClassStats& a = acc[c];
    if (a.n == 0) continue;
    ResidualStats rs;
    rs.channel = channel_class_name(c);
    rs.count = static_cast<int>(a.n);
    const double nn = static_cast<double>(a.n);
    rs.mean = a.sum / nn;
    rs.std_dev = std::sqrt(std::max(0.0, a.sum2 / nn - rs.mean * rs.mean));
    rs.max_abs = a.max_abs;
    rs.outlier_fraction = static_cast<double>(a.outliers) / nn;
    if (c == kContinuityClass) {
      // Continuity ties the segments together: weighted as the data were before, by the pooled scale.
      rs.variance_factor = pooled;
      rs.correlation_samples = tau_max;
    } else {
      rs.variance_factor = a.sum2 / (nn * dof_share);
      rs.correlation_samples = a.correlation_time();
    }
    if (rs.variance_factor > 0.0) weight[c] = 1.0 / (rs.variance_factor * rs.correlation_samples);
    // The joint stage keeps the pooled scale for every channel (what its accuracy and coverage
    // evidence was measured with); its channels share one simulation and one noise model.
    if (pooled_joint && a.sum2 > 0.0) weight[c] = 1.0 / (pooled * tau_max);
    out->residuals.push_back(rs);
  }
  out->residual_count = static_cast<int>(data_rows);
  out->residual_variance = pooled;
  out->residual_correlation_samples = tau_max;
  std::vector<double> row_weight(residuals.size(), 0.0);
  for (const BlockRows& b : layout) {
    for (int k = 0; k < b.samples; ++k)
      for (int ch = 0; ch < b.channels; ++ch)
        row_weight[b.first_row + k * b.channels + ch] = weight[channel_class(b, ch)];
    for (int i = 0; i < b.continuity; ++i)
      row_weight[b.first_row + b.samples * b.channels + i] = weight[kContinuityClass];
  }
  cw.dof_share = dof_share;
  cw.pooled = pooled;
  cw.tau_max = tau_max;
  cw.row_weight = std::move(row_weight);
  return cw;
}

// The free parameters' information with the segment states marginalised out, and W = H_ss^-1 H_st.
struct MarginalInformation {
  Eigen::MatrixXd s, w;
};

MarginalInformation marginal_information(const ceres::CRSMatrix& jac, const std::vector<double>& row_weight, int nf,
                                         int z_cols, int state_cols) {
  const int n = nf + state_cols;
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n, n);
  std::vector<std::pair<int, double>> row;
  for (int r = 0; r < jac.num_rows; ++r) {
    if (row_weight[r] == 0.0) continue;
    row.clear();
    for (int i = jac.rows[r]; i < jac.rows[r + 1]; ++i) {
      const int c = jac.cols[i];
      const int mapped = c < z_cols ? (c < nf ? c : -1) : nf + (c - z_cols);
      if (mapped >= 0 && jac.values[i] != 0.0) row.emplace_back(mapped, jac.values[i]);
    }
    for (const auto& [a, va] : row)
      for (const auto& [b, vb] : row) h(a, b) += row_weight[r] * va * vb;
  }

  // Marginalise the segment states out (Schur complement): their uncertainty widens the
  // parameters' intervals as it should.
  const Eigen::MatrixXd hss = h.bottomRightCorner(state_cols, state_cols);
  const Eigen::MatrixXd hst = h.bottomLeftCorner(state_cols, nf);
  Eigen::MatrixXd s = h.topLeftCorner(nf, nf);
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(state_cols, nf);  // H_ss^-1 H_st
  if (state_cols > 0) {
    Eigen::MatrixXd reg = hss;
    reg.diagonal().array() += 1e-12 * std::max(1.0, hss.diagonal().maxCoeff());
    Eigen::LDLT<Eigen::MatrixXd> ldlt(reg);
    w = ldlt.solve(hst);
    s -= hst.transpose() * w;
  }
  s = 0.5 * (s + s.transpose());
  return {s, w};
}

// The square root of the information (for ceres::Covariance); the parameters along its null
// directions are named in out->undetermined.
Eigen::MatrixXd sqrt_information(const Eigen::MatrixXd& s, double rcn, const std::vector<FreeParameter>& free,
                                 FitOutput* out) {
  const int nf = static_cast<int>(free.size());
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(s);
  const Eigen::VectorXd lambda = eig.eigenvalues().cwiseMax(0.0);
  const double lambda_max = std::max(lambda.maxCoeff(), 1e-300);
  std::vector<bool> named(nf, false);
  for (int i = 0; i < nf; ++i) {
    if (lambda(i) >= rcn * lambda_max) continue;
    // The null direction's big components are the parameters the data cannot tell apart.
    const Eigen::VectorXd v = eig.eigenvectors().col(i);
    const double vmax = v.cwiseAbs().maxCoeff();
    for (int j = 0; j < nf; ++j)
      if (std::abs(v(j)) >= 0.5 * vmax && !named[j]) {
        named[j] = true;
        out->undetermined.emplace_back(plant::param_info(free[j].id).name);
      }
  }
  return lambda.cwiseSqrt().asDiagonal() * eig.eigenvectors().transpose();
}

// The covariance of the marginal problem, by ceres::Covariance (DENSE_SVD, rank-deficiency aware).
bool covariance_of(const Eigen::MatrixXd& sqrt_info, double rcn, int num_threads, Eigen::MatrixXd* covariance,
                   std::string* message) {
  const int nf = static_cast<int>(sqrt_info.cols());
  ceres::Problem marginal;
  std::vector<double> zz(nf, 0.0);
  marginal.AddResidualBlock(new MarginalPrior(sqrt_info), nullptr, zz.data());
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.min_reciprocal_condition_number = rcn;
  co.null_space_rank = -1;  // drop what the data cannot determine (sqrt_information names it)
  co.num_threads = num_threads;
  ceres::Covariance cov(co);
  std::vector<std::pair<const double*, const double*>> pairs{{zz.data(), zz.data()}};
  if (!cov.Compute(pairs, &marginal)) {
    *message = "covariance: ceres::Covariance failed on the parameters' information matrix";
    return false;
  }
  Eigen::MatrixXd c(nf, nf);
  cov.GetCovarianceBlock(zz.data(), zz.data(), c.data());
  *covariance = 0.5 * (c + c.transpose());
  return true;
}

}  // namespace

bool parameter_covariance(const ceres::CRSMatrix& jac, const std::vector<double>& residuals,
                          const std::vector<BlockRows>& layout, const std::vector<FreeParameter>& free, int state_cols,
                          const CovarianceSettings& settings, FitOutput* out) {
  const int nf = static_cast<int>(free.size());
  const int z_cols = jac.num_cols - state_cols;  // the tangent size of z: the free parameters
  const ChannelWeighting cw = weigh_channels(residuals, layout, nf + state_cols, settings.pooled_joint, out);
  const MarginalInformation mi = marginal_information(jac, cw.row_weight, nf, z_cols, state_cols);
  const double rcn = settings.min_reciprocal_condition_number;
  const Eigen::MatrixXd sqrt_info = sqrt_information(mi.s, rcn, free, out);
  if (!covariance_of(sqrt_info, rcn, settings.num_threads, &out->covariance_z, &out->message)) return false;
  out->sandwich_z = cluster_sandwich(jac, residuals, cw.row_weight, layout, out->covariance_z, mi.w, nf, z_cols,
                                     settings.period_s, &out->clusters);
  // The joint stage: the covariance of what the solver estimated (every channel weighted by its
  // noise sigma), with each channel's own residual variance and correlation time.
  if (settings.pooled_joint)
    out->covariance_z = channel_sandwich(jac, layout, cw.acc, cw.dof_share,
                                         out->covariance_z / (cw.pooled * cw.tau_max), mi.w, nf, z_cols);
  return true;
}

}  // namespace pneuforce::identify::detail
