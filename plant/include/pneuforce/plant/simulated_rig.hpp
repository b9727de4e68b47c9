#pragma once
// The simulated rig: the plant of plant-model.md with the rig's valve (deadband, lag) and its
// sensors and converters (seeded Gaussian noise, then 12-bit quantization). It is the "truth"
// that stands in for hardware. Deterministic for a given seed; `ideal` switches noise,
// quantization, deadband and lag off. Nothing here allocates after construction.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "pneuforce/plant/integrator.hpp"
#include "pneuforce/plant/params.hpp"

namespace pneuforce::plant {

// xoshiro256** with a Box-Muller normal: small, fast and identical on every platform (the
// standard library's distributions are not), so that a seed names one log everywhere.
class NormalSource {
 public:
  explicit NormalSource(std::uint64_t seed);
  double uniform();  // in (0, 1)
  double normal();   // standard normal
 private:
  std::uint64_t s_[4];
  double spare_ = 0.0;
  bool has_spare_ = false;
};

struct Channel {
  double lower, upper;  // converter range
  int bits;
  double noise_sigma;
};

struct SensorSpec {
  Channel force{-500.0, 500.0, 12, 0.5};
  Channel pressure{0.0, 1.0e6, 12, 300.0};
  Channel position{0.0, 0.1, 12, 5.0e-6};  // upper = stroke, set from the parameters
  Channel command{-1.0, 1.0, 12, 0.0};
};

// Maps a value to the nearest converter code and back; values beyond the range saturate.
double quantize(double value, const Channel& channel);

// quantize() for one channel with its code width worked out once (the rig's per-period calls
// divided twice and called libm's floor); the same results bit for bit.
class Quantizer {
 public:
  Quantizer() = default;
  explicit Quantizer(const Channel& channel);
  double operator()(double value) const;

 private:
  double lower_ = 0.0, lsb_ = 1.0, inv_lsb_ = 1.0, top_code_ = 0.0;
  bool exact_inverse_ = false;  // lsb_ a power of two: x * inv_lsb_ is x / lsb_ exactly
};

struct RigSample {
  double t = 0.0;
  double p1 = 0.0, p2 = 0.0, x = 0.0, f = 0.0;  // as measured
};

// Physics the model of plant-model.md does not have, for testing identification on a rig that is
// not the model (docs/identification.md, "Model mismatch"). Each one is one change:
//   lugre          LuGre friction with bristle dynamics instead of the static friction map: the
//                  same steady-state (Stribeck) curve, but pre-sliding displacement, frictional
//                  lag and hysteresis (sigma0 from a 20 um pre-sliding at static_n, sigma1
//                  critically damping the bristle-mass mode, sigma2 = viscous_nspm).
//   heat-exchange  the chamber gas exchanges heat with the walls (time constant 0.2 s): the
//                  energy balance with the adiabatic index 1.4 and per-chamber gas temperature;
//                  the effective polytropic index moves from 1 (slow) to 1.4 (fast).
//   supply-sag     the supply reaches the valves through a line (0.1 L, linear resistance) that
//                  drops 15 % of the supply gauge pressure at one valve's full fill flow.
//   sensor-offset  force and pressure sensors with an offset and a slow drift (3 N + 0.15 N/s;
//                  4 kPa + 0.2 kPa/s on p1, -3 kPa - 0.15 kPa/s on p2).
enum class Mismatch { none, lugre, heat_exchange, supply_sag, sensor_offset };
const char* to_string(Mismatch mismatch);
// The names to_string gives, none first.
std::vector<std::string> mismatch_names();
std::optional<Mismatch> parse_mismatch(std::string_view name);
// The same, throwing InputError "unknown mismatch 'x' (expected none, lugre, ...)" for `what`
// (e.g. "--mismatch").
Mismatch parse_mismatch_or_throw(std::string_view name, std::string_view what);

// The constants of the mismatch physics (above), exposed so that tests and docs use the same.
struct MismatchConstants {
  double presliding_m = 2.0e-5;                          // lugre: z at static_n (sigma0 = static_n / this)
  double bristle_damping_ratio = 1.0;                    // lugre: sigma1 = 2 ratio sqrt(sigma0 m)
  double wall_time_constant_s = 0.2;                     // heat-exchange
  double adiabatic_index = 1.4;                          // heat-exchange
  double line_volume_m3 = 1.0e-4;                        // supply-sag
  double sag_fraction = 0.15;                            // supply-sag: of (supply - ambient) at full fill flow
  double force_offset_n = 3.0, force_drift_nps = 0.15;   // sensor-offset
  double p1_offset_pa = 4.0e3, p1_drift_paps = 200.0;    // sensor-offset
  double p2_offset_pa = -3.0e3, p2_drift_paps = -150.0;  // sensor-offset
  double substep_s = 1.0e-5;                             // RK4 sub-step of the extended state (the reference's)
};

struct SimulatedRigOptions {
  bool ideal = false;
  Mismatch mismatch = Mismatch::none;
  MismatchConstants mismatch_constants{};
  std::uint64_t seed = 1;
  double period_s = 1.0e-3;
  IntegratorOptions integrator{};
  SensorSpec sensors{};
};

class SimulatedRig {
 public:
  // `truth` holds the simulated rig's own parameters (normally simulated_rig_params() with a
  // payload); ideal mode drops its deadband and lag.
  SimulatedRig(const Params& truth, const SimulatedRigOptions& options);

  // Puts the piston at rest in contact with force f0 (plant-model.md, "Initial state").
  void reset_to_contact(double f0_n);
  void reset_to_state(const State<double>& state);

  // Samples the sensors at the start of the current period.
  RigSample read();
  // Applies commands for one period (after the D/A) and advances the plant; returns the
  // commands as the D/A actually produced them.
  void write_and_advance(double u1, double u2, double* u1_applied, double* u2_applied);

  const Model<double>& model() const { return model_; }
  const State<double>& true_state() const { return data_.state; }
  // The integrator's workspace (its step counters show how hard a run was).
  const Data<double>& integrator_data() const { return data_; }
  double true_contact_force() const;
  double air_used_kg() const { return data_.air_used_kg; }
  double time_s() const { return time_s_; }
  const SimulatedRigOptions& options() const { return options_; }

 private:
  double measure(double value, const Channel& channel, const Quantizer& quantizer);
  // The mismatch's states beyond the model's: the bristle deflection, the chamber gas masses
  // and the supply line pressure.
  struct Extra {
    double z = 0.0, m1 = 0.0, m2 = 0.0, line_pa = 0.0;
  };
  void reset_extra();
  void advance_extended(double xi1, double xi2);
  Derivative<double> extended_rates(const State<double>& s, const Extra& e, double xi1, double xi2, Extra* de) const;
  SimulatedRigOptions options_;
  Extra extra_;
  double sigma0_ = 0.0, sigma1_ = 0.0, line_conductance_ = 0.0;
  Model<double> model_;
  Data<double> data_;
  Quantizer force_q_, pressure_q_, position_q_, command_q_;
  NormalSource noise_;
  double time_s_ = 0.0;
  long long period_index_ = 0;
};

}  // namespace pneuforce::plant
