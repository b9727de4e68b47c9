#pragma once
// The nonlinear pneumatic plant of ../shared/spec/plant-model.md, templated on the scalar so
// that the same code runs with double (simulation, tuning) and ceres::Jet (identification).
// Model<T> is immutable once made (parameters and the constants derived from them); the state
// is a plain value; nothing here allocates.
#include <cmath>

#include "pneuforce/plant/params.hpp"

namespace pneuforce::plant {

inline constexpr double kGasConstant = 287.05;   // R, J/(kg K)
inline constexpr double kRho0 = 1.185;           // kg/m^3, ISO 6358 reference density
inline constexpr double kT0 = 293.15;            // K, ISO 6358 reference temperature
inline constexpr double kLaminarRatio = 0.999;   // pressure ratio where flow turns laminar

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

namespace detail {
template <class T> inline T max_of(const T& a, const T& b) { return a > b ? a : b; }
template <class T> inline T min_of(const T& a, const T& b) { return a < b ? a : b; }
}  // namespace detail

template <class T>
struct Model {
  ParameterSet<T> p;
  // Constants derived once from p.
  T area1, area2, inv_total_mass, flow_gain, gas_gain, psi_at_laminar;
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
    psi_at_laminar = sqrt(1.0 - z * z);
    has_lag = p[ParamId::valve_lag_s] > 0.0;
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
    Derivative<T> out;
    T xi1 = s.xi1, xi2 = s.xi2;
    if (has_lag) {
      const T inv_lag = 1.0 / p[ParamId::valve_lag_s];
      out.d.xi1 = (deadband(u1) - s.xi1) * inv_lag;
      out.d.xi2 = (deadband(u2) - s.xi2) * inv_lag;
    } else {
      xi1 = deadband(u1);
      xi2 = deadband(u2);
      out.d.xi1 = T(0.0);
      out.d.xi2 = T(0.0);
    }
    const T& pa = p[ParamId::ambient_pa];
    const T force = area1 * (s.p1 - pa) - area2 * (s.p2 - pa) - p[ParamId::viscous_nspm] * s.v -
                    friction_force(s.v) - contact_force(s.x, s.v) + end_stop_force(s.x, s.v);
    out.d.x = s.v;
    out.d.v = force * inv_total_mass;

    T fill1, fill2;
    const T mdot1 = chamber_mass_flow(s.p1, xi1, p[ParamId::c_fill1], p[ParamId::c_exh1], &fill1);
    const T mdot2 = chamber_mass_flow(s.p2, xi2, p[ParamId::c_fill2], p[ParamId::c_exh2], &fill2);
    const T& n = p[ParamId::polytropic_n];
    const T v1 = volume1(s.x), v2 = volume2(s.x);
    out.d.p1 = (gas_gain * mdot1 - n * s.p1 * area1 * s.v) / v1;
    out.d.p2 = (gas_gain * mdot2 + n * s.p2 * area2 * s.v) / v2;
    out.supply_mass_flow = fill1 + fill2;
    return out;
  }
};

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
