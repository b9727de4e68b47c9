// IDIM-LS and IDIM-IV cross-checks of the mechanics-only identification (idim.hpp).
#include "idim.hpp"

#include <cmath>

#include <Eigen/Dense>

#include "pneuforce/plant/model.hpp"

namespace pneuforce::identify::detail {

namespace {
using plant::ParamId;

struct Regression {
  Eigen::MatrixXd x;  // columns: a, v, the Coulomb part of the friction
  Eigen::VectorXd y;  // the drive less the static part of the friction
};

// The friction's two shapes at velocity v: t (1 - e) (Coulomb's) and Fs e t (the known rest).
void friction_shapes(const plant::Params& p, double v, double* coulomb, double* rest) {
  const double t = std::tanh(v / p[ParamId::friction_smoothing_mps]);
  const double e = std::exp(-std::pow(v / p[ParamId::stribeck_mps], 2));
  *coulomb = t * (1.0 - e);
  *rest = p[ParamId::static_n] * e * t;
}

// The measured drive force A1 (p1 - pa) - A2 (p2 - pa), parallel filtered, at sample k.
double filtered_drive(const LogData& log, const plant::Model<double>& m, int k) {
  const double pa = m.p[ParamId::ambient_pa];
  return m.area1 * (log.p1f[k] - pa) - m.area2 * (log.p2f[k] - pa);
}

// The IV's regressors from a position signal and its Gaussian velocity and acceleration: a, v
// and the friction of the central-difference velocity filtered by the Gaussian itself. The
// friction is not linear in v: Ff of the filtered velocity is sharp at a reversal where the
// filtered Ff of the true motion is smooth, which biases IDIM-LS; the central difference is
// nearly unfiltered, and the noise it carries is what the instruments remove. Rows
// [2 hw, n - 2 hw): the filtered friction needs the velocity one kernel width out. `rest`, when
// given, gets the filtered known part of the friction (Fs e t) on the same rows.
Eigen::MatrixXd friction_regressors(const LogData& log, const std::vector<double>& pos, const std::vector<double>& vf,
                                    const std::vector<double>& af, const plant::Params& p, Eigen::VectorXd* rest) {
  const int n = static_cast<int>(pos.size()), hw = log.filter_half_width;
  std::vector<double> coulomb(n, 0.0), known(n, 0.0);
  for (int k = 1; k + 1 < n; ++k)
    friction_shapes(p, (pos[k + 1] - pos[k - 1]) / (2.0 * log.period_s), &coulomb[k], &known[k]);
  const std::vector<double>& g = log.filter_kernel;
  Eigen::MatrixXd x(n - 4 * hw, 3);
  if (rest) rest->resize(n - 4 * hw);
  for (int k = 2 * hw; k < n - 2 * hw; ++k) {
    double c = 0.0, r = 0.0;
    for (int j = -hw; j <= hw; ++j) c += g[j + hw] * coulomb[k - j], r += g[j + hw] * known[k - j];
    x.row(k - 2 * hw) << af[k], vf[k], c;
    if (rest) (*rest)(k - 2 * hw) = r;
  }
  return x;
}

// The measured regression: X from the logged position (its Gaussian derivatives are the log's
// own vf, af), y the filtered drive less the filtered known friction.
Regression measured_regression(const LogData& log, const plant::Params& p) {
  Regression r;
  Eigen::VectorXd rest;
  r.x = friction_regressors(log, log.x, log.vf, log.af, p, &rest);
  const plant::Model<double> m(p);
  const int hw = log.filter_half_width;
  r.y.resize(rest.size());
  for (int i = 0; i < static_cast<int>(rest.size()); ++i) r.y(i) = filtered_drive(log, m, i + 2 * hw) - rest(i);
  return r;
}

// The instruments: the same regressors from a simulated position.
Eigen::MatrixXd instruments(const LogData& log, const std::vector<double>& pos, const plant::Params& p) {
  std::vector<double> vf, af;
  int half_width = 0;
  gaussian_filter(pos, log.period_s, log.filter_sigma_samples, 1, &vf, &half_width);
  gaussian_filter(pos, log.period_s, log.filter_sigma_samples, 2, &af, &half_width);
  return friction_regressors(log, pos, vf, af, p, nullptr);
}

// The position the model's mechanics simulates from the measured pressures at (M, B, Fc) = theta
// (the identification's own free run of the mechanics); empty when it left the stroke.
std::vector<double> simulated_position(const LogData& log, plant::Params p, const Eigen::Vector3d& theta) {
  p[ParamId::mass_kg] = theta(0);
  p[ParamId::viscous_nspm] = theta(1);
  p[ParamId::coulomb_n] = theta(2);
  const LogFit fit = free_run_fit(log, p, "idim-iv", Simulation::mechanics);
  if (!fit.simulated_ok) return {};
  for (const ChannelTrace& t : fit.traces)
    if (t.channel == "x") return t.simulated;
  return {};
}

// The middle of the IV sandwich, sum over lags |l| <= lags of w_l sum_k z_k e_k e_(k+l) z_(k+l)^T
// with Bartlett weights w_l = 1 - |l| / (lags + 1) (Newey-West). The textbook s^2 Z^T Z takes the
// equation error as white; the filters colour it, and the IV's errors came out 0.64-0.69 of its
// spread on 100 seeds. The friction column is filtered twice (the central difference's friction
// by the kernel, the kernel's own support 2 hw + 1), so the error's correlation ends within 4 hw
// lags (docs/identification.md, the mechanics Monte Carlo).
Eigen::Matrix3d hac_scores(const Eigen::MatrixXd& z, const Eigen::VectorXd& e, int lags) {
  const Eigen::MatrixXd ze = z.array().colwise() * e.array();
  Eigen::Matrix3d s = ze.transpose() * ze;
  const auto rows = static_cast<int>(ze.rows());
  for (int l = 1; l <= lags && l < rows; ++l) {
    const Eigen::Matrix3d g = ze.topRows(rows - l).transpose() * ze.bottomRows(rows - l);
    s += (1.0 - l / (lags + 1.0)) * (g + g.transpose());
  }
  return s;
}

void store(const Eigen::Vector3d& theta, const Eigen::Matrix3d& cov, IdimEstimate* out) {
  for (int i = 0; i < 3; ++i) out->est[i] = theta(i), out->se[i] = std::sqrt(cov(i, i));
}
}  // namespace

IdimEstimate idim_ls(const LogData& log, const plant::Params& truth) {
  const int hw = log.filter_half_width, n = static_cast<int>(log.rows());
  const plant::Model<double> m(truth);
  Regression r;
  r.x.resize(n - 2 * hw, 3);
  r.y.resize(n - 2 * hw);
  for (int k = hw; k < n - hw; ++k) {
    double coulomb = 0.0, rest = 0.0;
    friction_shapes(truth, log.vf[k], &coulomb, &rest);
    r.x.row(k - hw) << log.af[k], log.vf[k], coulomb;
    r.y(k - hw) = filtered_drive(log, m, k) - rest;
  }
  const Eigen::Matrix3d xtx = r.x.transpose() * r.x;
  const Eigen::Vector3d theta = xtx.ldlt().solve(r.x.transpose() * r.y);
  const double s2 = (r.y - r.x * theta).squaredNorm() / static_cast<double>(r.y.size() - 3);
  IdimEstimate out;
  store(theta, s2 * xtx.inverse(), &out);
  return out;
}

IdimEstimate idim_iv(const LogData& log, const plant::Params& truth, const IdimEstimate& start) {
  const Regression measured = measured_regression(log, truth);
  Eigen::Vector3d theta(start.est[0], start.est[1], start.est[2]);
  IdimEstimate out;
  out.ok = false;
  Eigen::MatrixXd z;
  for (out.iterations = 1; out.iterations <= 10; ++out.iterations) {
    const std::vector<double> pos = simulated_position(log, truth, theta);
    if (pos.empty()) return out;
    z = instruments(log, pos, truth);
    const Eigen::Vector3d next = (z.transpose() * measured.x).lu().solve(z.transpose() * measured.y);
    const double change = ((next - theta).array() / theta.array()).abs().maxCoeff();
    theta = next;
    if (change < 1e-6) {
      out.ok = true;
      break;
    }
  }
  const Eigen::Matrix3d a_inv = (z.transpose() * measured.x).inverse();
  store(theta, a_inv * hac_scores(z, measured.y - measured.x * theta, 4 * log.filter_half_width) * a_inv.transpose(),
        &out);
  out.iterations = std::min(out.iterations, 10);
  return out;
}

}  // namespace pneuforce::identify::detail
