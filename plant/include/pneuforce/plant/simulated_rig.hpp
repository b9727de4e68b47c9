#pragma once
// The simulated rig: the plant of plant-model.md with the rig's valve (deadband, lag) and its
// sensors and converters (seeded Gaussian noise, then 12-bit quantization). It is the "truth"
// that stands in for hardware. Deterministic for a given seed; `ideal` switches noise,
// quantization, deadband and lag off. Nothing here allocates after construction.
#include <cstdint>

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

struct RigSample {
  double t = 0.0;
  double p1 = 0.0, p2 = 0.0, x = 0.0, f = 0.0;  // as measured
};

struct SimulatedRigOptions {
  bool ideal = false;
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
  double measure(double value, const Channel& channel);
  SimulatedRigOptions options_;
  Model<double> model_;
  Data<double> data_;
  NormalSource noise_;
  double time_s_ = 0.0;
  long long period_index_ = 0;
};

}  // namespace pneuforce::plant
