#pragma once
// The nonlinear pneumatic plant of docs/plant.md, templated on the scalar so
// that the same code runs with double (simulation, tuning) and ceres::Jet (identification).
// Model<T> is immutable once made (parameters and the constants derived from them); the state
// is a plain value; nothing here allocates.
#include <cmath>

#include "pneuforce/plant/params.hpp"

namespace pneuforce::plant {

inline constexpr double kGasConstant = 287.05;  // R, J/(kg K)
inline constexpr double kRho0 = 1.185;          // kg/m^3, ISO 6358 reference density
inline constexpr double kT0 = 293.15;           // K, ISO 6358 reference temperature
inline constexpr double kLaminarRatio = 0.999;  // pressure ratio where flow turns laminar

template <class T>
struct State {
  T x{}, v{}, p1{}, p2{};
  T xi1{}, xi2{};  // valve spool states (used when valve_lag_s > 0; else = deadband(u))
};

// Time derivative of the state plus the supply mass flow (for air use).
template <class T>
struct Derivative {
  State<T> d;
  T supply_mass_flow{};  // kg/s drawn from supply by both valves
};

// Partial derivatives of the right-hand side that a linearly implicit (Rosenbrock-W) method
// needs: the mechanical row, the two pressure rows and the spool lag (dx/dt = v is exact and
// the spool rows depend on the spool alone), so these entries are the whole Jacobian, exact
// (a Rosenbrock method of order 4 needs the exact one).
template <class T>
struct StiffJacobian {
  T vx{}, vv{}, vp1{}, vp2{};      // d(dv/dt) / d(x, v, p1, p2)
  T p1x{}, p1v{}, p1p1{}, p1xi{};  // d(dp1/dt) / d(x, v, p1, xi1)
  T p2x{}, p2v{}, p2p2{}, p2xi{};  // d(dp2/dt) / d(x, v, p2, xi2)
  T xixi{};                        // d(dxi/dt) / dxi = -1/valve_lag_s (0 without a lag)
};

namespace detail {
template <class T>
inline T max_of(const T& a, const T& b) {
  return a > b ? a : b;
}
template <class T>
inline T min_of(const T& a, const T& b) {
  return a < b ? a : b;
}
}  // namespace detail

template <class T>
struct Model {
  ParameterSet<T> p;
  // Constants derived once from p.
  T area1, area2, inv_total_mass, flow_gain, gas_gain, psi_at_laminar;
  // Reciprocals the right-hand side would otherwise divide by at every evaluation.
  T inv_stribeck, inv_smoothing, inv_lag, inv_subsonic_span, laminar_slope, inv_supply;
  bool has_lag = false;

  explicit Model(const ParameterSet<T>& params) : p(params) {
    using std::sqrt;
    constexpr double kPi = 3.14159265358979323846;
    const T& bore = p[ParamId::bore_m];
    const T& rod = p[ParamId::rod_m];
    area1 = kPi * bore * bore / 4.0;
    area2 = kPi * (bore * bore - rod * rod) / 4.0;
    inv_total_mass = 1.0 / (p[ParamId::mass_kg] + p[ParamId::payload_kg]);
    flow_gain = kRho0 * sqrt(kT0 / p[ParamId::supply_temp_k]);
    gas_gain = p[ParamId::polytropic_n] * kGasConstant * p[ParamId::supply_temp_k];
    const T b = p[ParamId::critical_ratio];
    const T z = (kLaminarRatio - b) / (1.0 - b);
    // b at or above 0.999 (allowed by is_valid, outside the identification bounds) has no
    // subsonic branch: psi stays 1 up to b.
    psi_at_laminar = b < kLaminarRatio ? T(sqrt(1.0 - z * z)) : T(1.0);
    has_lag = p[ParamId::valve_lag_s] > 0.0;
    inv_stribeck = 1.0 / p[ParamId::stribeck_mps];
    inv_smoothing = 1.0 / p[ParamId::friction_smoothing_mps];
    inv_lag = has_lag ? T(1.0 / p[ParamId::valve_lag_s]) : T(0.0);
    inv_subsonic_span = 1.0 / (1.0 - b);
    laminar_slope = psi_at_laminar * (-1.0 / (1.0 - kLaminarRatio));
    inv_supply = 1.0 / p[ParamId::supply_pa];
  }

