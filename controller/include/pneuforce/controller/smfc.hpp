#pragma once
// Configuration of the sliding-mode controllers of docs/controller.md: the conventional
// fixed-gain SMC (eq. 9) and the sliding mode fuzzy controller (eqs. 7-12), as plain structs
// that the tuning stage builds from a parameter vector. These structs are a stable contract.
//
// Sign convention (docs/controller.md, "Signs"): c1, alpha and Lambda are non-negative
// magnitudes; beta is signed. With sigma_1 = +1, sigma_2 = -1 the law
//   u_i = sigma_i*(phi_i1*IdF + phi_i2*dF + Lambda_i*sw(s))
// drives s to zero when alpha >= 0 >= beta: then every term has the sign of s, so valve 1
// fills and valve 2 exhausts when s > 0 (force too low), which raises the force and lowers s.
// beta = -alpha (ratio -1, the paper's simplification and the default) makes
// phi*x = alpha*|x|*sgn(s); beta = +alpha (ratio +1) makes the term linear (PI-like).
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "pneuforce/controller/controller.hpp"
#include "pneuforce/controller/equivalent_control.hpp"

namespace pneuforce::controller {

// What a gain tuner schedules on (docs/controller.md, "Fuzzy gain tuning", "Tuner inputs").
enum class TunerInput {
  paper,           // the paper's input: |IdF| for c1 and alpha_i1, |dF| for alpha_i2, |s| for Lambda_i
  reference_rate,  // |dFr/dt|, N/s: how fast the reference moves, whatever the error
};
inline constexpr const char* kReferenceRateUnit = "N/s";             // a reference-rate tuner's input_scale
const char* tuner_input_name(TunerInput input);                      // "paper", "reference_rate"
std::optional<TunerInput> parse_tuner_input(std::string_view name);  // nullopt for any other name

// One single-input single-output Mamdani gain tuner (docs/controller.md, "Fuzzy gain tuning"):
// z = min(|input|/input_scale, 1); four triangular sets Zero/Small/Medium/Large on [0, 1] from
// the breakpoints (b1, b2) for z and for y; identity rules; centroid Y in [0, 1];
// gain = gain_min + Y*(gain_max - gain_min).
struct FuzzySystemConfig {
  double input_scale = 1.0;  // unit of the input (N for dF, N s for IdF, s's unit for s, N/s for dFr/dt)
  double in_b1 = 1.0 / 3.0, in_b2 = 2.0 / 3.0;
  double out_b1 = 1.0 / 3.0, out_b2 = 2.0 / 3.0;
  double gain_min = 0.0, gain_max = 1.0;  // unit of the gain
  TunerInput input = TunerInput::paper;   // last, so that positional initialisers read as before
  // 0 < b1 < b2 < 1, input_scale > 0, 0 <= gain_min <= gain_max, all finite. The message
  // names the key relative to this system ("in_b1: ...").
  bool IsValid(std::string* error) const;
  friend bool operator==(const FuzzySystemConfig&, const FuzzySystemConfig&) = default;
};

// How beta_i1 and beta_i2 follow alpha_i1 and alpha_i2.
enum class BetaMode {
  ratio,  // beta = ratio*alpha, ratio in [-1, 1] (-1: the paper's beta = -alpha)
  fixed,  // beta = value, a signed constant <= 0 (the reaching condition's sign)
};

struct BetaConfig {
  BetaMode mode = BetaMode::ratio;
  double ratio1 = -1.0, ratio2 = -1.0;  // for beta_i1, beta_i2 (mode ratio)
  double value1 = 0.0, value2 = 0.0;    // 1/(N s), 1/N (mode fixed)
  bool IsValid(std::string* error) const;
  friend bool operator==(const BetaConfig&, const BetaConfig&) = default;
};

// The tuners of one valve: alpha_i1 from |IdF|, alpha_i2 from |dF|, Lambda_i from |s|.
struct ValveTunerConfig {
  FuzzySystemConfig alpha1;  // 1/(N s)
  FuzzySystemConfig alpha2;  // 1/N
  FuzzySystemConfig lambda;  // dimensionless (u is normalized)
  BetaConfig beta;
  bool IsValid(std::string* error) const;
  friend bool operator==(const ValveTunerConfig&, const ValveTunerConfig&) = default;
};

// How eq. 9's switching terms behave near s = 0.
enum class SwitchingMode {
  // Every switching term smoothed over |s| < eps: phi*x = ((alpha + beta)/2)*x +
  // ((alpha - beta)/2)*|x|*sat(s/eps) and Lambda*sat(s/eps); continuous in s, equal to the
  // paper's law for |s| >= eps. eps = 0 is the paper's sgn. The default.
  boundary_layer,
  // The paper's form: phi = alpha if s*x > 0 else beta (a jump at s = 0 whatever eps is), and
  // Lambda*sat(s/eps) (sgn for eps = 0).
  sign,
};

// Where the friction compensation takes the piston velocity from.
enum class VelocitySource {
  reference,  // v = dFr/dt / stiffness (predictive: needs no measurement, no lag)
  position,   // filtered difference of the measured position
};

// Friction compensation (the paper's future work, docs/controller.md): the identified friction model
// Ff(v) = (Fc + (Fs - Fc)*exp(-(v/vs)^2))*tanh(v/v_smooth) + B*v predicts how the friction
// force changes from one period to the next; the command adds sigma_i*gain*dFf/(b*T), the
// valve opening that changes the pressure force by that amount in one period (b = force rate
// per unit command). Off by default.
struct FrictionCompensationConfig {
  bool enabled = false;
  double coulomb_n = 15.0;
  double static_n = 25.0;
  double stribeck_mps = 0.01;
  double smoothing_mps = 0.002;
  double viscous_nspm = 40.0;
  double stiffness_npm = 1.0e4;               // environment stiffness K (reference velocity)
  double force_rate_per_command_nps = 1.5e4;  // b, N/s of pressure force per unit command
  double gain = 1.0;                          // fraction of the predicted change compensated
  VelocitySource velocity_source = VelocitySource::reference;
  double velocity_filter_hz = 20.0;  // position source only
  bool IsValid(std::string* error) const;
  friend bool operator==(const FrictionCompensationConfig&, const FrictionCompensationConfig&) = default;
};

// The conventional sliding mode controller: eq. 9 with fixed gains, the same for both valves
// (sigma_i gives the signs).
// The defaults are the documented ones (docs/controller.md, "Defaults").
struct SmcConfig {
  double c1 = 20.0;        // 1/s
  double alpha1 = 0.04;    // 1/(N s)
  double alpha2 = 0.0005;  // 1/N
  BetaConfig beta;         // ratio: beta = ratio*alpha; fixed: beta = value
  double lambda = 0.1;     // relay gain (dimensionless)
  double eps = 50.0;       // boundary layer on s (unit of s, N); 0 = sgn
  SwitchingMode switching = SwitchingMode::boundary_layer;
  double filter_hz = 50.0;
  double period_s = 1.0e-3;
  FrictionCompensationConfig friction;
  EquivalentControlConfig equivalent;  // u = u_eq + u_smc (off by default)
  bool IsValid(std::string* error) const;
  friend bool operator==(const SmcConfig&, const SmcConfig&) = default;
};

// The hand-set default tuners of one valve (docs/controller.md, "Defaults"; the paper gives no
// gains): uniform partitions, gain ranges centred on the SMC's fixed gains.
inline constexpr ValveTunerConfig kHandSetDefaultValve{
    .alpha1 = {.input_scale = 5.0, .gain_min = 0.02, .gain_max = 0.06},
    .alpha2 = {.input_scale = 10.0, .gain_min = 0.0, .gain_max = 0.001},
    .lambda = {.input_scale = 150.0, .gain_min = 0.05, .gain_max = 0.15},
    .beta = {}};

// The boundary layer and the active damping scheduled on how fast the reference moves
// (docs/controller.md, "Rate schedule"; off by default). r is |dFr/dt| through a first-order
// filter of filter_s, so that over a sine's cycle it holds still; w = min(r/scale_nps, 1);
// eps = eps_at_rest + w*(eps_in_motion - eps_at_rest), and the damping likewise. When enabled
// they replace SmfcConfig::eps and equivalent.damping_per_s (the damping needs the equivalent
// control). Equal values at rest and in motion are the unscheduled controller exactly.
struct RateScheduleConfig {
  bool enabled = false;
  double scale_nps = 300.0;                                           // N/s: the filtered rate at which w reaches 1
  double filter_s = 1.0;                                              // s, (0, 10]
  double eps_at_rest = 50.0, eps_in_motion = 50.0;                    // unit of s, >= 0
  double damping_at_rest_per_s = 0.0, damping_in_motion_per_s = 0.0;  // 1/s, [0, 1000]
  bool IsValid(std::string* error) const;
  friend bool operator==(const RateScheduleConfig&, const RateScheduleConfig&) = default;
};

// The sliding mode fuzzy controller; its defaults are the hand-set default SMFC. When
// share_valve_tuners is true valve 2 uses valve[0]'s
// tuners (and the loaders copy valve[0] into valve[1] so that the struct reads consistently);
// otherwise valve[1] carries its own.
struct SmfcConfig {
  FuzzySystemConfig c1{.input_scale = 5.0, .gain_min = 15.0, .gain_max = 25.0};  // 1/s, from |IdF|
  ValveTunerConfig valve[2] = {kHandSetDefaultValve, kHandSetDefaultValve};
  bool share_valve_tuners = true;
  double eps = 50.0;  // boundary layer on s; 0 = sgn (the paper)
  SwitchingMode switching = SwitchingMode::boundary_layer;
  double filter_hz = 50.0;
  double period_s = 1.0e-3;
  FrictionCompensationConfig friction;
  EquivalentControlConfig equivalent;  // u = u_eq + u_fuzzy (off by default)
  RateScheduleConfig rate_schedule;    // eps and the damping on the reference's rate (off by default)
  bool IsValid(std::string* error) const;
  friend bool operator==(const SmfcConfig&, const SmfcConfig&) = default;
};

// The documented defaults, equal to SmcConfig{} and SmfcConfig{} (docs/controller.md): hand-set
// from the plant's force rate per unit command, then grid-checked on the six reference cases. The
// hand-set default SMFC has every partition uniform (b1 = 1/3, b2 = 2/3); tuning starts from it.
SmcConfig default_smc_config();
SmfcConfig default_smfc_config();

std::unique_ptr<Controller> make_smc(const SmcConfig& config);
std::unique_ptr<Controller> make_smfc(const SmfcConfig& config);

}  // namespace pneuforce::controller
