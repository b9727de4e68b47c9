#pragma once
// One interface for every force controller (PI, SMC, SMFC): reset to an initial measurement,
// then one step per control period from a measurement and the reference to the two valve
// commands plus the controller's internals. A controller knows nothing about the hardware or
// the plant model. step() allocates nothing and is deterministic.
#include <memory>
#include <string>

namespace pneuforce::controller {

// The control periods a configuration may give. The plant's pressure dynamics take
// milliseconds, so a period beyond a second controls nothing; at the far ends the discrete
// integrals and differences overflow to inf and the command turns NaN (finding F5 of
// docs/reliability.md), so such periods are refused rather than run.
inline constexpr double kMinPeriodS = 1.0e-6;
inline constexpr double kMaxPeriodS = 1.0;
inline bool is_valid_period_s(double period_s) {
  return period_s >= kMinPeriodS && period_s <= kMaxPeriodS;  // false for NaN
}
inline constexpr const char* kPeriodExpectation = "must be a number of seconds in [1e-06, 1]";

struct Measurement {
  double t = 0.0;   // s
  double f = 0.0;   // measured contact force, N
  double p1 = 0.0, p2 = 0.0;  // chamber pressures, Pa abs (friction compensation uses them)
  double x = 0.0;   // piston position, m
};

struct Reference {
  double f = 0.0;        // Fr, N
  double df = 0.0;       // dFr/dt, N/s (when known)
  double ddf = 0.0;      // d2Fr/dt2, N/s^2 (when known)
  double dddf = 0.0;     // d3Fr/dt3, N/s^3 (when known)
  bool has_derivatives = false;
};

struct Command {
  double u1 = 0.0, u2 = 0.0;  // normalized valve commands in [-1, 1]
};

// What a controller computed this period, for logs and plots (unused fields stay 0).
struct Internals {
  double f_filt = 0.0;  // filtered force, N
  double df = 0.0;      // force error Fr - F, N
  double idf = 0.0;     // integral of the force error, N s
  double s = 0.0;       // sliding variable
  double c1 = 0.0;      // sliding-surface slope
  double alpha1[2] = {0.0, 0.0};  // alpha_i1 per valve
  double alpha2[2] = {0.0, 0.0};  // alpha_i2 per valve
  double lambda[2] = {0.0, 0.0};  // relay gain per valve
  double u_eq[2] = {0.0, 0.0};    // equivalent-control command per valve (0 when off)
};

class Controller {
 public:
  virtual ~Controller() = default;
  // Starts a run: the filter takes the measured force, the integrals start at zero.
  virtual void reset(const Measurement& initial, const Reference& reference) = 0;
  virtual Command step(const Measurement& measurement, const Reference& reference) = 0;
  virtual const Internals& internals() const = 0;
  // "pi", "smc", "smfc".
  virtual std::string kind() const = 0;
  virtual double period_s() const = 0;
  virtual std::unique_ptr<Controller> clone() const = 0;
};

}  // namespace pneuforce::controller
