#pragma once
// The sliding-mode controllers of docs/controller.md: the conventional SMC (eq. 9, fixed gains) and the
// SMFC (eq. 9 with c1, alpha_i1, alpha_i2 and Lambda_i from fuzzy tuners, eqs. 10-12). Both use
// the shared force filter and integral (ForceSignals) and the same law, below.
#include <algorithm>
#include <cmath>

#include "pneuforce/controller/controller.hpp"
#include "pneuforce/controller/equivalent_control.hpp"
#include "pneuforce/controller/force_filter.hpp"
#include "pneuforce/controller/friction_compensation.hpp"
#include "pneuforce/controller/fuzzy_tuner.hpp"
#include "pneuforce/controller/smfc.hpp"

namespace pneuforce::controller {

// The gains of one valve in one period (magnitudes; beta signed, see smfc.hpp).
struct ValveGains {
  double alpha1 = 0.0, alpha2 = 0.0, beta1 = 0.0, beta2 = 0.0, lambda = 0.0;
};

// sw(s) = sgn(s) for eps = 0, else sat(s/eps).
inline double relay(double s, double eps) {
  if (eps > 0.0) return std::clamp(s / eps, -1.0, 1.0);
  return static_cast<double>((s > 0.0) - (s < 0.0));
}

// One switching term phi*x of eq. 9 (phi = alpha if s*x > 0 else beta). In the boundary layer
// mode with eps > 0 it is ((alpha + beta)/2)*x + ((alpha - beta)/2)*|x|*sat(s/eps): continuous in
// s, and equal to the paper's term for |s| >= eps. `sw` is relay(s, eps).
inline double switching_term(double alpha, double beta, double x, double s, double sw, double eps, SwitchingMode mode) {
  if (mode == SwitchingMode::boundary_layer && eps > 0.0)
    return 0.5 * (alpha + beta) * x + 0.5 * (alpha - beta) * std::fabs(x) * sw;
  return (s * x > 0.0 ? alpha : beta) * x;
}
inline double switching_term(double alpha, double beta, double x, double s, double eps, SwitchingMode mode) {
  return switching_term(alpha, beta, x, s, relay(s, eps), eps, mode);
}

// phi_i1*IdF + phi_i2*dF + Lambda_i*sw(s), before sigma_i and the clamp, with sw = relay(s, eps)
// given (the same for both valves: one division per period instead of six).
inline double sliding_law_with_relay(const ValveGains& g, double idf, double df, double s, double sw, double eps,
                                     SwitchingMode mode) {
  return switching_term(g.alpha1, g.beta1, idf, s, sw, eps, mode) +
         switching_term(g.alpha2, g.beta2, df, s, sw, eps, mode) + g.lambda * sw;
}
inline double sliding_law(const ValveGains& g, double idf, double df, double s, double eps,
                          SwitchingMode mode = SwitchingMode::boundary_layer) {
  return sliding_law_with_relay(g, idf, df, s, relay(s, eps), eps, mode);
}

inline void apply_beta(const BetaConfig& beta, ValveGains& g) {
  if (beta.mode == BetaMode::ratio) {
    g.beta1 = beta.ratio1 * g.alpha1;
    g.beta2 = beta.ratio2 * g.alpha2;
  } else {
    g.beta1 = beta.value1;
    g.beta2 = beta.value2;
  }
}

class SmcController final : public Controller {
 public:
  explicit SmcController(const SmcConfig& config);  // InputError when invalid
  void reset(const Measurement& initial, const Reference& reference) override;
  Command step(const Measurement& measurement, const Reference& reference) override;
  const Internals& internals() const override { return internals_; }
  std::string kind() const override { return "smc"; }
  double period_s() const override { return config_.period_s; }
  std::unique_ptr<Controller> clone() const override;
  const SmcConfig& config() const { return config_; }

 private:
  SmcConfig config_;
  ValveGains gains_;
  ForceSignals signals_;
  FrictionCompensator friction_;
  EquivalentControl equivalent_;
  Internals internals_;
};

class SmfcController final : public Controller {
 public:
  explicit SmfcController(const SmfcConfig& config);  // InputError when invalid
  void reset(const Measurement& initial, const Reference& reference) override;
  Command step(const Measurement& measurement, const Reference& reference) override;
  const Internals& internals() const override { return internals_; }
  std::string kind() const override { return "smfc"; }
  double period_s() const override { return config_.period_s; }
  std::unique_ptr<Controller> clone() const override;
  const SmfcConfig& config() const { return config_; }

  // The tuners: c1, then per valve alpha1, alpha2, lambda (valve 2 = valve 1 when shared).
  const FuzzyGainTuner& c1_tuner() const { return c1_; }
  const FuzzyGainTuner& alpha1_tuner(int valve) const { return valves_[tuner_index(valve)].alpha1; }
  const FuzzyGainTuner& alpha2_tuner(int valve) const { return valves_[tuner_index(valve)].alpha2; }
  const FuzzyGainTuner& lambda_tuner(int valve) const { return valves_[tuner_index(valve)].lambda; }

 private:
  struct ValveTuners {
    FuzzyGainTuner alpha1, alpha2, lambda;
    BetaConfig beta;
  };
  int tuner_index(int valve) const { return config_.share_valve_tuners ? 0 : valve; }
  ValveGains tuned_gains(int valve, double idf, double df, double s, double rate) const;
  // |dFr/dt| for the tuners on the reference's rate: the reference's own rate when it has
  // derivatives, else its difference over the period.
  double reference_rate(const Reference& reference);
  // The rate schedule's eps for this period; sets the equivalent control's damping too.
  double scheduled_eps(double rate);

  SmfcConfig config_;
  double last_reference_f_ = 0.0;
  double rate_alpha_ = 1.0, filtered_rate_nps_ = 0.0, inv_schedule_scale_ = 0.0;  // the rate schedule
  FuzzyGainTuner c1_;
  ValveTuners valves_[2];
  ForceSignals signals_;
  FrictionCompensator friction_;
  EquivalentControl equivalent_;
  Internals internals_;
};

}  // namespace pneuforce::controller
