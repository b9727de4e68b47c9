// The staged multiple-shooting output-error fit. This is the one translation unit that
// instantiates Ceres' autodiff (build time): the segment simulations below are templates run
// with ceres::Jet for the Jacobians and with double for trajectories and residual statistics.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <memory>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <ceres/ceres.h>

#include "covariance.hpp"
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
double value_of(const ceres::Jet<double, N>& j) {
  return j.a;
}

struct Segment {
  int begin = 0, end = 0;          // samples with residuals; the state block is the state at `begin`
  bool has_next = false;           // then the simulation runs on to `end`, the next segment's start
  double state[4] = {0, 0, 0, 0};  // x, v, p1, p2 in solver units
};

struct Context {
  const LogData* log = nullptr;
  const std::vector<FreeParameter>* free = nullptr;
  const IdentifyOptions* options = nullptr;
  int preroll = 0;  // periods of command history that set the spools
  plant::IntegratorOptions integrator;
  std::vector<double> motion_x, motion_v;  // the valves stage's input (from the mechanics)
  // The valves equation error's regressors: the pressures smoothed by a local quadratic fit
  // (Savitzky-Golay, +-kValvesSgHalfWidth samples), their slopes and the slopes' noise.
  std::vector<double> p1s, dp1s, p2s, dp2s;
  double sigma_dp1 = 1.0, sigma_dp2 = 1.0;
};
// Short: the pressures follow the valves within milliseconds and the commands carry tones to 45 Hz.
constexpr int kValvesSgHalfWidth = 4;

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
  const double c_max =
      std::max({val(ParamId::c_fill1), val(ParamId::c_exh1), val(ParamId::c_fill2), val(ParamId::c_exh2)});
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
bool simulate_valves(const plant::Model<T>& m, const Context& c, const Segment& seg, T p1, T p2, Visit&& visit,
                     T* p1_end, T* p2_end) {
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
bool simulate_joint(const plant::Model<T>& m, const Context& c, const Segment& seg, const plant::State<T>& s0,
                    Visit&& visit, plant::State<T>* end) {
  const LogData& log = *c.log;
  plant::Data<T> data;
  plant::reset(data, s0);
  preroll_spools(m, c, seg.begin, &data.state.xi1, &data.state.xi2);
  for (int k = seg.begin; k < seg.end; ++k) {
    visit(k, data.state);
    if (k + 1 == seg.end && !seg.has_next) break;
    plant::step(m, data, T(log.u1[k]), T(log.u2[k]), log.period_s, c.integrator);
    const auto& st = data.state;
    if (!std::isfinite(value_of(st.x)) || !std::isfinite(value_of(st.v)) || !std::isfinite(value_of(st.p1)) ||
        !std::isfinite(value_of(st.p2)))
      return false;
  }
  *end = data.state;
  return true;
}

// ---- mechanics (output error): x, v driven by the measured pressures --------------------------
// RK4 with sub-steps below the stability limit of the fastest mechanical mode (the friction slope
// near v = 0, the contact spring, the end stops), taken on the values; the drive is linear
// between samples (the free run of free_run.cpp does the same in double).
template <class T>
int mechanics_substeps(const plant::Model<T>& m, double period_s) {
  auto val = [&](ParamId id) { return std::abs(value_of(m.p[id])); };
  const double mass = val(ParamId::mass_kg) + val(ParamId::payload_kg);
  const double slope = std::max(val(ParamId::static_n), val(ParamId::coulomb_n)) / val(ParamId::friction_smoothing_mps);
  const double lambda = (val(ParamId::viscous_nspm) + val(ParamId::env_damping_nspm) + slope) / mass +
                        std::sqrt((val(ParamId::stiffness_npm) + val(ParamId::stop_stiffness_npm)) / mass) +
                        val(ParamId::stop_damping_nspm) / mass;
  return std::clamp(static_cast<int>(std::ceil(period_s * lambda / kRk4StableProduct)), 1, 400);
}

template <class T, class Visit>
bool simulate_mechanics(const plant::Model<T>& m, const Context& c, const Segment& seg, T x, T v, Visit&& visit,
                        T* x_end, T* v_end) {
  const LogData& log = *c.log;
  const int substeps = mechanics_substeps(m, log.period_s);
  const double h = log.period_s / substeps;
  const T& pa = m.p[ParamId::ambient_pa];
  const T inv_mass = 1.0 / (m.p[ParamId::mass_kg] + m.p[ParamId::payload_kg]);
  const T& b = m.p[ParamId::viscous_nspm];
  for (int k = seg.begin; k < seg.end; ++k) {
    visit(k, x, v);
    if (k + 1 == seg.end && !seg.has_next) break;
    const T d0 = m.area1 * (log.p1[k] - pa) - m.area2 * (log.p2[k] - pa);
    const T d1 = m.area1 * (log.p1[k + 1] - pa) - m.area2 * (log.p2[k + 1] - pa);
    auto accel = [&](const T& xx, const T& vv, double frac) {
      return (d0 + frac * (d1 - d0) - b * vv - m.friction_force(vv) - m.contact_force(xx, vv) +
              m.end_stop_force(xx, vv)) *
             inv_mass;
    };
    for (int i = 0; i < substeps; ++i) {
      const double f0 = double(i) / substeps, fm = (i + 0.5) / substeps, f1 = (i + 1.0) / substeps;
      const T a1 = accel(x, v, f0), x1 = v;
      const T a2 = accel(x + 0.5 * h * x1, v + 0.5 * h * a1, fm), x2 = v + 0.5 * h * a1;
      const T a3 = accel(x + 0.5 * h * x2, v + 0.5 * h * a2, fm), x3 = v + 0.5 * h * a2;
      const T a4 = accel(x + h * x3, v + h * a3, f1), x4 = v + h * a3;
      x += (h / 6.0) * (x1 + 2.0 * x2 + 2.0 * x3 + x4);
      v += (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    }
    if (!std::isfinite(value_of(x)) || !std::isfinite(value_of(v))) return false;
  }
  *x_end = x;
  *v_end = v;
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
  bool operator()(const T* z, const T* s, T* r) const {
    return eval(z, s, next, r);
  }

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
    if (stage == Stage::mechanics) {  // output error: f and x from the measured pressures
      auto visit = [&](int k, const T& x, const T& v) {
        *out++ = log.f_at_rail(k) ? T(0.0) : robust(T((m.contact_force(x, v) - log.f[k]) / sg.f), loss, ls);
        *out++ = robust(T((x - log.x[k]) / sg.x), loss, ls);
      };
      T xe, ve;
      if (!simulate_mechanics(m, *c, *seg, T(s[0] * kXScale), T(s[1] * kVScale), visit, &xe, &ve)) return false;
      if (next_start) {
        *out++ = w * (xe - next_start[0] * kXScale) / sg.x;
        *out++ = w * (ve - next_start[1] * kVScale) / sigma_v;
      }
    } else if (stage == Stage::valves) {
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
        *out++ = log.f_at_rail(k) ? T(0.0) : robust(T((m.contact_force(st.x, st.v) - log.f[k]) / sg.f), loss, ls);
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
// (M + payload) a = A1 (p1 - pa) - A2 (p2 - pa) - B v - Ff(v) - f + Fstop, all signals parallel
// filtered by one Gaussian kernel (LogData::xf ...): the linear terms hold exactly between the
// filtered signals, so the smoothing biases nothing but the friction's nonlinearity near v = 0.
// Cheap and free of the output-error's local minima.
struct MechanicsEquationResidual {
  const Context* c;
  int begin, end;
  bool parallel;  // parallel-filtered regressors (no joint stage follows), else Savitzky-Golay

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
    // The friction is not linear in v: filtering v and then taking Ff(v) would be sharp at a
    // reversal where the filtered Ff(v) of the true motion is smooth (a biased Coulomb force).
    // Ff of the filtered velocity is filtered once more, with the same kernel.
    const int hw = log.filter_half_width;
    const std::vector<double>& g = log.filter_kernel;
    T* out = r;
    if (!parallel) {
      // Followed by a joint stage, which removes the equation error's bias: the Savitzky-Golay
      // motion against the raw pressures (the start the joint stage's evidence was measured from).
      for (int k = begin; k < end; ++k) {
        const T x(log.x_smooth[k]), v(log.v_smooth[k]);
        if (log.f_at_rail(k)) {  // the force, an input of the balance too, is clipped
          *out++ = T(0.0);
          *out++ = T(0.0);
          continue;
        }
        *out++ = robust(T((m.contact_force(x, v) - log.f[k]) / log.sigma.f), loss, ls);
        const T drive = m.area1 * (log.p1[k] - pa) - m.area2 * (log.p2[k] - pa);
        const T rhs = drive - m.p[ParamId::viscous_nspm] * v - m.friction_force(v) - log.f[k] + m.end_stop_force(x, v);
        *out++ = robust(T((total_mass * log.a_smooth[k] - rhs) / sigma_motion), loss, ls);
      }
      return std::isfinite(value_of(r[0]));
    }
    std::vector<T> friction(static_cast<std::size_t>(end - begin + 2 * hw));
    for (int k = begin - hw; k < end + hw; ++k) friction[k - begin + hw] = m.friction_force(T(log.vf[k]));
    for (int k = begin; k < end; ++k) {
      if (log.f_near_rail(k)) {
        *out++ = T(0.0);
        *out++ = T(0.0);
        continue;
      }
      const T x(log.xf[k]), v(log.vf[k]);
      *out++ = robust(T((m.contact_force(x, v) - log.ff[k]) / log.sigma.f), loss, ls);
      const T drive = m.area1 * (log.p1f[k] - pa) - m.area2 * (log.p2f[k] - pa);
      T filtered_friction(0.0);
      for (int j = -hw; j <= hw; ++j) filtered_friction += g[j + hw] * friction[k - j - begin + hw];
      const T rhs = drive - m.p[ParamId::viscous_nspm] * v - filtered_friction - log.ff[k] + m.end_stop_force(x, v);
      *out++ = robust(T((total_mass * log.af[k] - rhs) / sigma_motion), loss, ls);
    }
    return std::isfinite(value_of(r[0]));
  }
};

// The valves stage as equation error (the start of a joint stage): on every sample the pressure
// equations dp/dt = (gas_gain mdot(p, xi) -+ n p A v) / V(x) with the smoothed measured
// pressures and their Savitzky-Golay slopes, the smoothed motion, and the spools from the
// logged commands through the lag (the recursion of preroll_spools). No simulation: a few
// milliseconds per iteration where the output error simulated every segment. Its bias (the
// smoothing, the noisy regressors) is removed by the joint stage, as the mechanics'.
struct ValvesEquationResidual {
  const Context* c;
  int begin, end;

  template <class T>
  bool operator()(const T* z, T* r) const {
    using std::exp;
    const plant::Model<T> m(make_params(z, *c));
    const LogData& log = *c->log;
    T xi1, xi2;
    preroll_spools(m, *c, begin, &xi1, &xi2);
    const T a = m.has_lag ? T(1.0 - exp(-log.period_s / m.p[ParamId::valve_lag_s])) : T(1.0);
    const T& n = m.p[ParamId::polytropic_n];
    const Loss loss = c->options->loss;
    const double ls = c->options->loss_scale;
    T* out = r;
    for (int k = begin; k < end; ++k) {
      const T db1 = m.deadband(T(log.u1[k])), db2 = m.deadband(T(log.u2[k]));
      const T s1 = m.has_lag ? xi1 : db1, s2 = m.has_lag ? xi2 : db2;
      const T x(c->motion_x[k]), v(c->motion_v[k]), p1(c->p1s[k]), p2(c->p2s[k]);
      T fill;
      const T mdot1 = m.chamber_mass_flow(p1, s1, m.p[ParamId::c_fill1], m.p[ParamId::c_exh1], &fill);
      const T mdot2 = m.chamber_mass_flow(p2, s2, m.p[ParamId::c_fill2], m.p[ParamId::c_exh2], &fill);
      const T rate1 = (m.gas_gain * mdot1 - n * p1 * m.area1 * v) / m.volume1(x);
      const T rate2 = (m.gas_gain * mdot2 + n * p2 * m.area2 * v) / m.volume2(x);
      *out++ = robust(T((c->dp1s[k] - rate1) / c->sigma_dp1), loss, ls);
      *out++ = robust(T((c->dp2s[k] - rate2) / c->sigma_dp2), loss, ls);
      if (m.has_lag) {
        xi1 += a * (db1 - xi1);
        xi2 += a * (db2 - xi2);
      }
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

// What the joint stage's last Jacobian evaluation of one segment gave, and where: the
// covariance is computed at the final estimate, where the solver has just evaluated it, so it
// reuses these instead of evaluating the whole Jacobian once more (a fifth of the time on three
// 20 s logs).
struct JacobianCache {
  std::vector<double> residuals, jac_z, jac_own, jac_next;  // row-major, the blocks' full sizes
  std::vector<double> at;                                   // z (kZ), own state, next state
  bool valid = false;
};

// A joint-stage segment (4 states), continued or not, that keeps its last Jacobian in a cache.
class CachedJointSegmentCost final : public ceres::CostFunction {
 public:
  CachedJointSegmentCost(SegmentResidual* functor, JacobianCache* cache)
      : functor_(functor), cache_(cache), inner_(functor, functor->num_residuals()) {
    set_num_residuals(functor->num_residuals());
    if (functor->seg->has_next)
      mutable_parameter_block_sizes()->assign({kZ, 4, 4});
    else
      mutable_parameter_block_sizes()->assign({kZ, 4});
  }
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    const bool next = functor_->seg->has_next;
    functor_->next = next ? p[2] : nullptr;  // Ceres evaluates one residual block on one thread at a time
    const double* inner_p[2] = {p[0], p[1]};
    double* inner_j[2] = {jac ? jac[0] : nullptr, jac ? jac[1] : nullptr};
    if (!inner_.Evaluate(inner_p, r, jac ? inner_j : nullptr)) return false;
    const int n = num_residuals();
    if (next && jac && jac[2]) {
      std::fill(jac[2], jac[2] + static_cast<std::ptrdiff_t>(n) * 4, 0.0);
      for (int i = 0; i < 4; ++i) jac[2][static_cast<std::ptrdiff_t>(n - 4 + i) * 4 + i] = functor_->next_slope(i);
    }
    if (cache_ && jac) {
      cache_->valid = jac[0] && jac[1] && (!next || jac[2]);
      if (cache_->valid) {
        cache_->residuals.assign(r, r + n);
        cache_->jac_z.assign(jac[0], jac[0] + static_cast<std::ptrdiff_t>(n) * kZ);
        cache_->jac_own.assign(jac[1], jac[1] + static_cast<std::ptrdiff_t>(n) * 4);
        if (next) cache_->jac_next.assign(jac[2], jac[2] + static_cast<std::ptrdiff_t>(n) * 4);
        cache_->at.assign(p[0], p[0] + kZ);
        cache_->at.insert(cache_->at.end(), p[1], p[1] + 4);
        if (next) cache_->at.insert(cache_->at.end(), p[2], p[2] + 4);
      }
    }
    return true;
  }

 private:
  SegmentResidual* functor_;  // owned by inner_
  JacobianCache* cache_;      // owned by the Fitter; null: no cache
  ceres::AutoDiffCostFunction<SegmentResidual, ceres::DYNAMIC, kZ, 4> inner_;
};

// The segment states alone, the parameters held at z (doubles): Jets of the state's size (4)
// instead of the parameters' and the state's (20), for the joint stage's state pass.
struct StateOnlyResidual {
  const SegmentResidual* inner;
  const double* z;
  template <class T>
  bool operator()(const T* s, T* r) const {
    T zt[kZ];
    for (int i = 0; i < kZ; ++i) zt[i] = T(z[i]);
    return inner->eval(zt, s, inner->next, r);
  }
};

class StateOnlyCost final : public ceres::CostFunction {
 public:
  StateOnlyCost(SegmentResidual* functor, const double* z)
      : functor_(functor), inner_(new StateOnlyResidual{functor, z}, functor->num_residuals()) {
    set_num_residuals(functor->num_residuals());
    if (functor->seg->has_next)
      mutable_parameter_block_sizes()->assign({4, 4});
    else
      mutable_parameter_block_sizes()->assign({4});
  }
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    const bool next = functor_->seg->has_next;
    functor_->next = next ? p[1] : nullptr;
    double* inner_j[1] = {jac ? jac[0] : nullptr};
    if (!inner_.Evaluate(p, r, jac ? inner_j : nullptr)) return false;
    if (next && jac && jac[1]) {
      const int n = num_residuals();
      std::fill(jac[1], jac[1] + static_cast<std::ptrdiff_t>(n) * 4, 0.0);
      for (int i = 0; i < 4; ++i) jac[1][static_cast<std::ptrdiff_t>(n - 4 + i) * 4 + i] = functor_->next_slope(i);
    }
    return true;
  }

 private:
  std::unique_ptr<SegmentResidual> functor_;
  ceres::AutoDiffCostFunction<StateOnlyResidual, ceres::DYNAMIC, 4> inner_;
};

// Levenberg-Marquardt's damping is 1 / radius (relative to the scaled diagonal): at this radius
// the step is Gauss-Newton's to a part in 10^5.
constexpr double kUndampedRadius = 1e5;

class ProgressCallback final : public ceres::IterationCallback {
 public:
  ProgressCallback(const IdentifyOptions& o, Stage stage, std::chrono::steady_clock::time_point t0, int data_rows)
      : options_(o), stage_(stage), t0_(t0), data_rows_(std::max(1, data_rows)) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (options_.progress) {
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
      options_.progress(ProgressEvent{stage_, s.iteration, s.cost, s.step_norm, elapsed});
    }
    // The statistical stopping rule. Near the minimum a step that lowers the cost by dC moved
    // the estimate by d standard errors with d^2 = 2 dC / (s2 tau) (the covariance being
    // s2 tau H^-1); tau >= 1 and s2 = 2 C / m, so 2 dC / s2 < f^2 bounds d below f.
    // The joint stage only: the mechanics' output error (no joint stage) starts several standard
    // errors away and converges slowly; stopped by the rule, it left coloured residuals on the
    // spec rig (Ljung-Box Q 67 where it converges to 31, tests/identify/diagnostics_test.cpp).
    const double f = stage_ == Stage::joint ? options_.stop_fraction_of_std_error : 0.0;
    // Only a full step says so: a step the trust region (LM's damping) or the bounds' line
    // search shortened lowers the cost little however far the minimum is.
    if (f > 0.0 && s.iteration > 0 && s.step_is_successful && s.cost > 0.0 &&
        s.trust_region_radius >= kUndampedRadius && s.line_search_iterations <= 1) {
      const double s2 = 2.0 * s.cost / data_rows_;
      if (2.0 * s.cost_change / s2 < f * f) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "statistical rule: the last step moved the estimate by < %.3g standard errors",
                      f);
        reason_ = buf;
        return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
      }
    }
    return ceres::SOLVER_CONTINUE;
  }
  const std::string& reason() const { return reason_; }

 private:
  const IdentifyOptions& options_;
  Stage stage_;
  std::chrono::steady_clock::time_point t0_;
  int data_rows_;
  std::string reason_;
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
    // The coarse passes: the first 1/stride^k of each log's segments (k = K..1), tied by their
    // continuity residuals as in the full problem (shorter logs), the last one ending on its
    // own; K the largest with at least kMinCoarseSegments segments in the shortest log.
    constexpr std::size_t kMinCoarseSegments = 5;
    const std::size_t stride = static_cast<std::size_t>(std::max(1, o.coarse_segment_stride));
    std::size_t fewest = SIZE_MAX;
    for (const auto& segs : segments_) fewest = std::min(fewest, segs.size());
    std::vector<std::size_t> divisors;
    if (stride > 1)
      for (std::size_t d = stride; fewest != SIZE_MAX && (fewest + d - 1) / d >= kMinCoarseSegments; d *= stride)
        divisors.insert(divisors.begin(), d);
    for (std::size_t d : divisors) {
      Level level;
      level.divisor = static_cast<int>(d);
      for (const auto& all : segments_) {
        std::vector<Segment> part(
            all.begin(), all.begin() + static_cast<std::ptrdiff_t>(std::min(all.size(), (all.size() + d - 1) / d)));
        part.back().has_next = false;
        level.segments.push_back(std::move(part));
      }
      levels_.push_back(std::move(level));
    }
  }

  // Copies the fitted states of one segment set into another's segments that start at the same
  // sample (the others keep theirs: the measurements).
  static void copy_states(const std::vector<std::vector<Segment>>& from, std::vector<std::vector<Segment>>* to) {
    for (std::size_t l = 0; l < from.size(); ++l)
      for (const Segment& a : from[l])
        for (Segment& b : (*to)[l])
          if (b.begin == a.begin) std::copy(a.state, a.state + 4, b.state);
  }
  std::vector<std::vector<Segment>>& joint_segments() {
    return level_ >= 0 ? levels_[static_cast<std::size_t>(level_)].segments : segments_;
  }

  // The low-speed friction (static_n, stribeck_mps) is the joint stage's multi-minimum pair and
  // the mechanics stage does not fit it when a joint stage follows: start the joint stage from
  // the best point of a small grid around the start, scored by the joint cost in double (no
  // Jacobian) on the coarse segments, the segment states at the measurements.
  void friction_grid() {
    int is = -1, iv = -1;
    for (std::size_t i = 0; i < free_.size(); ++i) {
      if (free_[i].id == ParamId::static_n) is = static_cast<int>(i);
      if (free_[i].id == ParamId::stribeck_mps) iv = static_cast<int>(i);
    }
    if (is < 0 && iv < 0) return;
    const int was_level = level_;
    level_ = levels_.empty() ? -1 : 0;
    ceres::Problem problem;
    std::vector<double*> blocks;
    std::vector<BlockRows> layout;
    build({Stage::joint}, &problem, &blocks, &layout);
    ceres::Problem::EvaluateOptions eo;
    eo.num_threads = options_.num_threads;
    // Value factors around the current value: static in 0.6-1.6x, Stribeck in 0.4-2.5x.
    const double fs[5] = {0.6, 0.8, 1.0, 1.25, 1.6};
    const double fv[5] = {0.4, 0.63, 1.0, 1.6, 2.5};
    auto z_at = [&](int i, double base_z, double factor) {
      const FreeParameter& fp = free_[i];
      return std::clamp(fp.z_of(fp.value(base_z) * factor), fp.z_lower, fp.z_upper);
    };
    const double z_static = is >= 0 ? z_[is] : 0.0, z_stribeck = iv >= 0 ? z_[iv] : 0.0;
    double best = HUGE_VAL, best_s = z_static, best_v = z_stribeck;
    for (int a = 0; a < (is >= 0 ? 5 : 1); ++a)
      for (int b = 0; b < (iv >= 0 ? 5 : 1); ++b) {
        if (is >= 0) z_[is] = z_at(is, z_static, fs[a]);
        if (iv >= 0) z_[iv] = z_at(iv, z_stribeck, fv[b]);
        double cost = HUGE_VAL;
        if (problem.Evaluate(eo, &cost, nullptr, nullptr, nullptr) && std::isfinite(cost) && cost < best) {
          best = cost;
          best_s = is >= 0 ? z_[is] : 0.0;
          best_v = iv >= 0 ? z_[iv] : 0.0;
        }
      }
    if (is >= 0) z_[is] = best_s;
    if (iv >= 0) z_[iv] = best_v;
    level_ = was_level;
  }

  // The joint cost of the current level, HUGE_VAL when it cannot be evaluated.
  double level_cost() {
    double cost = HUGE_VAL;
    if (!evaluate_joint(&cost) || !std::isfinite(cost)) return HUGE_VAL;
    return cost;
  }

  // Multiple shooting's own local minima: a segment whose state settled where its simulation
  // misses the data (its residuals' mean square several times the noise's) restarts from the
  // previous segment's simulated end (or, first in its log, from the measurements); the
  // states are fitted again, then the level; kept when the level's cost ends lower.
  // Never a failure: a repair that does not end lower leaves the level as it was.
  void segment_repair(FitOutput* out) {
    constexpr double kBad = 4.0;  // mean square of the segment's residuals, in noise sigma^2
    std::vector<BlockRows> layout;
    double here = 0.0;
    std::vector<double> r;
    if (!evaluate_joint(&here, &r, &layout) || !std::isfinite(here)) return;
    auto& all = joint_segments();
    const std::vector<std::vector<Segment>> saved = all;
    const std::vector<double> z_saved = z_;
    const double w = options_.continuity_weight;
    std::size_t bi = 0;
    int repaired = 0;
    for (std::size_t l = 0; l < all.size(); ++l) {
      auto& segs = all[l];
      const LogData& log = *contexts_[l]->log;
      const NoiseSigma& sg = log.sigma;
      const double slope[4] = {kXScale / sg.x, kVScale * kVelocityTimeS / sg.x, kPScale / sg.p1, kPScale / sg.p2};
      std::vector<double> ms(segs.size(), 0.0);
      std::vector<std::array<double, 4>> end(segs.size());
      for (std::size_t j = 0; j < segs.size(); ++j) {
        const BlockRows& b = layout[bi + j];
        double sum2 = 0.0;
        for (int k = 0; k < b.samples * b.channels; ++k) sum2 += r[b.first_row + k] * r[b.first_row + k];
        ms[j] = sum2 / std::max(1, b.samples * b.channels);
        if (segs[j].has_next)
          for (int i = 0; i < 4; ++i)
            end[j][i] = saved[l][j + 1].state[i] + r[b.first_row + b.samples * b.channels + i] / (w * slope[i]);
      }
      for (std::size_t j = 0; j < segs.size(); ++j) {
        if (!(ms[j] > kBad)) continue;
        ++repaired;
        if (j > 0 && ms[j - 1] <= kBad) {
          std::copy(end[j - 1].begin(), end[j - 1].end(), segs[j].state);
        } else {
          const int k = segs[j].begin;
          segs[j].state[0] = log.x_smooth[k] / kXScale;
          segs[j].state[1] = log.v_smooth[k] / kVScale;
          segs[j].state[2] = log.p1[k] / kPScale;
          segs[j].state[3] = log.p2[k] / kPScale;
        }
      }
      bi += segs.size();
    }
    if (repaired == 0) return;
    StageSummary ss;
    solve_states(&ss);
    StageSummary cs;
    std::string message;
    const bool ok = solve(Stage::joint, &cs, &message);
    const double after = ok ? level_cost() : HUGE_VAL;
    char note[160];
    std::snprintf(note, sizeof note, ", segment repair (%d segments restarted; cost %.6g -> %.6g, %s)", repaired, here,
                  after, after < here ? "kept" : "undone");
    ss.method += note;
    cs.method += note;
    out->stages.push_back(ss);
    out->stages.push_back(cs);
    if (!(after < here)) {
      z_ = z_saved;
      all = saved;
    }
  }

  // The joint stage: coarse to fine, each pass from the previous one's parameters and, where the
  // segments are the same, its states; the new segments' states are fitted first with the
  // parameters held (the state pass), except on the first pass (the parameters are far).
  bool run_joint(FitOutput* out) {
    for (std::size_t lv = 0; lv < levels_.size(); ++lv) {
      level_ = static_cast<int>(lv);
      if (lv > 0) copy_states(levels_[lv - 1].segments, &levels_[lv].segments);
      if (!joint_pass(out, lv > 0 && options_.joint_state_pass)) return false;
    }
    level_ = -1;
    if (!levels_.empty()) copy_states(levels_.back().segments, &segments_);
    return joint_pass(out, !levels_.empty() && options_.joint_state_pass);
  }

  // One pass at the current level: the state pass (when asked), the joint solve, the repair.
  bool joint_pass(FitOutput* out, bool state_pass) {
    if (state_pass) {
      StageSummary ss;
      solve_states(&ss);
      out->stages.push_back(ss);
    }
    StageSummary cs;
    const bool ok = solve(Stage::joint, &cs, &out->message);
    out->stages.push_back(cs);
    if (ok && options_.segment_repair) segment_repair(out);
    return ok;
  }

  // The full joint problem at the current estimate, from one evaluation: its cost (HUGE_VAL when
  // it cannot be evaluated, as level_cost) and the largest correlation time (samples, Sokal's
  // window) of its data residuals, about 1 when the model explains the data to its noise.
  struct JointFit {
    double cost = HUGE_VAL, correlation_time = HUGE_VAL;
  };
  JointFit joint_fit() {
    std::vector<BlockRows> layout;
    double cost = 0.0;
    std::vector<double> r;
    if (!evaluate_joint(&cost, &r, &layout)) return {};
    const std::vector<ClassStats> acc = class_statistics(layout, r);
    double tau = 1.0;
    for (int c = 0; c < kChannelClasses; ++c)
      if (c != kContinuityClass && acc[c].sum2 > 0.0) tau = std::max(tau, acc[c].correlation_time());
    return {std::isfinite(cost) ? cost : HUGE_VAL, tau};
  }

  // The friction pair (static_n, stribeck_mps) of z moved from `from` by the factors, within
  // bounds. A pair with either at a bound has left its valley (seed 60 of the study: static_n at
  // 0, where a factor moves nothing): then both move from their start values.
  void move_friction(const std::vector<double>& from, int is, int iv, const double f[2]) {
    auto at_bound = [&](int i) {
      const FreeParameter& fp = free_[i];
      const double span = fp.z_upper - fp.z_lower;
      return from[i] - fp.z_lower < 1e-6 * span || fp.z_upper - from[i] < 1e-6 * span;
    };
    const bool from_start = at_bound(is) || at_bound(iv);
    for (int k = 0; k < 2; ++k) {
      const int i = k == 0 ? is : iv;
      const FreeParameter& fp = free_[i];
      z_[i] = std::clamp(fp.z_of((from_start ? fp.start : fp.value(from[i])) * f[k]), fp.z_lower, fp.z_upper);
    }
  }

  // A joint stage whose residuals stay coloured (correlation time above kColoured) may sit in
  // another minimum of the low-speed friction. The friction pair is moved from the estimate along
  // its valley both ways (x1.04, x0.8 and x0.96, x1.25) and the full level solved again from
  // there, the other parameters and the segment states where the estimate left them; when
  // neither ends lower, the same with moves a tenth the size (in log: x1.0039, x0.978 and back).
  // The lowest cost is kept, and while a move ends lower and the residuals stay coloured the
  // moves are tried again from the new estimate (at most three rounds; a fit only mildly
  // coloured, up to kColouredResidualSamples, gets one round of the large moves). A move that ends lower
  // with white residuals ends the restart (the other move ran 50-110 s on seed 2 to end back in
  // the second minimum). The minima are of two sizes: seed 30 of the study's second minimum is
  // 4 % / 33 % away (static, Stribeck), seed 82's near one 0.4 % / 1.5 %, which the large moves
  // jump over (both ended higher) and a small one does not. The small moves only when the large
  // ones failed: a fit they leave white follows the path it did before them, and on a rig the
  // model does not explain (whose residuals no move makes white) every extra tier is two more
  // solves of the full level (the mismatch study's LuGre fit, side by side with the restart of
  // before: 701 s against 556 s; with every tier in every round it had not finished after 16
  // minutes). Not a rerun from the joint stage's start (the first version):
  // on seed 30 every such rerun's coarse level ended in the same point and its full level in the
  // same second minimum; the minimum is one of the full level.
  void friction_restart(FitOutput* out) {
    // Fits in the main minimum end at 1.0-1.13 samples (seeds 1-20 and 61-100 of the study),
    // the stuck ones at 1.97 (seed 86), 8.27 (seed 82) and 11-13 (seed 30).
    constexpr double kColoured = 1.5;
    // Static up where Stribeck is down, and back; the small tier is exp(0.1 ln) of the large.
    constexpr double kFrictionMoves[2][2][2] = {{{1.04, 0.8}, {0.96, 1.25}}, {{1.0039, 0.9779}, {0.9961, 1.0226}}};
    int is = -1, iv = -1;
    for (std::size_t i = 0; i < free_.size(); ++i) {
      if (free_[i].id == ParamId::static_n) is = static_cast<int>(i);
      if (free_[i].id == ParamId::stribeck_mps) iv = static_cast<int>(i);
    }
    if (is < 0 || iv < 0) return;
    const JointFit start = joint_fit();
    double best = start.cost, best_tau = start.correlation_time;  // of the point kept so far
    // Above kColoured and up to the correlation the summary flags (kColouredResidualSamples, the
    // first version's threshold: seed 86 came here) one round of the large moves: a rig the model
    // does not quite explain ends here too, and pays two solves of the full level, not twelve.
    const bool strongly = start.correlation_time > kColouredResidualSamples;
    const int rounds = strongly ? 3 : 1;
    const int tiers = strongly ? 2 : 1;
    // The moves of one tier from the current estimate; the lowest end kept. With stop_when_white
    // a move that ends white ends the tier (the data explained).
    auto try_tier = [&](std::size_t t, int round, bool stop_when_white) {
      const std::vector<double> z_est = z_;
      const std::vector<std::vector<Segment>> segments_est = segments_;
      std::vector<double> best_z = z_;
      std::vector<std::vector<Segment>> best_segments = segments_;
      bool moved = false;
      for (const auto& f : kFrictionMoves[t]) {
        z_ = z_est;
        segments_ = segments_est;
        move_friction(z_est, is, iv, f);
        FitOutput trial;
        level_ = -1;
        const bool ok = joint_pass(&trial, true);
        const JointFit fit = joint_fit();
        const double cost = ok ? fit.cost : HUGE_VAL;
        char note[160];
        std::snprintf(note, sizeof note, ", friction restart %d x%.4g, x%.4g (cost %.6g against %.6g, %s)", round, f[0],
                      f[1], cost, best, cost < best ? "kept" : "not kept");
        for (StageSummary& st : trial.stages) {
          st.method += note;
          out->stages.push_back(st);
        }
        if (cost < best)
          best = cost, best_tau = fit.correlation_time, best_z = z_, best_segments = segments_, moved = true;
        if (stop_when_white && cost == best && !(fit.correlation_time > kColoured)) break;
      }
      z_ = best_z;
      segments_ = best_segments;
      return moved;
    };
    // Read after every tier: the tiers move best_tau.
    auto white = [&best_tau] { return !(best_tau > kColoured); };
    for (int round = 1; round <= rounds; ++round) {
      if (white()) return;
      // The small moves only when the large ones ended no lower.
      const bool large_kept = try_tier(0, round, true);
      if (!large_kept && !(tiers > 1 && try_tier(1, round, true))) return;
      // A large move that ends white can end beside the main minimum instead of in it: seeds 142
      // and 152 of the study ended 35 and 92 cost units above it (of 33,132 and 28,445), white,
      // their static friction 17.5 and 6.6 reported errors from the truth. The small moves from
      // there (about a second of solving each) reach it.
      if (large_kept && tiers > 1 && white()) {
        try_tier(1, round, false);
        return;
      }
    }
  }

  FitOutput run() {
    FitOutput out;
    for (Stage stage : options_.stages) {
      if (stage == Stage::valves) compute_motion();
      if (!active_slots(stage)) continue;
      if (stage == Stage::joint) {
        if (options_.friction_grid) friction_grid();
        if (!run_joint(&out)) return out;
        if (options_.friction_restart) friction_restart(&out);
        continue;
      }
      StageSummary summary;
      if (!solve(stage, &summary, &out.message)) {
        out.stages.push_back(summary);
        return out;
      }
      out.stages.push_back(summary);
      if (stage == Stage::mechanics && !has_stage(options_.stages, Stage::joint)) {
        // No joint stage will remove the equation error's bias (the smoothing's blur of the
        // friction near v = 0): the mechanics' own output error does, the motion simulated
        // per segment from the measured pressures against the measured x and f.
        mechanics_output_error_ = true;
        StageSummary oe;
        const bool ok = solve(stage, &oe, &out.message);
        out.stages.push_back(oe);
        if (!ok) return out;
      }
    }
    out.z.assign(z_.begin(), z_.begin() + static_cast<std::ptrdiff_t>(free_.size()));
    const bool ok = covariance(&out);
    caches_.clear();
    if (!ok) return out;
    out.ok = true;
    return out;
  }

 private:
  // The joint problem of the current level evaluated at the current parameters and states
  // (double, no Jacobian): its cost and, on request, its residuals and their block layout.
  bool evaluate_joint(double* cost, std::vector<double>* residuals = nullptr,
                      std::vector<BlockRows>* layout = nullptr) {
    ceres::Problem problem;
    std::vector<double*> blocks;
    std::vector<BlockRows> rows;
    build({Stage::joint}, &problem, &blocks, &rows);
    ceres::Problem::EvaluateOptions eo;
    eo.num_threads = options_.num_threads;
    if (!problem.Evaluate(eo, cost, residuals, nullptr, nullptr)) return false;
    if (layout) *layout = std::move(rows);
    return true;
  }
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

  bool active(std::size_t i, const std::vector<Stage>& set) const {
    for (Stage st : set)
      if (in_stage(free_[i].id, st, options_.stages)) return true;
    return false;
  }
  int active_slots(Stage stage) const {
    int n = 0;
    for (std::size_t i = 0; i < free_.size(); ++i) n += active(i, {stage}) ? 1 : 0;
    return n;
  }

  // The valves stage's motion input: the smoothed position and its derivative.
  void compute_motion() {
    for (auto& c : contexts_) {
      c->motion_x = c->log->x_smooth;
      c->motion_v = c->log->v_smooth;
      if (!valves_equation_error()) continue;
      std::vector<double> curvature;
      savitzky_golay(c->log->p1, c->log->period_s, kValvesSgHalfWidth, &c->p1s, &c->dp1s, &curvature);
      savitzky_golay(c->log->p2, c->log->period_s, kValvesSgHalfWidth, &c->p2s, &c->dp2s, &curvature);
      // The slope of a local quadratic fit is sum_j j y_j / sum_j j^2 / h: white noise sigma gives
      // sigma / (h sqrt(sum_j j^2)).
      double s2 = 0.0;
      for (int j = -kValvesSgHalfWidth; j <= kValvesSgHalfWidth; ++j) s2 += double(j) * j;
      c->sigma_dp1 = c->log->sigma.p1 / (c->log->period_s * std::sqrt(s2));
      c->sigma_dp2 = c->log->sigma.p2 / (c->log->period_s * std::sqrt(s2));
    }
  }
  // The valves stage runs as equation error only as the start of a joint stage: without one it
  // is the last word on its parameters and keeps the output error (and its covariance).
  bool valves_equation_error() const {
    return options_.valves_equation_error && has_stage(options_.stages, Stage::joint);
  }

  double* state_block(Segment& s, Stage stage) { return stage == Stage::valves ? s.state + 2 : s.state; }

  // Builds the problem of a set of stages (one to solve, or those the covariance is computed
  // from); `blocks` gets z then every segment block in order, `layout` the rows of every
  // residual block in the order they were added (the order of Problem::Evaluate's residuals).
  void build(const std::vector<Stage>& set, ceres::Problem* problem, std::vector<double*>* blocks,
             std::vector<BlockRows>* layout) {
    problem->AddParameterBlock(z_.data(), kZ);
    blocks->push_back(z_.data());
    std::vector<int> constant;
    for (int i = 0; i < kZ; ++i)
      if (i >= static_cast<int>(free_.size()) || !active(static_cast<std::size_t>(i), set)) constant.push_back(i);
    if (!constant.empty()) problem->SetManifold(z_.data(), new ceres::SubsetManifold(kZ, constant));
    for (std::size_t i = 0; i < free_.size(); ++i) {
      if (!active(i, set)) continue;
      problem->SetParameterLowerBound(z_.data(), static_cast<int>(i), free_[i].z_lower);
      problem->SetParameterUpperBound(z_.data(), static_cast<int>(i), free_[i].z_upper);
    }
    int row = 0;
    for (Stage stage : set) add_stage(stage, problem, blocks, layout, &row);
  }

  void add_stage(Stage stage, ceres::Problem* problem, std::vector<double*>* blocks, std::vector<BlockRows>* layout,
                 int* row) {
    if (stage == Stage::mechanics && !mechanics_output_error_)
      add_mechanics_equation_error(problem, layout, row);
    else if (stage == Stage::valves && valves_equation_error())
      add_valves_equation_error(problem, layout, row);
    else
      add_segments(stage, problem, blocks, layout, row);
  }

  // The mechanics' force balance as equation error, in blocks of 500 samples per log (enough
  // blocks for the threads). The filtered signals are valid away from the ends, the filtered
  // friction one kernel width further in.
  void add_mechanics_equation_error(ceres::Problem* problem, std::vector<BlockRows>* layout, int* row) {
    const bool parallel = !has_stage(options_.stages, Stage::joint);
    add_equation_error<MechanicsEquationResidual>(
        Stage::mechanics, [parallel](const LogData& log) { return parallel ? 2 * log.filter_half_width : 0; },
        [parallel](Context* c, int begin, int end) {
          return new MechanicsEquationResidual{c, begin, end, parallel};
        },
        problem, layout, row);
  }

  // The chamber pressures' rates as equation error, in blocks of 500 samples per log.
  void add_valves_equation_error(ceres::Problem* problem, std::vector<BlockRows>* layout, int* row) {
    add_equation_error<ValvesEquationResidual>(
        Stage::valves, [](const LogData&) { return 0; },
        [](Context* c, int begin, int end) {
          return new ValvesEquationResidual{c, begin, end};
        },
        problem, layout, row);
  }

  // Each log's samples [first(log), rows - first(log)) in blocks of 500, one residual block of
  // 2 channels each, its functor from make(context, begin, end).
  template <class Residual, class First, class Make>
  void add_equation_error(Stage stage, First first, Make make, ceres::Problem* problem, std::vector<BlockRows>* layout,
                          int* row) {
    constexpr int kChunk = 500;
    for (const auto& c : contexts_) {
      const int from = first(*c->log);
      const int n = static_cast<int>(c->log->rows()) - from;
      for (int begin = from; begin < n; begin += kChunk) {
        const int end = std::min(n, begin + kChunk);
        problem->AddResidualBlock(
            new ceres::AutoDiffCostFunction<Residual, ceres::DYNAMIC, kZ>(make(c.get(), begin, end), 2 * (end - begin)),
            nullptr, z_.data());
        layout->push_back({*row, end - begin, 2, 0, stage, false, static_cast<int>(&c - contexts_.data())});
        *row += 2 * (end - begin);
      }
    }
  }

  // The stage's segments, each simulated from its own state (multiple shooting), tied to the
  // next one by continuity residuals.
  void add_segments(Stage stage, ceres::Problem* problem, std::vector<double*>* blocks, std::vector<BlockRows>* layout,
                    int* row) {
    const int ss = SegmentResidual::state_size(stage);
    for (std::size_t l = 0; l < contexts_.size(); ++l) {
      auto& segs = stage == Stage::joint ? joint_segments()[l] : segments_[l];
      for (auto& seg : segs) {
        problem->AddParameterBlock(state_block(seg, stage), ss);
        blocks->push_back(state_block(seg, stage));
      }
      for (std::size_t j = 0; j < segs.size(); ++j) {
        auto* functor = new SegmentResidual{contexts_[l].get(), &segs[j], stage};
        double* own = state_block(segs[j], stage);
        const int nr = functor->num_residuals();
        const int channels = stage == Stage::joint ? 4 : 2;
        layout->push_back(
            {*row, segs[j].end - segs[j].begin, channels, segs[j].has_next ? ss : 0, stage, true, static_cast<int>(l)});
        *row += nr;
        if (stage == Stage::joint) {
          JacobianCache* cache = nullptr;
          if (cache_jacobians_) {
            caches_.push_back(std::make_unique<JacobianCache>());
            cache = caches_.back().get();
          }
          auto* cost = new CachedJointSegmentCost(functor, cache);
          if (segs[j].has_next)
            problem->AddResidualBlock(cost, nullptr, z_.data(), own, state_block(segs[j + 1], stage));
          else
            problem->AddResidualBlock(cost, nullptr, z_.data(), own);
        } else if (segs[j].has_next) {
          ceres::CostFunction* cost = ss == 4 ? static_cast<ceres::CostFunction*>(new ContinuedSegmentCost<4>(functor))
                                              : new ContinuedSegmentCost<2>(functor);
          problem->AddResidualBlock(cost, nullptr, z_.data(), own, state_block(segs[j + 1], stage));
        } else {
          ceres::CostFunction* cost = ss == 4 ? static_cast<ceres::CostFunction*>(new SegmentCost4(functor, nr))
                                              : new SegmentCost2(functor, nr);
          problem->AddResidualBlock(cost, nullptr, z_.data(), own);
        }
      }
    }
  }

  // The joint stage's segment states with the parameters held: a cheap start for the states
  // the fit would otherwise move over its first, full-width iterations (the measured x, p1,
  // p2 and the smoothed v leave large continuity jumps). Never a failure: a state pass that
  // does not help leaves the states where they were.
  void solve_states(StageSummary* summary) {
    ceres::Problem::Options po;
    ceres::Problem problem(po);
    for (std::size_t l = 0; l < contexts_.size(); ++l) {
      auto& segs = joint_segments()[l];
      for (std::size_t j = 0; j < segs.size(); ++j) {
        auto* functor = new SegmentResidual{contexts_[l].get(), &segs[j], Stage::joint};
        auto* cost = new StateOnlyCost(functor, z_.data());
        if (segs[j].has_next)
          problem.AddResidualBlock(cost, nullptr, segs[j].state, segs[j + 1].state);
        else
          problem.AddResidualBlock(cost, nullptr, segs[j].state);
      }
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    so.max_num_iterations = 30;
    so.function_tolerance = 1e-4;
    so.num_threads = options_.num_threads;
    so.max_num_consecutive_invalid_steps = 50;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary s;
    ceres::Solve(so, &problem, &s);
    summary->stage = Stage::joint;
    summary->method = level_ >= 0
                          ? "output error, segment states only, first 1/" +
                                std::to_string(levels_[static_cast<std::size_t>(level_)].divisor) + " of each log"
                          : "output error, segment states only";
    summary->iterations = static_cast<int>(s.iterations.size()) - 1;
    summary->initial_cost = s.initial_cost;
    summary->final_cost = s.final_cost;
    summary->time_s = s.total_time_in_seconds;
    summary->termination_type = s.termination_type == ceres::CONVERGENCE      ? Termination::converged
                                : s.termination_type == ceres::NO_CONVERGENCE ? Termination::iteration_cap
                                                                              : Termination::failed;
    summary->converged = summary->termination_type == Termination::converged;
    summary->termination = s.message;
    summary->full_report = s.FullReport();
  }

  // The solver's options for a stage: its iteration and tolerance limits, threads, and the
  // settings that keep a diverging trial step from ending the fit.
  ceres::Solver::Options solver_options(Stage stage) const {
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    // The first two stages only have to bring the joint stage near its optimum; a stage that
    // is the last for its parameters runs to the configured limits.
    const bool last = stage == Stage::joint || !has_stage(options_.stages, Stage::joint);
    so.max_num_iterations = last ? options_.max_iterations : std::min(options_.max_iterations, 25);
    so.function_tolerance = last ? options_.function_tolerance : std::max(options_.function_tolerance, 1e-6);
    // The valves equation error (a joint stage follows) reaches its minimum's neighbourhood in
    // 3-4 iterations and then creeps along a weak direction by 1e-4 of the cost per iteration
    // (20 more on three 20 s logs) that the joint stage decides anyway.
    if (stage == Stage::valves && valves_equation_error())
      so.function_tolerance = std::max(so.function_tolerance, 1e-4);
    so.num_threads = options_.num_threads;
    // A trial step far from the start can make a segment diverge: that step is refused and the
    // trust region shrinks; only a long run of them is a failure.
    so.max_num_consecutive_invalid_steps = 50;
    so.logging_type = ceres::SILENT;
    // With bounds Ceres line-searches every step; bisection needs costs only, where the default
    // cubic interpolation would evaluate a Jacobian at every trial point.
    so.line_search_interpolation_type = ceres::BISECTION;
    return so;
  }

  // The full joint problem, first one iteration, then the rest only if the Gauss-Newton step
  // from there would move the estimate by f standard errors or more (the statistical rule).
  // Returns the iterations; `reason` says why it stopped when the rule stopped it.
  int solve_with_statistical_rule(ceres::Solver::Options so, ceres::Problem* problem, ceres::Solver::Summary* out,
                                  std::string* reason, StageSummary* summary) {
    const double f = options_.stop_fraction_of_std_error;
    ceres::Solver::Summary& s = *out;
    int iterations = 0;
    // The full problem starts near its minimum (the coarse levels did the travelling). After
    // one iteration the solver has evaluated the Jacobian at the new point (kept in the
    // caches): the Gauss-Newton step from there, in standard errors, says whether a second
    // iteration (another Jacobian, the most expensive thing here) would move the estimate.
    ceres::Solver::Options first = so;
    first.max_num_iterations = 1;
    ceres::Solve(first, problem, &s);
    iterations = static_cast<int>(s.iterations.size()) - 1;
    double d2 = HUGE_VAL;
    if (s.termination_type == ceres::NO_CONVERGENCE && s.IsSolutionUsable() && gauss_newton_decrement(&d2) &&
        d2 < f * f) {
      s.termination_type = ceres::USER_SUCCESS;
      char buf[200];
      std::snprintf(buf, sizeof buf,
                    "statistical rule: the Gauss-Newton step at the estimate moves it by < %.3g standard errors "
                    "(%.3g)",
                    f, std::sqrt(d2));
      *reason = buf;
    } else if (s.termination_type == ceres::NO_CONVERGENCE) {
      ceres::Solver::Summary rest;
      so.max_num_iterations -= 1;
      ceres::Solve(so, problem, &rest);
      iterations += static_cast<int>(rest.iterations.size()) - 1;
      rest.initial_cost = s.initial_cost;
      rest.total_time_in_seconds += s.total_time_in_seconds;
      const std::string first_report = s.FullReport();
      s = rest;
      summary->full_report = first_report + "\n";
    }
    return iterations;
  }

  bool solve(Stage stage, StageSummary* summary, std::string* message) {
    ceres::Problem problem;
    std::vector<double*> blocks;
    std::vector<BlockRows> layout;
    caches_.clear();
    cache_jacobians_ = stage == Stage::joint && level_ < 0;
    build({stage}, &problem, &blocks, &layout);
    cache_jacobians_ = false;
    ceres::Solver::Options so = solver_options(stage);
    int data_rows = 0;
    for (const auto& b : layout) data_rows += b.samples * b.channels;
    ProgressCallback callback(options_, stage, t0_, data_rows);
    so.callbacks.push_back(&callback);
    ceres::Solver::Summary s;
    int iterations = 0;
    std::string reason;
    const double f = options_.stop_fraction_of_std_error;
    if (stage == Stage::joint && level_ < 0 && f > 0.0 && so.max_num_iterations > 1) {
      iterations = solve_with_statistical_rule(so, &problem, &s, &reason, summary);
    } else {
      ceres::Solve(so, &problem, &s);
      iterations = static_cast<int>(s.iterations.size()) - 1;
    }
    summary->stage = stage;
    summary->iterations = iterations;
    summary->initial_cost = s.initial_cost;
    summary->final_cost = s.final_cost;
    summary->time_s = s.total_time_in_seconds;
    summary->termination_type = s.termination_type == ceres::CONVERGENCE || s.termination_type == ceres::USER_SUCCESS
                                    ? Termination::converged
                                : s.termination_type == ceres::NO_CONVERGENCE ? Termination::iteration_cap
                                                                              : Termination::failed;
    summary->converged = summary->termination_type == Termination::converged;
    summary->termination =
        s.termination_type == ceres::USER_SUCCESS ? (reason.empty() ? callback.reason() : reason) : s.message;
    summary->full_report += s.FullReport();
    summary->method =
        (stage == Stage::mechanics && !mechanics_output_error_) || (stage == Stage::valves && valves_equation_error())
            ? "equation error"
        : stage == Stage::joint && level_ >= 0
            ? "output error, first 1/" + std::to_string(levels_[static_cast<std::size_t>(level_)].divisor) +
                  " of each log"
            : "output error";
    if (s.termination_type == ceres::FAILURE || !s.IsSolutionUsable() || !std::isfinite(s.final_cost)) {
      const bool at_start = s.iterations.size() <= 1;
      summary->termination_type = Termination::failed;
      summary->converged = false;
      *message = std::string(to_string(stage)) +
                 " stage: " + (at_start ? "the simulation diverged at the start values (" : "solver failure (") +
                 s.message + ")";
      return false;
    }
    return true;
  }

  // The stages the covariance is computed from: the joint stage when it ran (it fits every
  // parameter to every channel), else every stage that ran (each fits its own parameters).
  std::vector<Stage> covariance_stages() const {
    if (has_stage(options_.stages, Stage::joint)) return {Stage::joint};
    std::vector<Stage> out;
    for (Stage st : {Stage::mechanics, Stage::valves})
      if (has_stage(options_.stages, st) && active_slots(st)) out.push_back(st);
    return out;
  }

  bool covariance(FitOutput* out) {
    ceres::Problem problem;
    std::vector<double*> blocks;
    std::vector<BlockRows> layout;
    build(covariance_stages(), &problem, &blocks, &layout);
    ceres::Problem::EvaluateOptions eo;
    eo.parameter_blocks = blocks;
    eo.num_threads = options_.num_threads;
    double cost = 0.0;
    ceres::CRSMatrix jac;
    std::vector<double> residuals;
    if (!jacobian_from_cache(&residuals, &jac) && !problem.Evaluate(eo, &cost, &residuals, nullptr, &jac)) {
      out->message = "the simulation diverged at the estimate (Jacobian evaluation failed)";
      return false;
    }
    int state_cols = 0;
    for (std::size_t b = 1; b < blocks.size(); ++b) state_cols += problem.ParameterBlockTangentSize(blocks[b]);
    CovarianceSettings settings;
    settings.pooled_joint = has_stage(options_.stages, Stage::joint);
    settings.min_reciprocal_condition_number = options_.min_reciprocal_condition_number;
    settings.num_threads = options_.num_threads;
    settings.period_s = contexts_.empty() ? 1e-3 : contexts_.front()->log->period_s;
    return parameter_covariance(jac, residuals, layout, free_, state_cols, settings, out);
  }

  // The full joint problem's residuals and Jacobian (tangent columns: the free parameters, then
  // every segment's 4 states, in the order build() adds them) from the solver's last
  // evaluation, when it was at the current estimate; false otherwise (then Evaluate).
  bool jacobian_from_cache(std::vector<double>* residuals, ceres::CRSMatrix* jac) const {
    if (covariance_stages() != std::vector<Stage>{Stage::joint} || level_ >= 0) return false;
    const int nf = static_cast<int>(free_.size());
    std::size_t count = 0;
    for (const auto& segs : segments_) count += segs.size();
    if (caches_.size() != count) return false;
    std::size_t k = 0;
    for (const auto& segs : segments_)
      for (std::size_t j = 0; j < segs.size(); ++j, ++k) {
        const JacobianCache& c = *caches_[k];
        if (!c.valid || !std::equal(z_.begin(), z_.end(), c.at.begin()) ||
            !std::equal(segs[j].state, segs[j].state + 4, c.at.begin() + kZ) ||
            (segs[j].has_next && !std::equal(segs[j + 1].state, segs[j + 1].state + 4, c.at.begin() + kZ + 4)))
          return false;
      }
    residuals->clear();
    jac->num_cols = nf + 4 * static_cast<int>(count);
    jac->num_rows = 0;
    jac->rows.assign(1, 0);
    jac->cols.clear();
    jac->values.clear();
    k = 0;
    int state_index = 0;  // of the segment's own state among all segments
    for (const auto& segs : segments_)
      for (std::size_t j = 0; j < segs.size(); ++j, ++k, ++state_index) {
        const JacobianCache& c = *caches_[k];
        const int n = static_cast<int>(c.residuals.size());
        residuals->insert(residuals->end(), c.residuals.begin(), c.residuals.end());
        for (int row = 0; row < n; ++row) {
          for (int col = 0; col < nf; ++col) {
            jac->cols.push_back(col);
            jac->values.push_back(c.jac_z[static_cast<std::size_t>(row) * kZ + col]);
          }
          for (int i = 0; i < 4; ++i) {
            jac->cols.push_back(nf + 4 * state_index + i);
            jac->values.push_back(c.jac_own[static_cast<std::size_t>(row) * 4 + i]);
          }
          if (segs[j].has_next)
            for (int i = 0; i < 4; ++i) {
              jac->cols.push_back(nf + 4 * (state_index + 1) + i);
              jac->values.push_back(c.jac_next[static_cast<std::size_t>(row) * 4 + i]);
            }
          jac->rows.push_back(static_cast<int>(jac->cols.size()));
          ++jac->num_rows;
        }
      }
    return true;
  }

  // d^2 = g^T S^-1 g / s2 at the current point from the cached full joint Jacobian: the
  // Gauss-Newton step of the parameters (the segment states eliminated, S the marginal
  // information, g the marginal gradient) in units of the standard errors without the
  // correlation time (s2 = 2 C / m, as the stop rule): no parameter would move by more than d.
  bool gauss_newton_decrement(double* d2) const {
    std::vector<double> r;
    ceres::CRSMatrix jac;
    if (!jacobian_from_cache(&r, &jac)) return false;
    const int nf = static_cast<int>(free_.size());
    const int n = jac.num_cols, ns = n - nf;
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n, n);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
    double sum2 = 0.0;
    for (int row = 0; row < jac.num_rows; ++row) {
      sum2 += r[row] * r[row];
      for (int i = jac.rows[row]; i < jac.rows[row + 1]; ++i) {
        const double vi = jac.values[i];
        if (vi == 0.0) continue;
        g(jac.cols[i]) += vi * r[row];
        for (int j = jac.rows[row]; j < jac.rows[row + 1]; ++j) h(jac.cols[i], jac.cols[j]) += vi * jac.values[j];
      }
    }
    long long continuity = 0;
    for (const auto& segs : segments_)
      for (const Segment& seg : segs) continuity += seg.has_next ? 4 : 0;
    const double m = static_cast<double>(jac.num_rows - continuity);
    if (!(m > 0.0) || !(sum2 > 0.0)) return false;
    Eigen::MatrixXd s_zz = h.topLeftCorner(nf, nf);
    Eigen::VectorXd g_z = g.head(nf);
    if (ns > 0) {
      Eigen::MatrixXd hss = h.bottomRightCorner(ns, ns);
      hss.diagonal().array() += 1e-12 * std::max(1.0, hss.diagonal().maxCoeff());
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(hss);
      const Eigen::MatrixXd hsz = h.bottomLeftCorner(ns, nf);
      const Eigen::MatrixXd w = ldlt.solve(hsz);
      s_zz -= hsz.transpose() * w;
      g_z -= w.transpose() * g.tail(ns);
    }
    s_zz = 0.5 * (s_zz + s_zz.transpose());
    s_zz.diagonal().array() += 1e-12 * std::max(1.0, s_zz.diagonal().maxCoeff());
    const Eigen::VectorXd step = Eigen::LDLT<Eigen::MatrixXd>(s_zz).solve(g_z);
    const double s2 = sum2 / m;
    *d2 = g_z.dot(step) / s2;
    return std::isfinite(*d2);
  }

  std::vector<FreeParameter> free_;
  const IdentifyOptions& options_;
  std::chrono::steady_clock::time_point t0_;
  std::vector<double> z_;
  std::vector<std::unique_ptr<Context>> contexts_;
  std::vector<std::vector<Segment>> segments_;
  bool mechanics_output_error_ = false;  // the mechanics stage's second pass (no joint stage)
  // The joint stage's coarse passes, coarsest first (the first 1/divisor of each log's
  // segments), and the one being solved (-1: the full problem).
  struct Level {
    int divisor = 1;
    std::vector<std::vector<Segment>> segments;  // per log
  };
  std::vector<Level> levels_;
  int level_ = -1;
  // The full joint problem's last Jacobian per segment (build order), for the covariance.
  std::vector<std::unique_ptr<JacobianCache>> caches_;
  bool cache_jacobians_ = false;
};

}  // namespace

FitOutput fit(const std::vector<LogData>& logs, const std::vector<FreeParameter>& free,
              const IdentifyOptions& options) {
  Fitter fitter(logs, free, options);
  return fitter.run();
}

bool valves_free_run(const LogData& log, const plant::Params& params, std::vector<double>* p1,
                     std::vector<double>* p2) {
  Context c;
  c.log = &log;
  const double lag = params[ParamId::valve_lag_s];
  c.preroll = std::clamp(static_cast<int>(std::ceil(8.0 * lag / log.period_s)), 0, 400);
  c.motion_x = log.x_smooth;
  c.motion_v = log.v_smooth;
  Segment whole;
  whole.begin = 0;
  whole.end = static_cast<int>(log.rows());
  whole.has_next = false;
  const plant::Model<double> m(params);
  p1->assign(log.rows(), NAN);
  p2->assign(log.rows(), NAN);
  auto visit = [&](int k, double a, double b) {
    (*p1)[k] = a;
    (*p2)[k] = b;
  };
  double e1 = 0.0, e2 = 0.0;
  return simulate_valves(m, c, whole, log.p1[0], log.p2[0], visit, &e1, &e2);
}

}  // namespace pneuforce::identify::detail
