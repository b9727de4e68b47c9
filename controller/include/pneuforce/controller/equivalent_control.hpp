#pragma once
// Equivalent control from the identified plant (docs/controller.md, "Equivalent control"), the
// model-based term of Richer and Hurmuzlu (2000, part II) for this plant: each period, from the
// reference previewed over the valve lag and the force filter's lag, the piston motion the force
// needs, the pressure force and its rate, the two chamber pressure rates, the mass flows and,
// through the inverse of the ISO 6358 flow law and of the valve deadband, the two commands.
// Every controller kind adds it to its feedback law (combine()): u_i = u_eq,i + u_feedback,i, then
// clamped, or with the deadband inverse on the total command u_i = dbi(xi_i + u_feedback,i) (the
// active damping's opening joins after the inverse in both modes).
//
// The equations inverted are exactly those of plant::Model (plant/model.hpp): force balance,
// chamber pressures, valve flow and deadband. The model is the embedded plant the controller was
// built for, payload included; a payload (or any parameter) that differs on the rig is a plant
// mismatch that the feedback handles. step() allocates nothing.
#include <optional>
#include <string>
#include <string_view>

#include "pneuforce/controller/controller.hpp"
#include "pneuforce/plant/model.hpp"
#include "pneuforce/plant/params.hpp"

namespace pneuforce::controller {

// What the valve deadband's inverse is applied to. `equivalent` (the default): the feedforward
// spool opening alone, so that a feedback command smaller than the deadband does not reach the
// valve where the feedforward asks for no flow (a hold, a reversal). `total`: the feedforward
// opening plus the feedback, so that every feedback correction opens the valve ("Deadband" in
// docs/controller.md).
enum class DeadbandInverse { equivalent, total };
const char* to_string(DeadbandInverse d);
std::optional<DeadbandInverse> parse_deadband_inverse(std::string_view name);

struct EquivalentControlConfig {
  bool enabled = false;
  plant::Params plant = plant::simulated_rig_params();  // the plant it was built for (identified)
  double gain = 1.0;                                    // share of the feedforward mass flows applied, [0, 1.5]
  double preview_s = 0.0;       // extra preview beyond the valve lag and the force filter's lag, [0, 0.05]
  double friction_share = 1.0;  // share of the identified friction compensated, [0, 1.5]
  double deadband_share = 1.0;  // share of the identified valve deadband inverted, [0, 1.5]
  // Active damping of the payload on the contact spring, 1/s, [0, 1000]; 0 is off: the pressure
  // force rate asked for gains damping_per_s * (net force needed - net force measured), the net
  // force on the piston being Fp - F (pressures and contact force, no differentiation). That is
  // acceleration feedback, so the pressure force gets a term -damping_per_s*(M + payload)*v
  // ("Active damping" in docs/controller.md).
  double damping_per_s = 0.0;
  double damping_washout_hz = 8.0;  // the damping ignores the net force error below this, (0, 100] Hz
  DeadbandInverse deadband_inverse = DeadbandInverse::equivalent;
  // Refuses an invalid plant (key "plant.<name>"), a zero conductance ("plant.c_fill1", ...:
  // the flow law has no inverse), shares and preview outside their ranges; checked even when
  // disabled, so that a file that is switched on later is already known to be sound.
  bool IsValid(std::string* error) const;
  friend bool operator==(const EquivalentControlConfig& a, const EquivalentControlConfig& b) {
    return a.enabled == b.enabled && a.plant.values == b.plant.values && a.gain == b.gain &&
           a.preview_s == b.preview_s && a.friction_share == b.friction_share && a.deadband_share == b.deadband_share &&
           a.damping_per_s == b.damping_per_s && a.damping_washout_hz == b.damping_washout_hz &&
           a.deadband_inverse == b.deadband_inverse;
  }
};

// Whether a controller built for `built_for` may run on a plant with parameters `rig`: the
// geometry (bore_m, rod_m, stroke_m; datasheet values, never identified) must agree to 1e-6
// relative, else the inverse is of another cylinder. False with "plant.<name>: ..." naming the
// first that differs. For the caller that knows the rig's parameters (simulate --params, deploy).
bool same_geometry(const plant::Params& built_for, const plant::Params& rig, std::string* error);

inline constexpr double kMaxEquivalentGain = 1.5;
inline constexpr double kMaxPreviewS = 0.05;
inline constexpr double kMaxShare = 1.5;
inline constexpr double kMaxDampingPerS = 1000.0;
inline constexpr double kMaxDampingWashoutHz = 100.0;

// The reference and its derivatives Taylor-expanded `horizon_s` ahead (third order in f).
struct PreviewedReference {
  double f = 0.0, df = 0.0, ddf = 0.0, dddf = 0.0;
};
PreviewedReference preview_reference(double f, double df, double ddf, double dddf, double horizon_s);

// The inverse of plant::Model::chamber_mass_flow over xi in [-1, 1]: the spool opening that
// makes `mass_flow_kgps` flow into a chamber at `pressure_pa` (absolute). A positive flow fills
// from supply (subsonic, choked or laminar branch of the flow law at r = p/ps), a negative one
// exhausts to ambient (r = pa/p); the result is clamped to [-1, 1]. A flow the valve cannot
// give in that direction (filling at or above supply, exhausting at or below ambient) returns
// the opening that does least harm: 1 when the flow is merely out of reach (p == ps), else 0.
// Needs c_fill, c_exh > 0 (EquivalentControlConfig::IsValid refuses zero conductances).
double spool_for_mass_flow(const plant::Model<double>& model, double mass_flow_kgps, double pressure_pa, double c_fill,
                           double c_exh);

// The inverse of the valve deadband for spool opening xi: 0 for xi = 0, else
// sign(xi)*(d + (1 - d)*|xi|), clamped to [-1, 1]; plant::Model::deadband undoes it when d is
// the plant's deadband.
double deadband_inverse(double xi, double deadband);

// What the equivalent control computed in the last period (for logs and tests).
struct EquivalentControlTerms {
  double horizon_s = 0.0;
  PreviewedReference reference;                                         // at the horizon
  double velocity_mps = 0.0, acceleration_mps2 = 0.0, jerk_mps3 = 0.0;  // desired piston motion
  double pressure_force_n = 0.0;                                        // A1 (p1 - pa) - A2 (p2 - pa) needed
  double pressure_force_rate_nps = 0.0;                                 // its rate
  double net_force_error_n = 0.0;         // (Fp - F) needed minus measured, what the active damping acts on
  double damping_rate_nps = 0.0;          // the pressure force rate the active damping adds (0 when off)
  double dp1_paps = 0.0, dp2_paps = 0.0;  // chamber pressure rates
  double mdot1_kgps = 0.0, mdot2_kgps = 0.0;
  double xi1 = 0.0, xi2 = 0.0;                  // spool openings (after the gain)
  double damping_xi1 = 0.0, damping_xi2 = 0.0;  // the share of xi1, xi2 the active damping adds
  double u1 = 0.0, u2 = 0.0;                    // commands (deadband inverted)
};

class EquivalentControl {
 public:
  EquivalentControl() = default;  // disabled: step() returns zero commands
  // filter_hz: the controller's force filter (its lag is part of the preview). Throws
  // InputError (the message names the key) when the configuration is invalid.
  EquivalentControl(const EquivalentControlConfig& config, double filter_hz, double period_s);

