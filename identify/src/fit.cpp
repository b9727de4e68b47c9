// The staged multiple-shooting output-error fit. This is the one translation unit that
// instantiates Ceres' autodiff (build time): the segment simulations below are templates run
// with ceres::Jet for the Jacobians and with double for trajectories and residual statistics.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <memory>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <ceres/ceres.h>

#include "internal.hpp"
#include "pneuforce/plant/integrator.hpp"
#include "pneuforce/plant/model.hpp"

namespace pneuforce::identify::detail {
namespace {

using plant::ParamId;
constexpr int kZ = kMaxFreeParameters;
// Segment states are solver coordinates in these units (mm, cm/s, bar) so that they are of the
// same order as the scaled parameters.
constexpr double kXScale = 1e-3, kVScale = 1e-2, kPScale = 1e5;
// Velocity continuity is weighted as a position jump over this time.
constexpr double kVelocityTimeS = 0.01;

inline double value_of(double v) { return v; }
template <int N>
double value_of(const ceres::Jet<double, N>& j) { return j.a; }

struct Segment {
  int begin = 0, end = 0;  // samples with residuals; the state block is the state at `begin`
  bool has_next = false;   // then the simulation runs on to `end`, the next segment's start
  double state[4] = {0, 0, 0, 0};  // x, v, p1, p2 in solver units
};

struct Context {
  const LogData* log = nullptr;
  const std::vector<FreeParameter>* free = nullptr;
  const IdentifyOptions* options = nullptr;
  int preroll = 0;                 // periods of command history that set the spools
  plant::IntegratorOptions integrator;
  std::vector<double> motion_x, motion_v;  // the valves stage's input (from the mechanics)
};

template <class T>
plant::ParameterSet<T> make_params(const T* z, const Context& c) {
  using std::exp;
  plant::ParameterSet<T> p;
  for (int i = 0; i < plant::kParamCount; ++i) p.values[i] = T(c.log->params.values[i]);
  const auto& free = *c.free;
  for (std::size_t i = 0; i < free.size(); ++i) {
    const FreeParameter& fp = free[i];
    p[fp.id] = fp.kind == Scale::log ? fp.start * exp(z[i]) : fp.start + fp.scale * z[i];
  }
  return p;
}

// Per-sample robust loss folded into the residual (sign(r) sqrt(rho(r^2))), because Ceres' loss
// acts on a whole residual block and a block here is a segment of hundreds of samples.
template <class T>
T robust(const T& r, Loss loss, double c) {
  using std::abs;
  using std::log;
  using std::sqrt;
  if (loss == Loss::none) return r;
  const double a = std::abs(value_of(r));
  if (loss == Loss::huber) {
    if (a <= c) return r;
    const T mag = sqrt(2.0 * c * abs(r) - c * c);
    return value_of(r) > 0.0 ? mag : -mag;
  }
  const T q = r * r / (c * c);
  if (value_of(q) < 1e-12) return r;
  return r * sqrt(log(1.0 + q) / q);
}

template <class T>
void preroll_spools(const plant::Model<T>& m, const Context& c, int k0, T* xi1, T* xi2) {
  const LogData& log = *c.log;
  if (!m.has_lag) {
    *xi1 = m.deadband(T(log.u1[k0]));
    *xi2 = m.deadband(T(log.u2[k0]));
    return;
  }
  using std::exp;
  const int start = std::max(0, k0 - c.preroll);
  *xi1 = m.deadband(T(log.u1[start]));
  *xi2 = m.deadband(T(log.u2[start]));
  const T a = 1.0 - exp(-log.period_s / m.p[ParamId::valve_lag_s]);
  for (int k = start; k < k0; ++k) {
    *xi1 += a * (m.deadband(T(log.u1[k])) - *xi1);
    *xi2 += a * (m.deadband(T(log.u2[k])) - *xi2);
  }
}

// ---- valves: p1, p2 driven by the commands and the smoothed motion --------------------------
// RK4 is stable for h*lambda below about 2.8 on the negative real axis. The sub-step count is
// taken on the values, so a Jet's derivative parts follow the same steps.
constexpr double kRk4StableProduct = 2.5;

// The valves' fastest mode: the laminar branch near pressure balance in the smallest volume.
template <class T>
int valve_substeps(const plant::Model<T>& m, double period_s) {
  auto val = [&](ParamId id) { return std::abs(value_of(m.p[id])); };
  const double c_max = std::max({val(ParamId::c_fill1), val(ParamId::c_exh1), val(ParamId::c_fill2), val(ParamId::c_exh2)});
  const double v_min = std::min(val(ParamId::dead_volume1_m3), val(ParamId::dead_volume2_m3));
  double lambda = std::abs(value_of(m.gas_gain)) * c_max * std::abs(value_of(m.flow_gain)) *
                  std::abs(value_of(m.psi_at_laminar)) / (1.0 - plant::kLaminarRatio) / v_min;
  if (m.has_lag) lambda += 1.0 / val(ParamId::valve_lag_s);
  return std::clamp(static_cast<int>(std::ceil(period_s * lambda / kRk4StableProduct)), 1, 200);
}

template <class T>
void valve_rhs(const plant::Model<T>& m, double x, double v, const T* s, const T& db1, const T& db2, T* d) {
  T xi1 = s[2], xi2 = s[3];
  if (m.has_lag) {
    const T inv_lag = 1.0 / m.p[ParamId::valve_lag_s];
    d[2] = (db1 - s[2]) * inv_lag;
    d[3] = (db2 - s[3]) * inv_lag;
  } else {
    xi1 = db1;
    xi2 = db2;
    d[2] = T(0.0);
    d[3] = T(0.0);
  }
  T fill;
  const T mdot1 = m.chamber_mass_flow(s[0], xi1, m.p[ParamId::c_fill1], m.p[ParamId::c_exh1], &fill);
  const T mdot2 = m.chamber_mass_flow(s[1], xi2, m.p[ParamId::c_fill2], m.p[ParamId::c_exh2], &fill);
  const T& n = m.p[ParamId::polytropic_n];
  d[0] = (m.gas_gain * mdot1 - n * s[0] * m.area1 * v) / m.volume1(T(x));
  d[1] = (m.gas_gain * mdot2 + n * s[1] * m.area2 * v) / m.volume2(T(x));
}

template <class T, class Visit>
bool simulate_valves(const plant::Model<T>& m, const Context& c, const Segment& seg, T p1, T p2,
                     Visit&& visit, T* p1_end, T* p2_end) {
  const LogData& log = *c.log;
  const int substeps = valve_substeps(m, log.period_s);
  const double h = log.period_s / substeps;
  T s[4] = {p1, p2, T(0.0), T(0.0)};
  preroll_spools(m, c, seg.begin, &s[2], &s[3]);
  for (int k = seg.begin; k < seg.end; ++k) {
    visit(k, s[0], s[1]);
    if (k + 1 == seg.end && !seg.has_next) break;
    const T db1 = m.deadband(T(log.u1[k])), db2 = m.deadband(T(log.u2[k]));
    const double xa = c.motion_x[k], xb = c.motion_x[k + 1], va = c.motion_v[k], vb = c.motion_v[k + 1];
    for (int i = 0; i < substeps; ++i) {
      auto at = [&](double a, double b, double frac) { return a + frac * (b - a); };
      const double f0 = double(i) / substeps, f1 = (i + 0.5) / substeps, f2 = (i + 1.0) / substeps;
      T k1[4], k2[4], k3[4], k4[4], tmp[4];
      valve_rhs(m, at(xa, xb, f0), at(va, vb, f0), s, db1, db2, k1);
      for (int j = 0; j < 4; ++j) tmp[j] = s[j] + 0.5 * h * k1[j];
      valve_rhs(m, at(xa, xb, f1), at(va, vb, f1), tmp, db1, db2, k2);
      for (int j = 0; j < 4; ++j) tmp[j] = s[j] + 0.5 * h * k2[j];
      valve_rhs(m, at(xa, xb, f1), at(va, vb, f1), tmp, db1, db2, k3);
      for (int j = 0; j < 4; ++j) tmp[j] = s[j] + h * k3[j];
      valve_rhs(m, at(xa, xb, f2), at(va, vb, f2), tmp, db1, db2, k4);
      for (int j = 0; j < 4; ++j) s[j] += (h / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    }
    if (!std::isfinite(value_of(s[0])) || !std::isfinite(value_of(s[1]))) return false;
  }
  *p1_end = s[0];
  *p2_end = s[1];
  return true;
}

// ---- joint: the whole plant driven by the commands only ------------------------------------
template <class T, class Visit>
bool simulate_joint(const plant::Model<T>& m, const Context& c, const Segment& seg,
                    const plant::State<T>& s0, Visit&& visit, plant::State<T>* end) {
  const LogData& log = *c.log;
  plant::Data<T> data;
  plant::reset(data, s0);
  preroll_spools(m, c, seg.begin, &data.state.xi1, &data.state.xi2);
  for (int k = seg.begin; k < seg.end; ++k) {
    visit(k, data.state);
    if (k + 1 == seg.end && !seg.has_next) break;
    plant::step(m, data, T(log.u1[k]), T(log.u2[k]), log.period_s, c.integrator);
    const auto& st = data.state;
    if (!std::isfinite(value_of(st.x)) || !std::isfinite(value_of(st.v)) ||
        !std::isfinite(value_of(st.p1)) || !std::isfinite(value_of(st.p2)))
      return false;
  }
  *end = data.state;
  return true;
}

// ---- residual functors: one segment each ---------------------------------------------------
struct SegmentResidual {
  const Context* c;
  const Segment* seg;
  Stage stage;
  // The next segment's initial state, when there is one. It enters the continuity residuals
  // only, linearly, so ContinuedSegmentCost differentiates it by hand: the Jets stay narrower.
  mutable const double* next = nullptr;

  static int state_size(Stage stage) { return stage == Stage::joint ? 4 : 2; }
  int num_residuals() const {
    const int channels = stage == Stage::joint ? 4 : 2;
    return channels * (seg->end - seg->begin) + (seg->has_next ? state_size(stage) : 0);
  }
  // d(continuity residual i)/d(next state i).
  double next_slope(int i) const {
    const NoiseSigma& sg = c->log->sigma;
    const double w = c->options->continuity_weight;
    const double sigma_v = sg.x / kVelocityTimeS;
    if (stage == Stage::valves) return -w * kPScale / (i == 0 ? sg.p1 : sg.p2);
    const double slopes[4] = {kXScale / sg.x, kVScale / sigma_v, kPScale / sg.p1, kPScale / sg.p2};
    return -w * slopes[i];
  }

  template <class T>
  bool operator()(const T* z, const T* s, T* r) const { return eval(z, s, next, r); }

  template <class T>
  bool eval(const T* z, const T* s, const double* next_start, T* r) const {
    const plant::Model<T> m(make_params(z, *c));
    const LogData& log = *c->log;
    const NoiseSigma& sg = log.sigma;
    const Loss loss = c->options->loss;
    const double ls = c->options->loss_scale;
    const double w = c->options->continuity_weight;
    const double sigma_v = sg.x / kVelocityTimeS;
    T* out = r;
    if (stage == Stage::valves) {
      auto visit = [&](int k, const T& p1, const T& p2) {
        *out++ = robust(T((p1 - log.p1[k]) / sg.p1), loss, ls);
        *out++ = robust(T((p2 - log.p2[k]) / sg.p2), loss, ls);
      };
      T p1e, p2e;
      if (!simulate_valves(m, *c, *seg, T(s[0] * kPScale), T(s[1] * kPScale), visit, &p1e, &p2e)) return false;
      if (next_start) {
        *out++ = w * (p1e - next_start[0] * kPScale) / sg.p1;
        *out++ = w * (p2e - next_start[1] * kPScale) / sg.p2;
      }
    } else {
      auto visit = [&](int k, const plant::State<T>& st) {
        *out++ = robust(T((m.contact_force(st.x, st.v) - log.f[k]) / sg.f), loss, ls);
        *out++ = robust(T((st.p1 - log.p1[k]) / sg.p1), loss, ls);
        *out++ = robust(T((st.p2 - log.p2[k]) / sg.p2), loss, ls);
        *out++ = robust(T((st.x - log.x[k]) / sg.x), loss, ls);
      };
      plant::State<T> s0, e;
      s0.x = s[0] * kXScale;
      s0.v = s[1] * kVScale;
      s0.p1 = s[2] * kPScale;
      s0.p2 = s[3] * kPScale;
      if (!simulate_joint(m, *c, *seg, s0, visit, &e)) return false;
      if (next_start) {
        *out++ = w * (e.x - next_start[0] * kXScale) / sg.x;
        *out++ = w * (e.v - next_start[1] * kVScale) / sigma_v;
        *out++ = w * (e.p1 - next_start[2] * kPScale) / sg.p1;
        *out++ = w * (e.p2 - next_start[3] * kPScale) / sg.p2;
      }
    }
    return true;
  }
};

// The mechanics stage: equation error on every sample, no simulation. The force sensor against
// the contact law, f = K (x - xe), and the motion equation with the measured pressures and force,
// (M + payload) a = A1 (p1 - pa) - A2 (p2 - pa) - B v - Ff(v) - f + Fstop, with x, v, a from the
// smoothed position. Cheap and free of the output-error's local minima; its small
// errors-in-variables bias is what the joint stage removes.
struct MechanicsEquationResidual {
  const Context* c;
  int begin, end;

  template <class T>
  bool operator()(const T* z, T* r) const {
    const plant::Model<T> m(make_params(z, *c));
    const LogData& log = *c->log;
    const Loss loss = c->options->loss;
    const double ls = c->options->loss_scale;
    const double a1 = value_of(m.area1), a2 = value_of(m.area2);
    const double sigma_motion = std::sqrt(a1 * a1 * log.sigma.p1 * log.sigma.p1 +
                                          a2 * a2 * log.sigma.p2 * log.sigma.p2 + log.sigma.f * log.sigma.f);
    const T& pa = m.p[ParamId::ambient_pa];
    const T total_mass = m.p[ParamId::mass_kg] + m.p[ParamId::payload_kg];
    T* out = r;
    for (int k = begin; k < end; ++k) {
      const T x(log.x_smooth[k]), v(log.v_smooth[k]);
      *out++ = robust(T((m.contact_force(x, v) - log.f[k]) / log.sigma.f), loss, ls);
      const T drive = m.area1 * (log.p1[k] - pa) - m.area2 * (log.p2[k] - pa);
      const T rhs = drive - m.p[ParamId::viscous_nspm] * v - m.friction_force(v) - log.f[k] + m.end_stop_force(x, v);
      *out++ = robust(T((total_mass * log.a_smooth[k] - rhs) / sigma_motion), loss, ls);
    }
    return std::isfinite(value_of(r[0]));
  }
};

using SegmentCost2 = ceres::AutoDiffCostFunction<SegmentResidual, ceres::DYNAMIC, kZ, 2>;
using SegmentCost4 = ceres::AutoDiffCostFunction<SegmentResidual, ceres::DYNAMIC, kZ, 4>;

// A segment followed by another: the autodiff cost over (z, this state) plus the continuity
// residuals' linear dependence on the next state.
template <int kState>
class ContinuedSegmentCost final : public ceres::CostFunction {
 public:
  explicit ContinuedSegmentCost(SegmentResidual* functor)
      : functor_(functor), inner_(functor, functor->num_residuals()) {
    set_num_residuals(functor->num_residuals());
    mutable_parameter_block_sizes()->assign({kZ, kState, kState});
  }
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    functor_->next = p[2];  // Ceres evaluates one residual block on one thread at a time
    const double* inner_p[2] = {p[0], p[1]};
    double* inner_j[2] = {jac ? jac[0] : nullptr, jac ? jac[1] : nullptr};
    if (!inner_.Evaluate(inner_p, r, jac ? inner_j : nullptr)) return false;
    if (jac && jac[2]) {
      const int n = num_residuals();
      std::fill(jac[2], jac[2] + static_cast<std::ptrdiff_t>(n) * kState, 0.0);
      for (int i = 0; i < kState; ++i)
        jac[2][static_cast<std::ptrdiff_t>(n - kState + i) * kState + i] = functor_->next_slope(i);
    }
    return true;
  }

 private:
  SegmentResidual* functor_;  // owned by inner_
  ceres::AutoDiffCostFunction<SegmentResidual, ceres::DYNAMIC, kZ, kState> inner_;
};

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
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
          jacobians[0], l_.rows(), l_.cols()) = l_;
    return true;
  }

 private:
  Eigen::MatrixXd l_;
};

