#pragma once
// Advances the plant over one control period with the commands held (zero-order hold).
// Data<T> is the preallocated workspace (Pinocchio's Model/Data split): the state, the air used,
// the step size carried from one period to the next and the integrator's counters. step()
// allocates nothing. Templated on the scalar: with ceres::Jet the step-size decisions are taken
// on the values (value_of), so that the derivative parts follow the same steps.
#include <cmath>
#include <string>
#include <type_traits>

#include "pneuforce/plant/model.hpp"

namespace pneuforce::plant {

enum class Method {
  ros4,  // the production method: adaptive 4th-order Rosenbrock (see docs/plant.md)
  rk4,   // classical RK4 with fixed sub-steps of max_step_s: the spec's reference at 10 us
};

struct IntegratorOptions {
  Method method = Method::ros4;
  // rk4: the fixed sub-step. ros4: the largest sub-step (a period is never crossed).
  double max_step_s = 1.0e-3;
  // ros4: local error tolerances per step (absolute), chosen so that the spec's bar (0.1 N and
  // 200 Pa RMS against the reference) holds with margin on the reference scenarios.
  double position_tol_m = 4.0e-10;
  double velocity_tol_mps = 1.0e-4;
  double pressure_tol_pa = 20.0;
  double spool_tol = 1.0e-3;
  // ros4: a step smaller than this is accepted whatever its error (keeps a period finite in
  // time even for a pathological parameter set).
  double min_step_s = 1.0e-8;