  // ISO 6358 flow function psi(r) of the spec, continuous at b and at 0.999.
  T psi(const T& r) const {
    using std::sqrt;
    const T& b = p[ParamId::critical_ratio];
    if (r <= b) return T(1.0);
    if (r <= kLaminarRatio) {
      const T z = (r - b) / (1.0 - b);
      return sqrt(1.0 - z * z);
    }
    return psi_at_laminar * (1.0 - r) / (1.0 - kLaminarRatio);
  }

  // Mass flow from pu to pd through sonic conductance c (negative when pd > pu).
  T flow(const T& pu, const T& pd, const T& c) const {
    if (!(c > 0.0)) return T(0.0);
    const bool forward = pu >= pd;
    const T& hi = forward ? pu : pd;
    const T& lo = forward ? pd : pu;
    const T q = c * flow_gain * hi * psi(lo / hi);
    return forward ? q : -q;
  }

  T deadband(const T& u) const {
    using std::abs;
    const T& d = p[ParamId::valve_deadband];
    const T clamped = detail::min_of(detail::max_of(u, T(-1.0)), T(1.0));
    const T mag = abs(clamped);
    if (mag <= d) return T(0.0);
    const T out = (mag - d) / (1.0 - d);
    return clamped > 0.0 ? out : -out;
  }

  // Contact force on the environment (what the force sensor reads), paper eq. 6.
  T contact_force(const T& x, const T& v) const {
    const T& xe = p[ParamId::contact_m];
    if (!(x > xe)) return T(0.0);
    return detail::max_of(p[ParamId::stiffness_npm] * (x - xe) + p[ParamId::env_damping_nspm] * v, T(0.0));
  }

  T friction_force(const T& v) const {
    using std::exp;
    using std::tanh;
    const T& fc = p[ParamId::coulomb_n];
    const T& fs = p[ParamId::static_n];
    const T ratio = v / p[ParamId::stribeck_mps];
    return (fc + (fs - fc) * exp(-(ratio * ratio))) * tanh(v / p[ParamId::friction_smoothing_mps]);
  }

  T end_stop_force(const T& x, const T& v) const {
    const T& ks = p[ParamId::stop_stiffness_npm];
    const T& cs = p[ParamId::stop_damping_nspm];
    if (x < 0.0) return -ks * x - cs * v;
    const T& stroke = p[ParamId::stroke_m];
    if (x > stroke) return -ks * (x - stroke) - cs * v;
    return T(0.0);
  }

  // Chamber volumes; kept above a tenth of the dead volume so that a piston pushed into an end
  // stop cannot make a volume vanish (the stop keeps penetration to micrometres in practice).
  T volume1(const T& x) const {
    const T& v0 = p[ParamId::dead_volume1_m3];
    return detail::max_of(v0 + area1 * x, 0.1 * v0);
  }
  T volume2(const T& x) const {
    const T& v0 = p[ParamId::dead_volume2_m3];
    return detail::max_of(v0 + area2 * (p[ParamId::stroke_m] - x), 0.1 * v0);
  }

  // Net mass flow into chamber i through its valve at spool position xi; `fill` gets the part
  // drawn from supply.
  T chamber_mass_flow(const T& pressure, const T& xi, const T& c_fill, const T& c_exh, T* fill) const {
    const T& ps = p[ParamId::supply_pa];
    const T& pa = p[ParamId::ambient_pa];
    if (xi > 0.0) {
      *fill = flow(ps, pressure, c_fill * xi);
      return *fill;
    }
    *fill = T(0.0);
    if (xi < 0.0) return -flow(pressure, pa, c_exh * (-xi));
    return T(0.0);
  }

