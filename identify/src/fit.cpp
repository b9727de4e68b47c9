// The staged multiple-shooting output-error fit. This is the one translation unit that
// instantiates Ceres' autodiff (build time): the segment simulations below are templates run
// with ceres::Jet for the Jacobians and with double for trajectories and residual statistics.
#include <algorithm>
#include <chrono>
#include <cmath>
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
// The friction law is stiff near v = 0: explicit RK4 needs sub-steps of 100 us (plant-model.md).
constexpr double kMaxSubstepS = 1e-4;
constexpr double kToleranceScale = 10.0;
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
  int substeps = 10;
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

// ---- mechanics: x, v driven by the measured pressures -------------------------------------
template <class T>
void mechanics_rhs(const plant::Model<T>& m, const T& x, const T& v, double p1, double p2, T* dx, T* dv) {
  const T& pa = m.p[ParamId::ambient_pa];
  const T force = m.area1 * (p1 - pa) - m.area2 * (p2 - pa) - m.p[ParamId::viscous_nspm] * v -
                  m.friction_force(v) - m.contact_force(x, v) + m.end_stop_force(x, v);
  *dx = v;
  *dv = force * m.inv_total_mass;
}

template <class T, class Visit>
bool simulate_mechanics(const plant::Model<T>& m, const Context& c, const Segment& seg, T x, T v,
                        Visit&& visit, T* x_end, T* v_end) {
  const LogData& log = *c.log;
  const double h = log.period_s / c.substeps;
  for (int k = seg.begin; k < seg.end; ++k) {
    visit(k, x, v);
    if (k + 1 == seg.end && !seg.has_next) break;
    const double p1a = log.p1[k], p1b = log.p1[k + 1], p2a = log.p2[k], p2b = log.p2[k + 1];
    for (int i = 0; i < c.substeps; ++i) {
      // Pressures between samples: linear interpolation of the measurements.
      const double s0 = double(i) / c.substeps, s1 = (i + 0.5) / c.substeps, s2 = (i + 1.0) / c.substeps;
      auto p1_at = [&](double s) { return p1a + s * (p1b - p1a); };
      auto p2_at = [&](double s) { return p2a + s * (p2b - p2a); };
      T k1x, k1v, k2x, k2v, k3x, k3v, k4x, k4v;
      mechanics_rhs(m, x, v, p1_at(s0), p2_at(s0), &k1x, &k1v);
      mechanics_rhs(m, T(x + 0.5 * h * k1x), T(v + 0.5 * h * k1v), p1_at(s1), p2_at(s1), &k2x, &k2v);
      mechanics_rhs(m, T(x + 0.5 * h * k2x), T(v + 0.5 * h * k2v), p1_at(s1), p2_at(s1), &k3x, &k3v);
      mechanics_rhs(m, T(x + h * k3x), T(v + h * k3v), p1_at(s2), p2_at(s2), &k4x, &k4v);
      x += (h / 6.0) * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
      v += (h / 6.0) * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
    }
    if (!std::isfinite(value_of(x)) || !std::isfinite(value_of(v))) return false;
  }
  *x_end = x;
  *v_end = v;
  return true;
}