  bool IsValid(std::string* error) const;
};

// The reference of the spec's accuracy bar: RK4 at 10 microseconds.
inline IntegratorOptions reference_integrator() {
  IntegratorOptions o;
  o.method = Method::rk4;
  o.max_step_s = 1.0e-5;
  return o;
}

inline bool IntegratorOptions::IsValid(std::string* error) const {
  auto refuse = [&](const char* why) {
    if (error) *error = why;
    return false;
  };
  if (!(max_step_s > 0.0 && std::isfinite(max_step_s))) return refuse("max_step_s must be > 0");
  if (method == Method::ros4) {
    if (!(position_tol_m > 0.0 && velocity_tol_mps > 0.0 && pressure_tol_pa > 0.0 && spool_tol > 0.0))
      return refuse("the ros4 tolerances must be > 0");
    if (!(min_step_s > 0.0 && min_step_s < max_step_s)) return refuse("min_step_s must be in (0, max_step_s)");
  }
  return true;
}

template <class T>
struct Data {
  State<T> state;
  T air_used_kg{};           // supply mass drawn so far
  double next_step_s = 0.0;  // ros4: the step size to try first (0: start from max_step_s)
  long long rhs_evaluations = 0;
  long long steps = 0;  // accepted sub-steps
  long long rejected_steps = 0;
};

// The value part of a scalar (the scalar itself for double, .a for ceres::Jet).
template <class T>
inline double value_of(const T& x) {
  if constexpr (std::is_arithmetic_v<T>) {
    return static_cast<double>(x);
  } else {
    return x.a;
  }
}

namespace detail {
template <class T>
State<T> axpy(const State<T>& s, const State<T>& d, const T& h) {
  State<T> r;
  r.x = s.x + h * d.x;
  r.v = s.v + h * d.v;
  r.p1 = s.p1 + h * d.p1;
  r.p2 = s.p2 + h * d.p2;
  r.xi1 = s.xi1 + h * d.xi1;
  r.xi2 = s.xi2 + h * d.xi2;
  return r;
}

template <class T>
void rk4_step(const Model<T>& m, Data<T>& data, const T& xi1, const T& xi2, const T& h) {
  const State<T>& s = data.state;
  const Derivative<T> k1 = m.rates(s, xi1, xi2);
  const Derivative<T> k2 = m.rates(axpy(s, k1.d, T(0.5 * h)), xi1, xi2);
  const Derivative<T> k3 = m.rates(axpy(s, k2.d, T(0.5 * h)), xi1, xi2);
  const Derivative<T> k4 = m.rates(axpy(s, k3.d, h), xi1, xi2);
  const T w = h / 6.0;
  State<T> next;
  next.x = s.x + w * (k1.d.x + 2.0 * k2.d.x + 2.0 * k3.d.x + k4.d.x);
  next.v = s.v + w * (k1.d.v + 2.0 * k2.d.v + 2.0 * k3.d.v + k4.d.v);
  next.p1 = s.p1 + w * (k1.d.p1 + 2.0 * k2.d.p1 + 2.0 * k3.d.p1 + k4.d.p1);
  next.p2 = s.p2 + w * (k1.d.p2 + 2.0 * k2.d.p2 + 2.0 * k3.d.p2 + k4.d.p2);
  next.xi1 = s.xi1 + w * (k1.d.xi1 + 2.0 * k2.d.xi1 + 2.0 * k3.d.xi1 + k4.d.xi1);
  next.xi2 = s.xi2 + w * (k1.d.xi2 + 2.0 * k2.d.xi2 + 2.0 * k3.d.xi2 + k4.d.xi2);
  data.air_used_kg +=
      w * (k1.supply_mass_flow + 2.0 * k2.supply_mass_flow + 2.0 * k3.supply_mass_flow + k4.supply_mass_flow);
  data.state = next;
  data.rhs_evaluations += 4;
  data.steps += 1;
}

// The production method: a 4-stage Rosenbrock method of order 4 with an embedded order-3
// estimate, Kaps & Rentrop's GRK4T coefficients (Numer. Math. 33, 1979; Hairer & Wanner IV.7,
// "ROS4" method 2), in their form that avoids matrix-vector products:
//   (I/(gamma*h) - J) g_i = F(y + sum_j a_ij g_j) + sum_j c_ij g_j / h,   y+ = y + sum_i b_i g_i
// Stages 3 and 4 share one evaluation of F, so a step costs 3 right-hand sides, one Jacobian
// and 4 solves. It is A(89.3 deg)-stable (|R(-inf)| = 0.45): the stiff friction mode near v = 0
// (about -2e4 1/s at 0.6 kg) and the laminar valve mode are damped at any step size, and order
// 4 keeps the trajectory close enough to the reference that the PI closed loop, which amplifies
// differences through stick-slip, stays within the spec's bar. GRK4T was chosen over
// Shampine's A-stable set (same cost per step) because its smaller error constants needed
// fewer steps for the bar (figures in docs/plant.md).
struct Ros4Coefficients {
  double gamma, a21, a31, a32, c21, c31, c32, c41, c42, c43;
  double b[4], e[4];
};
inline constexpr Ros4Coefficients kGrk4t{0.231,
                                         2.0,
                                         4.52470820736,
                                         4.16352878860,
                                         -5.07167533877,
                                         6.02015272865,
                                         0.159750684673,
                                         -1.856343618677,
                                         -8.50538085819,
                                         -2.08407513602,
                                         {3.95750374663, 4.62489238836, 0.617477263873, 1.282612945268},
                                         {-2.30215540292, -3.07363448539, 0.873280801802, 1.282612945268}};

// The stage vector: the state and the supply mass (a quadrature: a zero row of J).
template <class T>
struct Stage {
  State<T> s;
  T air{};
};

template <class T>
Stage<T> combine(const Stage<T>& a, double ca, const Stage<T>& b, double cb) {
  Stage<T> r;
  r.s.x = ca * a.s.x + cb * b.s.x;
  r.s.v = ca * a.s.v + cb * b.s.v;
  r.s.p1 = ca * a.s.p1 + cb * b.s.p1;
  r.s.p2 = ca * a.s.p2 + cb * b.s.p2;
  r.s.xi1 = ca * a.s.xi1 + cb * b.s.xi1;
  r.s.xi2 = ca * a.s.xi2 + cb * b.s.xi2;
  r.air = ca * a.air + cb * b.air;
  return r;
}
template <class T>
Stage<T> plus(const Stage<T>& a, const Stage<T>& b) {
  return combine(a, 1.0, b, 1.0);
}
template <class T>
Stage<T> scaled(const Stage<T>& a, double c) {
  Stage<T> r;
  r.s.x = c * a.s.x;
  r.s.v = c * a.s.v;
  r.s.p1 = c * a.s.p1;
  r.s.p2 = c * a.s.p2;
  r.s.xi1 = c * a.s.xi1;
  r.s.xi2 = c * a.s.xi2;
  r.air = c * a.air;
  return r;
}
template <class T>
Stage<T> as_stage(const Derivative<T>& d) {
  return {d.d, d.supply_mass_flow};
}

// g = (I/(gamma*h) - J)^-1 r for the structure of StiffJacobian, as gamma*h*(I - g J)^-1 r:
// the spools first (diagonal), then x and the pressures expressed through k_v, and one scalar
// equation for k_v. That elimination is done once per step size on the coefficients, so that a
// solve is the linear map it amounts to: k_v from all six inputs at once, then x and the
// pressures from it (a dependency chain of 4 products and sums where the elimination in order
// had 13: the integrator's steps are one long chain, so its depth is their time). The same
// solution up to rounding (products distributed over the sums).
template <class T>
struct RosenbrockSystem {
  double g;
  T xi, x;                        // K_xi = xi r_xi; K_x = x r_x + g K_v
  T v, vx, vp1, vp2, vxi1, vxi2;  // K_v = v r_v + vx r_x + vp1 r_p1 + vp2 r_p2 + vxi1 r_xi1 + vxi2 r_xi2
  T p1, p1x, p1xi, q1;            // K_p1 = p1 r_p1 + p1x r_x + p1xi r_xi1 + q1 K_v
  T p2, p2x, p2xi, q2;