  // The right-hand side for commands u1, u2 (already held for the period).
  Derivative<T> derivative(const State<T>& s, const T& u1, const T& u2) const {
    return rates(s, deadband(u1), deadband(u2), nullptr);
  }

  // The right-hand side for spool targets xi_cmd = deadband(u), which are constant over a period
  // (so that an integrator computes them once per period, not once per stage). With `jacobian`
  // it also returns the partial derivatives a linearly implicit method needs.
  Derivative<T> rates(const State<T>& s, const T& xi_cmd1, const T& xi_cmd2, StiffJacobian<T>* jacobian) const {
    return jacobian ? rates_impl<true>(s, xi_cmd1, xi_cmd2, jacobian) : rates_impl<false>(s, xi_cmd1, xi_cmd2, nullptr);
  }
  // The same without the Jacobian, and with it: the integrator's stages call these, so that the
  // slopes (a division and a dozen products per valve) are not computed where nobody reads them.
  Derivative<T> rates(const State<T>& s, const T& xi_cmd1, const T& xi_cmd2) const {
    return rates_impl<false>(s, xi_cmd1, xi_cmd2, nullptr);
  }
  Derivative<T> rates(const State<T>& s, const T& xi_cmd1, const T& xi_cmd2, StiffJacobian<T>& jacobian) const {
    return rates_impl<true>(s, xi_cmd1, xi_cmd2, &jacobian);
  }

  // psi(r) and, with Slope, dpsi/dr (slope is not touched without). The value is the same
  // either way (psi() above computes it in another order: rounding apart, the same function).
  template <bool Slope = true>
  T psi_with_slope(const T& r, T* slope) const {
    using std::sqrt;
    const T& b = p[ParamId::critical_ratio];
    if (r <= b) {
      if constexpr (Slope) *slope = T(0.0);
      return T(1.0);
    }
    if (r <= kLaminarRatio) {
      const T z = (r - b) * inv_subsonic_span;
      T root = sqrt(1.0 - z * z);
      if constexpr (Slope) *slope = -z * inv_subsonic_span / root;
      return root;
    }
    if constexpr (Slope) *slope = laminar_slope;
    return laminar_slope * (r - 1.0);
  }

  // Flow per unit sonic conductance from pu to pd (the spec's q with C = 1) and its partial
  // derivatives by the upstream and the downstream pressure. inv_pu / inv_pd: 1/pu, 1/pd when
  // the caller knows them (supply), else computed here.
  template <bool Slope = true>
  T unit_flow(const T& pu, const T& pd, T* d_pu, T* d_pd) const {
    T slope;
    if (pu >= pd) {
      const T r = pd / pu;
      const T f = psi_with_slope<Slope>(r, &slope);
      if constexpr (Slope) {
        *d_pu = flow_gain * (f - r * slope);
        *d_pd = flow_gain * slope;
      }
      return flow_gain * pu * f;
    }
    const T r = pu / pd;
    const T f = psi_with_slope<Slope>(r, &slope);
    if constexpr (Slope) {
      *d_pu = -flow_gain * slope;
      *d_pd = -flow_gain * (f - r * slope);
    }
    return -flow_gain * pd * f;
  }

  // The same from supply into a chamber at pd (the common case: no division when pd < ps).
  template <bool Slope = true>
  T fill_flow(const T& pd, T* d_pd) const {
    const T& ps = p[ParamId::supply_pa];
    if (pd <= ps) {
      T slope;
      const T f = psi_with_slope<Slope>(pd * inv_supply, &slope);
      if constexpr (Slope) *d_pd = flow_gain * slope;
      return flow_gain * ps * f;
    }
    T d_pu;
    return unit_flow<Slope>(ps, pd, &d_pu, d_pd);
  }