class ProgressCallback final : public ceres::IterationCallback {
 public:
  ProgressCallback(const IdentifyOptions& o, Stage stage, std::chrono::steady_clock::time_point t0)
      : options_(o), stage_(stage), t0_(t0) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (options_.progress) {
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
      options_.progress(ProgressEvent{stage_, s.iteration, s.cost, s.step_norm, elapsed});
    }
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const IdentifyOptions& options_;
  Stage stage_;
  std::chrono::steady_clock::time_point t0_;
};

// ---- the fit ---------------------------------------------------------------------------------
class Fitter {
 public:
  Fitter(const std::vector<LogData>& logs, const std::vector<FreeParameter>& free, const IdentifyOptions& o)
      : free_(free), options_(o), t0_(std::chrono::steady_clock::now()) {
    z_.assign(kZ, 0.0);
    const double lag = o.parameters[static_cast<int>(ParamId::valve_lag_s)].start;
    for (const LogData& log : logs) {
      auto c = std::make_unique<Context>();
      c->log = &log;
      c->free = &free_;
      c->options = &options_;
      // Enough history for the spool to forget its start (8 lags), within reason.
      const double lag_bound = std::max(lag, free_lag_upper());
      c->preroll = std::clamp(static_cast<int>(std::ceil(8.0 * lag_bound / log.period_s)), 0, 400);
      c->integrator.position_tol_m *= o.integrator_tolerance_scale;
      c->integrator.velocity_tol_mps *= o.integrator_tolerance_scale;
      c->integrator.pressure_tol_pa *= o.integrator_tolerance_scale;
      c->integrator.spool_tol *= o.integrator_tolerance_scale;
      if (o.integrator_fixed_step_s > 0.0) {
        // Every step accepted at the largest size: fixed steps of the same method.
        c->integrator.max_step_s = o.integrator_fixed_step_s;
        c->integrator.position_tol_m = c->integrator.velocity_tol_mps = 1e30;
        c->integrator.pressure_tol_pa = c->integrator.spool_tol = 1e30;
      }
      contexts_.push_back(std::move(c));
      segments_.push_back(make_segments(log));
    }
  }