  RosenbrockSystem(const StiffJacobian<T>& jac, double g_s) : g(g_s) {
    const T d_xi = 1.0 / (1.0 - g * jac.xixi);
    const T a1 = 1.0 - g * jac.p1p1, a2 = 1.0 - g * jac.p2p2;
    const T a1a2 = a1 * a2;
    const T inv_a1a2 = 1.0 / a1a2;  // one division for both chambers
    const T d1 = a2 * inv_a1a2, d2 = a1 * inv_a1a2;
    // The chamber rows before the k_v term: p_i = d_i r_pi + e_ix r_x + e_ixi r_xii.
    const T e1x = d1 * g * jac.p1x, e2x = d2 * g * jac.p2x;
    const T e1xi = d1 * g * jac.p1xi * d_xi, e2xi = d2 * g * jac.p2xi * d_xi;
    const T g1 = g * (jac.p1v + g * jac.p1x), g2 = g * (jac.p2v + g * jac.p2x);
    const T c1 = d1 * g1, c2 = d2 * g2;
    // 1/(1 - g (g vx + vv + vp1 c1 + vp2 c2)) with c_i = g_i / a_i, multiplied out by a1 a2 so
    // that this division does not wait for the one above.
    const T inv_denominator =
        a1a2 / (a1a2 * (1.0 - g * (g * jac.vx + jac.vv)) - g * (jac.vp1 * g1 * a2 + jac.vp2 * g2 * a1));
    // k_v = inv_denominator (r_v + g (vx r_x + vp1 p_1 + vp2 p_2)), every coefficient times g.
    const T gd = g * inv_denominator;
    const T f1 = gd * g * jac.vp1, f2 = gd * g * jac.vp2;
    v = gd;
    vx = gd * g * jac.vx + f1 * e1x + f2 * e2x;
    vp1 = f1 * d1;
    vp2 = f2 * d2;
    vxi1 = f1 * e1xi;
    vxi2 = f2 * e2xi;
    xi = g * d_xi;
    x = T(g);
    p1 = g * d1;
    p1x = g * e1x;
    p1xi = g * e1xi;
    q1 = c1;
    p2 = g * d2;
    p2x = g * e2x;
    p2xi = g * e2xi;
    q2 = c2;
  }

