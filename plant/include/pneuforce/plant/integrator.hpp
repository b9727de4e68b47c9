#pragma once
// Advances the plant over one control period with the commands held (zero-order hold).
// Data<T> is the preallocated workspace (Pinocchio's Model/Data split): the state, the air used
// and the integrator's counters. step() allocates nothing.
#include <cmath>
#include <string_view>

#include "pneuforce/plant/model.hpp"

namespace pneuforce::plant {

enum class Method {
  rk4,  // classical RK4 with fixed sub-steps of at most max_step_s
};

struct IntegratorOptions {
  Method method = Method::rk4;
  double max_step_s = 1.0e-4;  // RK4: meets the spec's accuracy bar at 100 us
};

// The reference of the spec's accuracy bar: RK4 at 10 microseconds.
inline IntegratorOptions reference_integrator() { return {Method::rk4, 1.0e-5}; }

template <class T>
struct Data {
  State<T> state;
  T air_used_kg{};       // supply mass drawn so far
  long long rhs_evaluations = 0;
};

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
void rk4_step(const Model<T>& m, Data<T>& data, const T& u1, const T& u2, const T& h) {
  const State<T>& s = data.state;
  const Derivative<T> k1 = m.derivative(s, u1, u2);
  const Derivative<T> k2 = m.derivative(axpy(s, k1.d, T(0.5 * h)), u1, u2);
  const Derivative<T> k3 = m.derivative(axpy(s, k2.d, T(0.5 * h)), u1, u2);
  const Derivative<T> k4 = m.derivative(axpy(s, k3.d, h), u1, u2);
  const T w = h / 6.0;
  State<T> next;
  next.x = s.x + w * (k1.d.x + 2.0 * k2.d.x + 2.0 * k3.d.x + k4.d.x);
  next.v = s.v + w * (k1.d.v + 2.0 * k2.d.v + 2.0 * k3.d.v + k4.d.v);
  next.p1 = s.p1 + w * (k1.d.p1 + 2.0 * k2.d.p1 + 2.0 * k3.d.p1 + k4.d.p1);
  next.p2 = s.p2 + w * (k1.d.p2 + 2.0 * k2.d.p2 + 2.0 * k3.d.p2 + k4.d.p2);
  next.xi1 = s.xi1 + w * (k1.d.xi1 + 2.0 * k2.d.xi1 + 2.0 * k3.d.xi1 + k4.d.xi1);
  next.xi2 = s.xi2 + w * (k1.d.xi2 + 2.0 * k2.d.xi2 + 2.0 * k3.d.xi2 + k4.d.xi2);
  data.air_used_kg += w * (k1.supply_mass_flow + 2.0 * k2.supply_mass_flow +
                           2.0 * k3.supply_mass_flow + k4.supply_mass_flow);
  data.state = next;
  data.rhs_evaluations += 4;
}
}  // namespace detail

// Resets the workspace to a state (spools are set to rest).
template <class T>
void reset(Data<T>& data, const State<T>& state) {
  data.state = state;
  data.air_used_kg = T(0.0);
  data.rhs_evaluations = 0;
}

// One control period of length period_s with commands u1, u2 held.
template <class T>
void step(const Model<T>& m, Data<T>& data, const T& u1, const T& u2, double period_s,
          const IntegratorOptions& options = {}) {
  const int substeps = static_cast<int>(std::ceil(period_s / options.max_step_s - 1e-9));
  const T h = T(period_s / substeps);
  for (int i = 0; i < substeps; ++i) detail::rk4_step(m, data, u1, u2, h);
  if (!m.has_lag) {
    // Without a valve lag the spool follows the command at once; keep the state consistent so
    // that logs and a later switch to a lagged model start from the right place.
    data.state.xi1 = m.deadband(u1);
    data.state.xi2 = m.deadband(u2);
  }
}

}  // namespace pneuforce::plant