  FitOutput run() {
    FitOutput out;
    for (Stage stage : options_.stages) {
      if (stage == Stage::valves) compute_motion();
      if (!active_slots(stage)) continue;
      StageSummary summary;
      if (!solve(stage, &summary, &out.message)) {
        out.stages.push_back(summary);
        return out;
      }
      out.stages.push_back(summary);
    }
    out.z.assign(z_.begin(), z_.begin() + static_cast<std::ptrdiff_t>(free_.size()));
    if (!covariance(&out)) return out;
    residual_statistics(&out);
    out.covariance_z *= out.residual_correlation_samples;
    out.ok = true;
    return out;
  }

 private:
  double free_lag_upper() const {
    for (const auto& fp : free_)
      if (fp.id == ParamId::valve_lag_s) return std::min(fp.value(fp.z_upper), 0.02);
    return 0.0;
  }

  std::vector<Segment> make_segments(const LogData& log) const {
    const int n = static_cast<int>(log.rows());
    const int len = std::max(10, static_cast<int>(std::lround(options_.segment_s / log.period_s)));
    std::vector<Segment> segs;
    for (int begin = 0; begin < n;) {
      int end = std::min(begin + len, n);
      if (n - end < len / 2) end = n;  // no stub at the end
      Segment s;
      s.begin = begin;
      s.end = end;
      s.has_next = end < n;
      // Start from the measurements: smoothed x and its derivative, p1, p2.
      s.state[0] = log.x_smooth[begin] / kXScale;
      s.state[1] = log.v_smooth[begin] / kVScale;
      s.state[2] = log.p1[begin] / kPScale;
      s.state[3] = log.p2[begin] / kPScale;
      segs.push_back(s);
      begin = end;
    }
    return segs;
  }