// ---- valves: p1, p2 driven by the commands and the mechanics' motion ----------------------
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
  const double h = log.period_s / c.substeps;
  T s[4] = {p1, p2, T(0.0), T(0.0)};
  preroll_spools(m, c, seg.begin, &s[2], &s[3]);
  for (int k = seg.begin; k < seg.end; ++k) {
    visit(k, s[0], s[1]);
    if (k + 1 == seg.end && !seg.has_next) break;
    const T db1 = m.deadband(T(log.u1[k])), db2 = m.deadband(T(log.u2[k]));
    const double xa = c.motion_x[k], xb = c.motion_x[k + 1], va = c.motion_v[k], vb = c.motion_v[k + 1];
    for (int i = 0; i < c.substeps; ++i) {
      auto at = [&](double a, double b, double frac) { return a + frac * (b - a); };
      const double f0 = double(i) / c.substeps, f1 = (i + 0.5) / c.substeps, f2 = (i + 1.0) / c.substeps;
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
  bool eval(const T* z, const T* s, const double* next_state, T* r) const {
    const double* next = next_state;
    const plant::Model<T> m(make_params(z, *c));
    const LogData& log = *c->log;
    const NoiseSigma& sg = log.sigma;
    const Loss loss = c->options->loss;
    const double ls = c->options->loss_scale;
    const double w = c->options->continuity_weight;
    const double sigma_v = sg.x / kVelocityTimeS;
    T* out = r;
    if (stage == Stage::mechanics) {
      auto visit = [&](int k, const T& x, const T& v) {
        *out++ = robust(T((x - log.x[k]) / sg.x), loss, ls);
        *out++ = robust(T((m.contact_force(x, v) - log.f[k]) / sg.f), loss, ls);
      };
      T xe, ve;
      if (!simulate_mechanics(m, *c, *seg, T(s[0] * kXScale), T(s[1] * kVScale), visit, &xe, &ve)) return false;
      if (next) {
        *out++ = w * (xe - next[0] * kXScale) / sg.x;
        *out++ = w * (ve - next[1] * kVScale) / sigma_v;
      }
    } else if (stage == Stage::valves) {
      auto visit = [&](int k, const T& p1, const T& p2) {
        *out++ = robust(T((p1 - log.p1[k]) / sg.p1), loss, ls);
        *out++ = robust(T((p2 - log.p2[k]) / sg.p2), loss, ls);
      };
      T p1e, p2e;
      if (!simulate_valves(m, *c, *seg, T(s[0] * kPScale), T(s[1] * kPScale), visit, &p1e, &p2e)) return false;
      if (next) {
        *out++ = w * (p1e - next[0] * kPScale) / sg.p1;
        *out++ = w * (p2e - next[1] * kPScale) / sg.p2;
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
      if (next) {
        *out++ = w * (e.x - next[0] * kXScale) / sg.x;
        *out++ = w * (e.v - next[1] * kVScale) / sigma_v;
        *out++ = w * (e.p1 - next[2] * kPScale) / sg.p1;
        *out++ = w * (e.p2 - next[3] * kPScale) / sg.p2;
      }
    }
    return true;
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
      std::fill(jac[2], jac[2] + n * kState, 0.0);
      for (int i = 0; i < kState; ++i) jac[2][(n - kState + i) * kState + i] = functor_->next_slope(i);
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
      c->substeps = std::max(1, static_cast<int>(std::ceil(log.period_s / kMaxSubstepS - 1e-9)));
      // Enough history for the spool to forget its start (8 lags), within reason.
      const double lag_bound = std::max(lag, free_lag_upper());
      c->preroll = std::clamp(static_cast<int>(std::ceil(8.0 * lag_bound / log.period_s)), 0, 400);
      // The production integrator with its local tolerances 10x looser: a third fewer steps
      // (each one costs a Jacobian's worth of Jet arithmetic) for about 1 mN of force.
      c->integrator.position_tol_m *= kToleranceScale;
      c->integrator.velocity_tol_mps *= kToleranceScale;
      c->integrator.pressure_tol_pa *= kToleranceScale;
      c->integrator.spool_tol *= kToleranceScale;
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
      // Start from the measurements: x, a central-difference velocity, p1, p2.
      const int a = std::max(0, begin - 3), b = std::min(n - 1, begin + 3);
      s.state[0] = log.x[begin] / kXScale;
      s.state[1] = (b > a ? (log.x[b] - log.x[a]) / ((b - a) * log.period_s) : 0.0) / kVScale;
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

  // The mechanics' segment-wise motion, the valves stage's input.
  void compute_motion() {
    for (std::size_t l = 0; l < contexts_.size(); ++l) {
      Context& c = *contexts_[l];
      const plant::Model<double> m(make_params(z_.data(), c));
      c.motion_x.assign(c.log->rows(), 0.0);
      c.motion_v.assign(c.log->rows(), 0.0);
      for (const Segment& seg : segments_[l]) {
        auto visit = [&](int k, double x, double v) {
          c.motion_x[k] = x;
          c.motion_v[k] = v;
        };
        double xe = 0.0, ve = 0.0;
        if (!simulate_mechanics(m, c, seg, seg.state[0] * kXScale, seg.state[1] * kVScale, visit, &xe, &ve)) {
          // Keep the measured position where the mechanics cannot be simulated.
          for (int k = seg.begin; k < seg.end; ++k) c.motion_x[k] = c.log->x[k], c.motion_v[k] = 0.0;
        }
        if (seg.has_next) c.motion_x[seg.end] = xe, c.motion_v[seg.end] = ve;
      }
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
    so.max_num_iterations = options_.max_iterations;
    so.function_tolerance = options_.function_tolerance;
    so.num_threads = options_.num_threads;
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
    if (!problem.Evaluate(eo, &cost, nullptr, nullptr, &jac)) {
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
    if (state_cols > 0) {
      Eigen::MatrixXd reg = hss;
      reg.diagonal().array() += 1e-12 * std::max(1.0, hss.diagonal().maxCoeff());
      Eigen::LDLT<Eigen::MatrixXd> ldlt(reg);
      s -= hst.transpose() * ldlt.solve(hst);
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
    out->covariance_z = out->residual_variance * 0.5 * (c + c.transpose());
    return true;
  }

  void residual_statistics(FitOutput* out) {
    struct Acc {
      double sum = 0, sum2 = 0, max_abs = 0;
      long long n = 0, outliers = 0;
      void add(double r) {
        sum += r, sum2 += r * r, max_abs = std::max(max_abs, std::abs(r)), ++n;
        outliers += std::abs(r) > 5.0 ? 1 : 0;
      }
    } acc[4];
    for (std::size_t l = 0; l < contexts_.size(); ++l) {
      const Context& c = *contexts_[l];
      const LogData& log = *c.log;
      const plant::Model<double> m(make_params(z_.data(), c));
      for (const Segment& seg : segments_[l]) {
        plant::State<double> s0, e;
        s0.x = seg.state[0] * kXScale, s0.v = seg.state[1] * kVScale;
        s0.p1 = seg.state[2] * kPScale, s0.p2 = seg.state[3] * kPScale;
        auto visit = [&](int k, const plant::State<double>& st) {
          acc[0].add((m.contact_force(st.x, st.v) - log.f[k]) / log.sigma.f);
          acc[1].add((st.p1 - log.p1[k]) / log.sigma.p1);
          acc[2].add((st.p2 - log.p2[k]) / log.sigma.p2);
          acc[3].add((st.x - log.x[k]) / log.sigma.x);
        };
        simulate_joint(m, c, seg, s0, visit, &e);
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
