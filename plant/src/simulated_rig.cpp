#include "pneuforce/plant/simulated_rig.hpp"

#include <algorithm>
#include <cmath>

namespace pneuforce::plant {

namespace {
std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

Params rig_truth(const Params& truth, bool ideal) {
  Params p = truth;
  if (ideal) {
    p[ParamId::valve_deadband] = 0.0;
    p[ParamId::valve_lag_s] = 0.0;
  }
  return p;
}
}  // namespace

NormalSource::NormalSource(std::uint64_t seed) {
  std::uint64_t x = seed;
  for (auto& word : s_) word = splitmix64(x);
}

double NormalSource::uniform() {
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  // 53 random bits, shifted off zero so that log() below is finite.
  return (static_cast<double>(result >> 11) + 0.5) * (1.0 / 9007199254740992.0);
}

double NormalSource::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  // Marsaglia's polar method: the same normal pairs as Box-Muller without sin and cos (the
  // noise generator was a sixth of a simulated period's cost).
  double a, b, r2;
  do {
    a = 2.0 * uniform() - 1.0;
    b = 2.0 * uniform() - 1.0;
    r2 = a * a + b * b;
  } while (r2 >= 1.0 || r2 == 0.0);
  const double scale = std::sqrt(-2.0 * std::log(r2) / r2);
  spare_ = b * scale;
  has_spare_ = true;
  return a * scale;
}

double quantize(double value, const Channel& channel) {
  // A shift is cheaper than ldexp; ldexp keeps odd widths (< 1 or > 62 bits) defined.
  const double codes = channel.bits >= 1 && channel.bits <= 62 ? static_cast<double>(1LL << channel.bits)
                                                               : std::ldexp(1.0, channel.bits);
  const double lsb = (channel.upper - channel.lower) / codes;
  const double code = std::clamp(std::floor((value - channel.lower) / lsb + 0.5), 0.0, codes - 1.0);
  return channel.lower + code * lsb;
}

SimulatedRig::SimulatedRig(const Params& truth, const SimulatedRigOptions& options)
    : options_(options), model_(rig_truth(truth, options.ideal)), noise_(options.seed) {
  options_.sensors.position.upper = truth[ParamId::stroke_m];
  reset_to_contact(0.0);
}

void SimulatedRig::reset_to_contact(double f0_n) { reset_to_state(initial_state(model_, f0_n)); }

void SimulatedRig::reset_to_state(const State<double>& state) {
  reset(data_, state);
  time_s_ = 0.0;
  period_index_ = 0;
}

double SimulatedRig::true_contact_force() const { return model_.contact_force(data_.state.x, data_.state.v); }

double SimulatedRig::measure(double value, const Channel& channel) {
  if (options_.ideal) return value;
  return quantize(value + channel.noise_sigma * noise_.normal(), channel);
}

RigSample SimulatedRig::read() {
  RigSample s;
  s.t = time_s_;
  const SensorSpec& spec = options_.sensors;
  s.f = measure(true_contact_force(), spec.force);
  s.p1 = measure(data_.state.p1, spec.pressure);
  s.p2 = measure(data_.state.p2, spec.pressure);
  s.x = measure(data_.state.x, spec.position);
  return s;
}

void SimulatedRig::write_and_advance(double u1, double u2, double* u1_applied, double* u2_applied) {
  // A non-finite command is what a broken controller sends; the D/A outputs its safe zero.
  u1 = std::isfinite(u1) ? std::clamp(u1, -1.0, 1.0) : 0.0;
  u2 = std::isfinite(u2) ? std::clamp(u2, -1.0, 1.0) : 0.0;
  if (!options_.ideal) {
    u1 = quantize(u1, options_.sensors.command);
    u2 = quantize(u2, options_.sensors.command);
  }
  if (u1_applied) *u1_applied = u1;
  if (u2_applied) *u2_applied = u2;
  step(model_, data_, u1, u2, options_.period_s, options_.integrator);
  ++period_index_;
  time_s_ = static_cast<double>(period_index_) * options_.period_s;
}

}  // namespace pneuforce::plant