  int active_slots(Stage stage) const {
    int n = 0;
    for (const auto& fp : free_) n += in_stage(fp.id, stage) ? 1 : 0;
    return n;
  }

  // The valves stage's motion input: the smoothed position and its derivative.
  void compute_motion() {
    for (auto& c : contexts_) {
      c->motion_x = c->log->x_smooth;
      c->motion_v = c->log->v_smooth;
    }
  }

  double* state_block(Segment& s, Stage stage) { return stage == Stage::valves ? s.state + 2 : s.state; }

  // Builds the stage's problem; `blocks` gets z then every segment block in order.
  void build(Stage stage, ceres::Problem* problem, std::vector<double*>* blocks) {
    const int ss = SegmentResidual::state_size(stage);
    problem->AddParameterBlock(z_.data(), kZ);
    blocks->push_back(z_.data());
    std::vector<int> constant;
    for (int i = 0; i < kZ; ++i)
      if (i >= static_cast<int>(free_.size()) || !in_stage(free_[i].id, stage)) constant.push_back(i);
    if (!constant.empty()) problem->SetManifold(z_.data(), new ceres::SubsetManifold(kZ, constant));
    for (std::size_t i = 0; i < free_.size(); ++i) {
      if (!in_stage(free_[i].id, stage)) continue;
      problem->SetParameterLowerBound(z_.data(), static_cast<int>(i), free_[i].z_lower);
      problem->SetParameterUpperBound(z_.data(), static_cast<int>(i), free_[i].z_upper);
    }
    if (stage == Stage::mechanics) {
      constexpr int kChunk = 500;  // samples per residual block: enough blocks for the threads
      for (const auto& c : contexts_) {
        const int n = static_cast<int>(c->log->rows());
        for (int begin = 0; begin < n; begin += kChunk) {
          const int end = std::min(n, begin + kChunk);
          auto* functor = new MechanicsEquationResidual{c.get(), begin, end};
          problem->AddResidualBlock(
              new ceres::AutoDiffCostFunction<MechanicsEquationResidual, ceres::DYNAMIC, kZ>(functor, 2 * (end - begin)),
              nullptr, z_.data());
        }
      }
      return;
    }
    for (std::size_t l = 0; l < contexts_.size(); ++l) {
      auto& segs = segments_[l];
      for (auto& seg : segs) {
        problem->AddParameterBlock(state_block(seg, stage), ss);
        blocks->push_back(state_block(seg, stage));
      }
      for (std::size_t j = 0; j < segs.size(); ++j) {
        auto* functor = new SegmentResidual{contexts_[l].get(), &segs[j], stage};
        double* own = state_block(segs[j], stage);
        if (segs[j].has_next) {
          ceres::CostFunction* cost = ss == 4 ? static_cast<ceres::CostFunction*>(new ContinuedSegmentCost<4>(functor))
                                              : new ContinuedSegmentCost<2>(functor);
          problem->AddResidualBlock(cost, nullptr, z_.data(), own, state_block(segs[j + 1], stage));
        } else {
          const int nr = functor->num_residuals();
          ceres::CostFunction* cost = ss == 4 ? static_cast<ceres::CostFunction*>(new SegmentCost4(functor, nr))
                                              : new SegmentCost2(functor, nr);
          problem->AddResidualBlock(cost, nullptr, z_.data(), own);
        }
      }
    }
  }