  // Net mass flow into a chamber at `pressure` through its valve at spool xi, with its slopes
  // by the pressure and by the spool (with Slope; without, d_p and d_xi are not touched);
  // `fill` gets the part drawn from supply.
  template <bool Slope = true>
  T valve_flow(const T& pressure, const T& xi, const T& c_fill, const T& c_exh, T* fill, T* d_p, T* d_xi) const {
    T d_up, d_down;
    if (xi > 0.0) {
      const T unit = fill_flow<Slope>(pressure, &d_down);
      const T per_xi = c_fill * unit;
      if constexpr (Slope) {
        *d_xi = per_xi;
        *d_p = c_fill * xi * d_down;
      }
      *fill = per_xi * xi;
      return *fill;
    }
    *fill = T(0.0);
    if (xi < 0.0) {
      const T unit = unit_flow<Slope>(pressure, p[ParamId::ambient_pa], &d_up, &d_down);
      const T per_xi = c_exh * unit;
      if constexpr (Slope) {
        *d_xi = per_xi;
        *d_p = c_exh * xi * d_up;
      }
      return per_xi * xi;
    }
    // Closed: the slope by the spool is that of opening either way; take the fill side when
    // the chamber is below supply (the direction a positive command would move it).
    if constexpr (Slope) {
      *d_xi = c_fill * fill_flow(pressure, &d_down);
      *d_p = T(0.0);
    }
    return T(0.0);
  }