  Stage<T> solve(const Stage<T>& r) const {
    Stage<T> k;
    k.s.v = ((v * r.s.v + vx * r.s.x) + (vp1 * r.s.p1 + vp2 * r.s.p2)) + (vxi1 * r.s.xi1 + vxi2 * r.s.xi2);
    k.s.x = x * r.s.x + g * k.s.v;
    k.s.p1 = (p1 * r.s.p1 + p1x * r.s.x) + (p1xi * r.s.xi1 + q1 * k.s.v);
    k.s.p2 = (p2 * r.s.p2 + p2x * r.s.x) + (p2xi * r.s.xi2 + q2 * k.s.v);
    k.s.xi1 = xi * r.s.xi1;
    k.s.xi2 = xi * r.s.xi2;
    k.air = g * r.air;
    return k;
  }
};

struct ErrorScale {
  double inv_x, inv_v, inv_p, inv_xi;
  explicit ErrorScale(const IntegratorOptions& o)
      : inv_x(1.0 / o.position_tol_m),
        inv_v(1.0 / o.velocity_tol_mps),
        inv_p(1.0 / o.pressure_tol_pa),
        inv_xi(1.0 / o.spool_tol) {}
  // Largest error over its tolerance; NaN counts as infinitely large.
  template <class T>
  double norm(const State<T>& e) const {
    double n = std::fabs(value_of(e.x)) * inv_x;
    const double terms[5] = {std::fabs(value_of(e.v)) * inv_v, std::fabs(value_of(e.p1)) * inv_p,
                             std::fabs(value_of(e.p2)) * inv_p, std::fabs(value_of(e.xi1)) * inv_xi,
                             std::fabs(value_of(e.xi2)) * inv_xi};
    for (double t : terms) n = t > n ? t : n;
    return n <= HUGE_VAL ? n : HUGE_VAL;  // NaN fails every comparison
  }
};

// One step of size h from y, given F(y) and J(y) (kept across a rejected try); returns the
// error norm and the proposed stage in *next.
template <class T>
double ros4_try(const Model<T>& m, const Stage<T>& y, const Stage<T>& f1, const StiffJacobian<T>& jac, const T& xi1,
                const T& xi2, double h, const ErrorScale& scale, Stage<T>* next) {
  constexpr const Ros4Coefficients& c = kGrk4t;
  const RosenbrockSystem<T> system(jac, c.gamma * h);
  const double inv_h = 1.0 / h;
  const Stage<T> g1 = system.solve(f1);
  const Stage<T> f2 = as_stage(m.rates(plus(y, scaled(g1, c.a21)).s, xi1, xi2));
  const Stage<T> g2 = system.solve(plus(f2, scaled(g1, c.c21 * inv_h)));
  // Each sum adds the newest stage last, so that what waits for it is one product and one sum
  // (the terms of the stages already known are summed meanwhile).
  const Stage<T> f3 = as_stage(m.rates(combine(plus(y, scaled(g1, c.a31)), 1.0, g2, c.a32).s, xi1, xi2));
  const Stage<T> g3 = system.solve(plus(f3, combine(g1, c.c31 * inv_h, g2, c.c32 * inv_h)));
  const Stage<T> g4 =
      system.solve(combine(plus(f3, combine(g1, c.c41 * inv_h, g2, c.c42 * inv_h)), 1.0, g3, c.c43 * inv_h));
  const Stage<T> known = plus(y, combine(g1, c.b[0], g2, c.b[1]));
  *next = combine(combine(known, 1.0, g3, c.b[2]), 1.0, g4, c.b[3]);
  const Stage<T> err = combine(combine(combine(g1, c.e[0], g2, c.e[1]), 1.0, g3, c.e[2]), 1.0, g4, c.e[3]);
  return scale.norm(err.s);
}

// std::fmin / std::fmax (a NaN argument gives the other one), inline: the libm calls were five
// per period.
inline double fmin_inline(double a, double b) { return (b < a || a != a) ? b : a; }
inline double fmax_inline(double a, double b) { return (b > a || a != a) ? b : a; }

// Adaptive steps over one period: the step size follows the embedded estimate (order 3, so
// err ~ h^4, h scales with err^(-1/4)) and is carried to the next period. (Gustafsson's PI
// control rejected fewer steps but took more in all: the plain rule is cheaper here.)
template <class T>
void ros4_period(const Model<T>& m, Data<T>& data, const T& xi1, const T& xi2, double period_s,
                 const IntegratorOptions& o) {
  const ErrorScale scale(o);
  const double h_max = fmin_inline(o.max_step_s, period_s);
  double h = data.next_step_s > 0.0 ? fmin_inline(data.next_step_s, h_max) : h_max;
  double t = 0.0;
  Stage<T> y{data.state, T(0.0)}, next, f1;
  StiffJacobian<T> jac;
  bool have_f1 = false;
  while (t < period_s) {
    const double remaining = period_s - t;
    // Stretch the step to the end of the period rather than leave a sliver behind.
    const double h_try = h >= 0.9 * remaining ? remaining : h;
    if (!have_f1) {
      f1 = as_stage(m.rates(y.s, xi1, xi2, jac));
      data.rhs_evaluations += 1;
      have_f1 = true;
    }
    const double e = ros4_try(m, y, f1, jac, xi1, xi2, h_try, scale, &next);
    data.rhs_evaluations += 2;
    const double factor = e > 0.0 ? fmin_inline(4.0, fmax_inline(0.2, 0.9 / std::sqrt(std::sqrt(e)))) : 4.0;
    if (e <= 1.0 || h_try <= o.min_step_s) {
      y = next;
      have_f1 = false;
      data.steps += 1;
      t = h_try >= remaining ? period_s : t + h_try;
      const double proposal = fmin_inline(h_max, h_try * factor);
      // A step the period end shortened says little about h unless its error was large.
      h = h_try < h && e <= 0.1 ? h : proposal;
    } else {
      data.rejected_steps += 1;
      h = fmax_inline(o.min_step_s, h_try * factor);
    }
  }
  data.state = y.s;
  data.air_used_kg += y.air;
  data.next_step_s = h;
}
}  // namespace detail

// Resets the workspace to a state.
template <class T>
void reset(Data<T>& data, const State<T>& state) {
  data.state = state;
  data.air_used_kg = T(0.0);
  data.next_step_s = 0.0;
  data.rhs_evaluations = 0;
  data.steps = 0;
  data.rejected_steps = 0;
}

// One control period of length period_s with commands u1, u2 held.
template <class T>
void step(const Model<T>& m, Data<T>& data, const T& u1, const T& u2, double period_s,
          const IntegratorOptions& options = {}) {
  const T xi1 = m.deadband(u1), xi2 = m.deadband(u2);
  if (options.method == Method::rk4) {
    const int substeps = static_cast<int>(std::ceil(period_s / options.max_step_s - 1e-9));
    const T h = T(period_s / substeps);
    for (int i = 0; i < substeps; ++i) detail::rk4_step(m, data, xi1, xi2, h);
  } else {
    detail::ros4_period(m, data, xi1, xi2, period_s, options);
  }
  if (!m.has_lag) {
    // Without a valve lag the spool follows the command at once; keep the state consistent so
    // that logs and a later switch to a lagged model start from the right place.
    data.state.xi1 = xi1;
    data.state.xi2 = xi2;
  }
}

}  // namespace pneuforce::plant