  bool solve(Stage stage, StageSummary* summary, std::string* message) {
    ceres::Problem problem;
    std::vector<double*> blocks;
    build(stage, &problem, &blocks);
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    // The first two stages only have to bring the joint stage near its optimum.
    const bool last = stage == options_.stages.back();
    so.max_num_iterations = last ? options_.max_iterations : std::min(options_.max_iterations, 25);
    so.function_tolerance = last ? options_.function_tolerance : std::max(options_.function_tolerance, 1e-6);
    so.num_threads = options_.num_threads;
    // A trial step far from the start can make a segment diverge: that step is refused and the
    // trust region shrinks; only a long run of them is a failure.
    so.max_num_consecutive_invalid_steps = 50;
    so.logging_type = ceres::SILENT;
    // With bounds Ceres line-searches every step; bisection needs costs only, where the default
    // cubic interpolation would evaluate a Jacobian at every trial point.
    so.line_search_interpolation_type = ceres::BISECTION;
    ProgressCallback callback(options_, stage, t0_);
    so.callbacks.push_back(&callback);
    ceres::Solver::Summary s;
    ceres::Solve(so, &problem, &s);
    summary->stage = stage;
    summary->iterations = static_cast<int>(s.iterations.size()) - 1;
    summary->initial_cost = s.initial_cost;
    summary->final_cost = s.final_cost;
    summary->time_s = s.total_time_in_seconds;
    summary->converged = s.termination_type == ceres::CONVERGENCE;
    summary->termination = s.message;
    summary->full_report = s.FullReport();
    if (s.termination_type == ceres::FAILURE || !s.IsSolutionUsable() || !std::isfinite(s.final_cost)) {
      const bool at_start = s.iterations.size() <= 1;
      *message = std::string(to_string(stage)) + " stage: " +
                 (at_start ? "the simulation diverged at the start values (" : "solver failure (") + s.message + ")";
      return false;
    }
    return true;
  }