 private:
  template <bool WithJacobian>
  Derivative<T> rates_impl(const State<T>& s, const T& xi_cmd1, const T& xi_cmd2, StiffJacobian<T>* jacobian) const;
};

template <class T>
template <bool WithJacobian>
Derivative<T> Model<T>::rates_impl(const State<T>& s, const T& xi_cmd1, const T& xi_cmd2, StiffJacobian<T>* jac) const {
  using std::exp;
  Derivative<T> out;
  T xi1 = xi_cmd1, xi2 = xi_cmd2;
  if (has_lag) {
    xi1 = s.xi1;
    xi2 = s.xi2;
    out.d.xi1 = (xi_cmd1 - s.xi1) * inv_lag;
    out.d.xi2 = (xi_cmd2 - s.xi2) * inv_lag;
  }
  // Mechanics: the same terms as contact_force(), friction_force() and end_stop_force(), with
  // their slopes computed from the same exp and tanh.
  const T& pa = p[ParamId::ambient_pa];
  const T& fc = p[ParamId::coulomb_n];
  const T ratio = s.v * inv_stribeck;
  // exp(-ratio^2) is below 1e-16 beyond |ratio| = 6.1: skip it in fast motion (the value and a
  // Jet's derivative part are both zero to rounding there).
  const T stribeck = ratio * ratio < 37.0 ? T((p[ParamId::static_n] - fc) * exp(-(ratio * ratio))) : T(0.0);
  // tanh through one exp (libm's tanh costs about two); |argument| > 40 is +-1 to the last bit,
  // which also keeps exp from overflowing (a Jet's derivative part would turn NaN).
  const T twice = 2.0 * s.v * inv_smoothing;
  const T th = twice > 40.0 ? T(1.0) : twice < -40.0 ? T(-1.0) : T(1.0 - 2.0 / (exp(twice) + 1.0));
  const T friction = (fc + stribeck) * th;
  T k_x(0.0), c_v = p[ParamId::viscous_nspm];  // restoring stiffness and damping
  T external(0.0);                             // -Fe + Fstop
  const T& xe = p[ParamId::contact_m];
  if (s.x > xe) {
    const T fe = p[ParamId::stiffness_npm] * (s.x - xe) + p[ParamId::env_damping_nspm] * s.v;
    if (fe > 0.0) {
      external -= fe;
      k_x += p[ParamId::stiffness_npm];
      c_v += p[ParamId::env_damping_nspm];
    }
  }
  const T& stroke = p[ParamId::stroke_m];
  if (s.x < 0.0 || s.x > stroke) {
    const T& ks = p[ParamId::stop_stiffness_npm];
    const T& cs = p[ParamId::stop_damping_nspm];
    external += (s.x < 0.0 ? -ks * s.x : -ks * (s.x - stroke)) - cs * s.v;
    k_x += ks;
    c_v += cs;
  }
  // Friction (through exp) is the last term known: added last.
  const T force = (area1 * (s.p1 - pa) - area2 * (s.p2 - pa) - p[ParamId::viscous_nspm] * s.v + external) - friction;
  out.d.x = s.v;
  out.d.v = force * inv_total_mass;

  T fill1, fill2, dm1_dp, dm2_dp, dm1_dxi, dm2_dxi;
  const T mdot1 =
      valve_flow<WithJacobian>(s.p1, xi1, p[ParamId::c_fill1], p[ParamId::c_exh1], &fill1, &dm1_dp, &dm1_dxi);
  const T mdot2 =
      valve_flow<WithJacobian>(s.p2, xi2, p[ParamId::c_fill2], p[ParamId::c_exh2], &fill2, &dm2_dp, &dm2_dxi);
  const T& n = p[ParamId::polytropic_n];
  // One division for both volumes.
  const T vol1 = volume1(s.x), vol2 = volume2(s.x);
  const T inv_v1v2 = 1.0 / (vol1 * vol2);
  const T inv_v1 = vol2 * inv_v1v2, inv_v2 = vol1 * inv_v1v2;
  // The mass flows (through a square root) are the last terms known: one product and one sum
  // after them.
  out.d.p1 = (gas_gain * inv_v1) * mdot1 - (n * s.p1 * area1 * s.v) * inv_v1;
  out.d.p2 = (gas_gain * inv_v2) * mdot2 + (n * s.p2 * area2 * s.v) * inv_v2;
  out.supply_mass_flow = fill1 + fill2;
  if constexpr (WithJacobian) {
    const T friction_slope =
        (fc + stribeck) * (1.0 - th * th) * inv_smoothing - 2.0 * stribeck * ratio * inv_stribeck * th;
    jac->vx = -k_x * inv_total_mass;
    jac->vv = -(c_v + friction_slope) * inv_total_mass;
    jac->vp1 = area1 * inv_total_mass;
    jac->vp2 = -area2 * inv_total_mass;
    // The volumes stop shrinking at their floor (volume1/volume2): no slope by x there.
    const T& v01 = p[ParamId::dead_volume1_m3];
    const T& v02 = p[ParamId::dead_volume2_m3];
    const bool v1_floor = !(v01 + area1 * s.x > 0.1 * v01);
    const bool v2_floor = !(v02 + area2 * (p[ParamId::stroke_m] - s.x) > 0.1 * v02);
    jac->p1x = v1_floor ? T(0.0) : T(-out.d.p1 * area1 * inv_v1);
    jac->p1v = -n * s.p1 * area1 * inv_v1;
    jac->p1p1 = (gas_gain * dm1_dp - n * area1 * s.v) * inv_v1;
    jac->p1xi = has_lag ? T(gas_gain * dm1_dxi * inv_v1) : T(0.0);
    jac->p2x = v2_floor ? T(0.0) : T(out.d.p2 * area2 * inv_v2);
    jac->p2v = n * s.p2 * area2 * inv_v2;
    jac->p2p2 = (gas_gain * dm2_dp + n * area2 * s.v) * inv_v2;
    jac->p2xi = has_lag ? T(gas_gain * dm2_dxi * inv_v2) : T(0.0);
    jac->xixi = -inv_lag;
  }
  return out;
}

// The spec's initial state: at rest in contact with force f0 (x0 = xe + f0/K), p2 = 3e5 Pa and
// p1 from the static balance; spools at 0.
template <class T>
State<T> initial_state(const Model<T>& m, const T& f0, const T& p2 = T(3.0e5)) {
  State<T> s;
  s.x = m.p[ParamId::contact_m] + f0 / m.p[ParamId::stiffness_npm];
  s.v = T(0.0);
  s.p2 = p2;
  const T& pa = m.p[ParamId::ambient_pa];
  s.p1 = pa + (m.contact_force(s.x, s.v) + m.area2 * (p2 - pa)) / m.area1;
  return s;
}

}  // namespace pneuforce::plant
