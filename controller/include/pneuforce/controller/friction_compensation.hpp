#pragma once
// Friction compensation (docs/controller.md, the paper's future work): the identified friction model
// predicts the friction force at the piston velocity, and the command adds the valve opening
// that changes the pressure force by the predicted change of friction within one period,
// u_fc = gain*(Ff(v_k) - Ff(v_{k-1}))/(b*T). It adds the pressure-force step a motion reversal
// (or break-away from rest) needs before the contact force can follow, which a force-error
// feedback only supplies after the error has grown. Allocation-free, deterministic.
#include "pneuforce/controller/controller.hpp"
#include "pneuforce/controller/smfc.hpp"

namespace pneuforce::controller {

// Ff(v) = (Fc + (Fs - Fc)*exp(-(v/vs)^2))*tanh(v/v_smooth) + B*v.
double predicted_friction_n(const FrictionCompensationConfig& config, double velocity_mps);

class FrictionCompensator {
 public:
  FrictionCompensator() = default;
  FrictionCompensator(const FrictionCompensationConfig& config, double period_s);
  void reset(const Measurement& initial, const Reference& reference);
  // The command to add (times sigma_i) this period; 0 when disabled.
  double step(const Measurement& measurement, const Reference& reference);
  double velocity_mps() const { return velocity_; }

 private:
  double reference_velocity(const Reference& reference);

  FrictionCompensationConfig config_{};
  double period_s_ = 1.0e-3;
  double smoothing_ = 1.0;  // first-order filter of the position difference
  double velocity_ = 0.0, last_friction_ = 0.0;
  double last_x_ = 0.0, last_fr_ = 0.0;
};

}  // namespace pneuforce::controller