  bool covariance(FitOutput* out) {
    ceres::Problem problem;
    std::vector<double*> blocks;
    build(Stage::joint, &problem, &blocks);
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = blocks;
    eo.num_threads = options_.num_threads;
    double cost = 0.0;
    ceres::CRSMatrix jac;
    std::vector<double> residuals;
    if (!problem.Evaluate(eo, &cost, &residuals, nullptr, &jac)) {
      out->message = "the simulation diverged at the estimate (Jacobian evaluation failed)";
      return false;
    }
    const int nf = static_cast<int>(free_.size());
    int state_cols = 0;
    for (const auto& segs : segments_) state_cols += 4 * static_cast<int>(segs.size());
    const int z_cols = jac.num_cols - state_cols;  // the tangent size of z (nf) or kZ
    const int n = nf + state_cols;
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n, n);
    std::vector<std::pair<int, double>> row;
    for (int r = 0; r < jac.num_rows; ++r) {
      row.clear();
      for (int i = jac.rows[r]; i < jac.rows[r + 1]; ++i) {
        const int c = jac.cols[i];
        const int mapped = c < z_cols ? (c < nf ? c : -1) : nf + (c - z_cols);
        if (mapped >= 0 && jac.values[i] != 0.0) row.emplace_back(mapped, jac.values[i]);
      }
      for (const auto& [a, va] : row)
        for (const auto& [b, vb] : row) h(a, b) += va * vb;
    }
    out->residual_count = jac.num_rows;
    const int dof = std::max(1, jac.num_rows - n);
    out->residual_variance = 2.0 * cost / dof;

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
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(s);
    const Eigen::VectorXd lambda = eig.eigenvalues().cwiseMax(0.0);
    const double lambda_max = std::max(lambda.maxCoeff(), 1e-300);
    const double rcn = options_.min_reciprocal_condition_number;
    std::vector<bool> named(nf, false);
    for (int i = 0; i < nf; ++i) {
      if (lambda(i) >= rcn * lambda_max) continue;
      // The null direction's big components are the parameters the data cannot tell apart.
      const Eigen::VectorXd v = eig.eigenvectors().col(i);
      const double vmax = v.cwiseAbs().maxCoeff();
      for (int j = 0; j < nf; ++j)
        if (std::abs(v(j)) >= 0.5 * vmax && !named[j]) {
          named[j] = true;
          out->undetermined.emplace_back(plant::param_info(free_[j].id).name);
        }
    }
    const Eigen::MatrixXd sqrt_info = lambda.cwiseSqrt().asDiagonal() * eig.eigenvectors().transpose();