  void reset(const Measurement& initial, const Reference& reference);
  // The two feedforward commands for this period ({0, 0} when disabled). Allocates nothing.
  Command step(const Measurement& measurement, const Reference& reference);

  // The valve commands from this period's feedforward `eq` (step()'s result) and the feedback
  // commands fb1, fb2, each clamped to [-1, 1]: eq + fb, or with DeadbandInverse::total the
  // deadband inverse of the feedforward spool opening plus the feedback, with the active
  // damping's opening added after the inverse in both modes. Disabled: fb alone.
  Command combine(const Command& eq, double fb1, double fb2) const;

  // From the next step on, the active damping's gain (1/s, [0, 1000]) in place of the
  // configuration's damping_per_s: a controller that schedules it sets it every period.
  void set_damping_per_s(double damping_per_s) {
    damping_per_s_ = damping_per_s;
    damping_scheduled_ = true;
  }

  bool enabled() const { return config_.enabled; }
  double horizon_s() const { return horizon_s_; }
  const EquivalentControlConfig& config() const { return config_; }
  const plant::Model<double>& model() const { return model_; }
  const EquivalentControlTerms& terms() const { return terms_; }

 private:
  double damping_rate(double f_measured, double p1, double p2);
  void add_damping(double f_measured, double v1, double v2, double p1, double p2);

  EquivalentControlConfig config_{};
  plant::Model<double> model_{plant::simulated_rig_params()};
  double horizon_s_ = 0.0, period_s_ = 1.0e-3, deadband_ = 0.0;
  double inv_stiffness_ = 1.0e-4, mass_kg_ = 0.6, half_inv_area1_ = 0.0, half_inv_area2_ = 0.0, flow_scale_ = 0.0;
  double washout_alpha_ = 0.0, net_error_low_ = 0.0;  // the damping's washout (low-passed error)
  double damping_per_s_ = 0.0;                        // the damping's gain now (the configuration's unless scheduled)
  bool damping_scheduled_ = false;  // set_damping_per_s was called: the washout runs whatever the gain
  double last_f_ = 0.0;             // references without derivatives
  double last_p1_ = 0.0, last_p2_ = 0.0, last_x_ = 0.0, last_fm_ = 0.0;  // held when a sample is not finite
  EquivalentControlTerms terms_{};
};

}  // namespace pneuforce::controller