    ceres::Problem marginal;
    std::vector<double> zz(nf, 0.0);
    marginal.AddResidualBlock(new MarginalPrior(sqrt_info), nullptr, zz.data());
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.min_reciprocal_condition_number = rcn;
    co.null_space_rank = -1;  // drop (and report above) what the data cannot determine
    co.num_threads = options_.num_threads;
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> pairs{{zz.data(), zz.data()}};
    if (!cov.Compute(pairs, &marginal)) {
      out->message = "covariance: ceres::Covariance failed on the parameters' information matrix";
      return false;
    }
    Eigen::MatrixXd c(nf, nf);
    cov.GetCovarianceBlock(zz.data(), zz.data(), c.data());
    c = 0.5 * (c + c.transpose());
    out->covariance_z = out->residual_variance * c;
    out->sandwich_z = cluster_sandwich(jac, residuals, c, w, nf, z_cols, &out->clusters);
    return true;
  }

  // The cluster-robust ("sandwich") covariance with one cluster per segment: the spread of the
  // segments' score contributions, mapped through the marginal inverse information. It stays
  // honest when the residuals are coloured or the model is slightly wrong, where sigma^2 H^-1
  // would be too narrow.
  Eigen::MatrixXd cluster_sandwich(const ceres::CRSMatrix& jac, const std::vector<double>& r, const Eigen::MatrixXd& s_inv,
                                   const Eigen::MatrixXd& w, int nf, int z_cols, int* clusters) const {
    const int state_cols = static_cast<int>(w.rows());
    Eigen::MatrixXd meat = Eigen::MatrixXd::Zero(nf, nf);
    Eigen::VectorXd g_theta(nf), g_state(state_cols);
    int row = 0, count = 0;
    for (const auto& segs : segments_)
      for (const Segment& seg : segs) {
        const int rows = 4 * (seg.end - seg.begin) + (seg.has_next ? 4 : 0);
        g_theta.setZero();
        g_state.setZero();
        for (int k = row; k < row + rows; ++k)
          for (int i = jac.rows[k]; i < jac.rows[k + 1]; ++i) {
            const int col = jac.cols[i];
            const double v = jac.values[i] * r[k];
            if (col < z_cols) {
              if (col < nf) g_theta(col) += v;
            } else {
              g_state(col - z_cols) += v;
            }
          }
        // The parameters' rows of H^-1 applied to the score: S^-1 (g_theta - W^T g_state).
        const Eigen::VectorXd u = s_inv * (g_theta - w.transpose() * g_state);
        meat += u * u.transpose();
        row += rows;
        ++count;
      }
    *clusters = count;
    return count > 1 ? Eigen::MatrixXd(meat * (static_cast<double>(count) / (count - 1))) : meat;
  }

  void residual_statistics(FitOutput* out) {
    constexpr int kMaxLag = 200;
    struct Acc {
      double sum = 0, sum2 = 0, max_abs = 0;
      long long n = 0, outliers = 0;
      std::vector<double> lag_sum = std::vector<double>(kMaxLag + 1, 0.0);
      void add(double r) {
        sum += r, sum2 += r * r, max_abs = std::max(max_abs, std::abs(r)), ++n;
        outliers += std::abs(r) > 5.0 ? 1 : 0;
      }
      void add_segment(const std::vector<double>& r) {
        for (int lag = 1; lag <= kMaxLag; ++lag)
          for (std::size_t i = 0; i + lag < r.size(); ++i) lag_sum[lag] += r[i] * r[i + lag];
      }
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
    } acc[4];
    std::vector<double> series[4];
    for (std::size_t l = 0; l < contexts_.size(); ++l) {
      const Context& c = *contexts_[l];
      const LogData& log = *c.log;
      const plant::Model<double> m(make_params(z_.data(), c));
      for (const Segment& seg : segments_[l]) {
        plant::State<double> s0, e;
        s0.x = seg.state[0] * kXScale, s0.v = seg.state[1] * kVScale;
        s0.p1 = seg.state[2] * kPScale, s0.p2 = seg.state[3] * kPScale;
        for (auto& sr : series) sr.clear();
        auto visit = [&](int k, const plant::State<double>& st) {
          series[0].push_back((m.contact_force(st.x, st.v) - log.f[k]) / log.sigma.f);
          series[1].push_back((st.p1 - log.p1[k]) / log.sigma.p1);
          series[2].push_back((st.p2 - log.p2[k]) / log.sigma.p2);
          series[3].push_back((st.x - log.x[k]) / log.sigma.x);
        };
        simulate_joint(m, c, seg, s0, visit, &e);
        for (int i = 0; i < 4; ++i) {
          for (double r : series[i]) acc[i].add(r);
          acc[i].add_segment(series[i]);
        }
      }
    }
    const char* names[4] = {"f", "p1", "p2", "x"};
    for (int i = 0; i < 4; ++i) {
      ResidualStats r;
      r.channel = names[i];
      if (acc[i].n > 0) {
        const double n = static_cast<double>(acc[i].n);
        r.mean = acc[i].sum / n;
        r.std_dev = std::sqrt(std::max(0.0, acc[i].sum2 / n - r.mean * r.mean));
        r.max_abs = acc[i].max_abs;
        r.outlier_fraction = static_cast<double>(acc[i].outliers) / n;
      }
      out->residuals.push_back(r);
      out->residual_correlation_samples = std::max(out->residual_correlation_samples, acc[i].correlation_time());
    }
  }

  std::vector<FreeParameter> free_;
  const IdentifyOptions& options_;
  std::chrono::steady_clock::time_point t0_;
  std::vector<double> z_;
  std::vector<std::unique_ptr<Context>> contexts_;
  std::vector<std::vector<Segment>> segments_;
};

}  // namespace

FitOutput fit(const std::vector<LogData>& logs, const std::vector<FreeParameter>& free,
              const IdentifyOptions& options) {
  Fitter fitter(logs, free, options);
  return fitter.run();
}

}  // namespace pneuforce::identify::detail
