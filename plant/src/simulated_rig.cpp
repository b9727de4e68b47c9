#include "pneuforce/plant/simulated_rig.hpp"

#include <algorithm>
#include <cmath>

#include "pneuforce/core/error.hpp"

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
struct MismatchName {
  Mismatch mismatch;
  const char* name;
};
constexpr MismatchName kMismatchNames[] = {{Mismatch::none, "none"},
                                           {Mismatch::lugre, "lugre"},
                                           {Mismatch::heat_exchange, "heat-exchange"},
                                           {Mismatch::supply_sag, "supply-sag"},
                                           {Mismatch::sensor_offset, "sensor-offset"}};

// The mismatches that change the dynamics (sensor-offset only changes what is read).
bool has_extra_dynamics(Mismatch m) {
  return m == Mismatch::lugre || m == Mismatch::heat_exchange || m == Mismatch::supply_sag;
}
}  // namespace

const char* to_string(Mismatch mismatch) {
  for (const auto& entry : kMismatchNames)
    if (entry.mismatch == mismatch) return entry.name;
  return "none";
}

std::vector<std::string> mismatch_names() {
  std::vector<std::string> names;
  for (const auto& entry : kMismatchNames) names.emplace_back(entry.name);
  return names;
}

std::optional<Mismatch> parse_mismatch(std::string_view name) {
  for (const auto& entry : kMismatchNames)
    if (name == entry.name) return entry.mismatch;
  return std::nullopt;
}

Mismatch parse_mismatch_or_throw(std::string_view name, std::string_view what) {
  if (auto m = parse_mismatch(name)) return *m;
  std::string list;
  for (const auto& entry : kMismatchNames) list += (list.empty() ? "" : ", ") + std::string(entry.name);
  throw InputError(std::string(what) + ": unknown mismatch '" + std::string(name) + "' (expected one of " + list + ")");
}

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

Quantizer::Quantizer(const Channel& channel) {
  // As quantize() below.
  const double codes = channel.bits >= 1 && channel.bits <= 62 ? static_cast<double>(1LL << channel.bits)
                                                               : std::ldexp(1.0, channel.bits);
  lower_ = channel.lower;
  lsb_ = (channel.upper - channel.lower) / codes;
  top_code_ = codes - 1.0;
  // Dividing by a power of two and multiplying by its (exact, normal) reciprocal round the same
  // real number: the same result for every x.
  int exponent = 0;
  const double mantissa = std::frexp(lsb_, &exponent);
  inv_lsb_ = 1.0 / lsb_;
  exact_inverse_ = mantissa == 0.5 && std::isnormal(lsb_) && std::isnormal(inv_lsb_);
}

namespace {
// std::floor without the libm call (x86-64's baseline has no rounding instruction): exact for
// |x| < 2^52, where the truncation to an integer is exact; libm's beyond (and for NaN).
inline double floor_of(double x) {
  if (!(std::fabs(x) < 4503599627370496.0)) return std::floor(x);
  const double t = static_cast<double>(static_cast<long long>(x));
  if (t > x) return t - 1.0;
  return t == 0.0 ? std::copysign(0.0, x) : t;  // floor(-0.0) is -0.0
}
}  // namespace

double Quantizer::operator()(double value) const {
  const double scaled = exact_inverse_ ? (value - lower_) * inv_lsb_ : (value - lower_) / lsb_;
  const double code = std::clamp(floor_of(scaled + 0.5), 0.0, top_code_);
  return lower_ + code * lsb_;
}

double quantize(double value, const Channel& channel) {
  // A shift is cheaper than ldexp; ldexp keeps odd widths (< 1 or > 62 bits) defined.
  const double codes = channel.bits >= 1 && channel.bits <= 62 ? static_cast<double>(1LL << channel.bits)
                                                               : std::ldexp(1.0, channel.bits);
  const double lsb = (channel.upper - channel.lower) / codes;
  const double code = std::clamp(floor_of((value - channel.lower) / lsb + 0.5), 0.0, codes - 1.0);
  return channel.lower + code * lsb;
}

SimulatedRig::SimulatedRig(const Params& truth, const SimulatedRigOptions& options)
    : options_(options), model_(rig_truth(truth, options.ideal)), noise_(options.seed) {
  options_.sensors.position.upper = truth[ParamId::stroke_m];
  force_q_ = Quantizer(options_.sensors.force);
  pressure_q_ = Quantizer(options_.sensors.pressure);
  position_q_ = Quantizer(options_.sensors.position);
  command_q_ = Quantizer(options_.sensors.command);
  const Params& p = model_.p;
  const MismatchConstants& k = options_.mismatch_constants;
  sigma0_ = p[ParamId::static_n] / k.presliding_m;
  sigma1_ = 2.0 * k.bristle_damping_ratio * std::sqrt(sigma0_ * (p[ParamId::mass_kg] + p[ParamId::payload_kg]));
  // One valve's choked fill flow into ambient drops the line by sag_fraction of the gauge supply.
  const double full_fill =
      model_.flow(p[ParamId::supply_pa], p[ParamId::ambient_pa], std::max(p[ParamId::c_fill1], p[ParamId::c_fill2]));
  line_conductance_ = full_fill / (k.sag_fraction * (p[ParamId::supply_pa] - p[ParamId::ambient_pa]));
  reset_to_contact(0.0);
}

void SimulatedRig::reset_extra() {
  const Params& p = model_.p;
  const double rt = kGasConstant * p[ParamId::supply_temp_k];
  extra_.z = 0.0;
  extra_.m1 = data_.state.p1 * model_.volume1(data_.state.x) / rt;
  extra_.m2 = data_.state.p2 * model_.volume2(data_.state.x) / rt;
  extra_.line_pa = p[ParamId::supply_pa];
}

// The model's right-hand side with the mismatch's change; `de` gets the extra states' rates.
Derivative<double> SimulatedRig::extended_rates(const State<double>& s, const Extra& e, double xi_cmd1, double xi_cmd2,
                                                Extra* de) const {
  const Model<double>& m = model_;
  const Params& p = m.p;
  Derivative<double> d = m.rates(s, xi_cmd1, xi_cmd2);
  *de = Extra{};
  const MismatchConstants& k = options_.mismatch_constants;
  const double xi1 = m.has_lag ? s.xi1 : xi_cmd1, xi2 = m.has_lag ? s.xi2 : xi_cmd2;
  const double vol1 = m.volume1(s.x), vol2 = m.volume2(s.x);
  switch (options_.mismatch) {
    case Mismatch::lugre: {
      // LuGre (Canudas de Wit et al. 1995): dz/dt = v - sigma0 |v| z / g(v), F = sigma0 z +
      // sigma1 dz/dt + sigma2 v; steady state F = g(v) sgn(v) + sigma2 v, the model's map.
      const double fc = p[ParamId::coulomb_n], fs = p[ParamId::static_n];
      const double ratio = s.v / p[ParamId::stribeck_mps];
      const double g = std::max(fc + (fs - fc) * std::exp(-ratio * ratio), 1e-9);
      de->z = s.v - sigma0_ * std::abs(s.v) * e.z / g;
      const double lugre = sigma0_ * e.z + sigma1_ * de->z;  // sigma2 v is the model's viscous term
      d.d.v += (m.friction_force(s.v) - lugre) * m.inv_total_mass;
      break;
    }
    case Mismatch::heat_exchange: {
      // The energy balance of each chamber with the gas temperature T = pV/(mR): inflow at the
      // supply temperature, outflow at T, heat m cv (Tw - T)/tau from the walls at Tw = supply.
      const double n = p[ParamId::polytropic_n], gamma = k.adiabatic_index, tw = p[ParamId::supply_temp_k];
      const double vol[2] = {vol1, vol2}, mass[2] = {e.m1, e.m2};
      const double pres[2] = {s.p1, s.p2}, dvol[2] = {m.area1 * s.v, -m.area2 * s.v};
      double* dp[2] = {&d.d.p1, &d.d.p2};
      double* dm[2] = {&de->m1, &de->m2};
      for (int i = 0; i < 2; ++i) {
        const double mdot = (*dp[i] * vol[i] + n * pres[i] * dvol[i]) / m.gas_gain;  // the model's flow
        const double temp = pres[i] * vol[i] / (std::max(mass[i], 1e-12) * kGasConstant);
        const double enthalpy_temp = mdot > 0.0 ? tw : temp;
        *dp[i] = (gamma * kGasConstant * enthalpy_temp * mdot - gamma * pres[i] * dvol[i]) / vol[i] +
                 pres[i] * (tw - temp) / (temp * k.wall_time_constant_s);
        *dm[i] = mdot;
      }
      break;
    }
    case Mismatch::supply_sag: {
      // The valves fill from the line pressure instead of the supply; the line fills from the
      // supply through a linear resistance.
      const double ps = p[ParamId::supply_pa];
      double fills = 0.0;
      const double pres[2] = {s.p1, s.p2}, xi[2] = {xi1, xi2}, vol[2] = {vol1, vol2};
      const double c_fill[2] = {p[ParamId::c_fill1], p[ParamId::c_fill2]};
      double* dp[2] = {&d.d.p1, &d.d.p2};
      for (int i = 0; i < 2; ++i) {
        if (!(xi[i] > 0.0)) continue;
        const double nominal = m.flow(ps, pres[i], c_fill[i] * xi[i]);
        const double sagged = m.flow(e.line_pa, pres[i], c_fill[i] * xi[i]);
        *dp[i] += m.gas_gain * (sagged - nominal) / vol[i];
        fills += sagged;
      }
      const double source = line_conductance_ * (ps - e.line_pa);
      de->line_pa = kGasConstant * p[ParamId::supply_temp_k] / k.line_volume_m3 * (source - fills);
      d.supply_mass_flow = source;
      break;
    }
    case Mismatch::none:
    case Mismatch::sensor_offset:
      break;
  }
  return d;
}

// Classical RK4 over the period with fixed sub-steps (the spec's reference method) on the model
// state and the mismatch's states together.
void SimulatedRig::advance_extended(double xi1, double xi2) {
  const double period = options_.period_s;
  const int n = std::max(1, static_cast<int>(std::ceil(period / options_.mismatch_constants.substep_s - 1e-9)));
  const double h = period / n;
  auto add = [](const State<double>& s, const Extra& e, const Derivative<double>& d, const Extra& de, double w,
                State<double>* so, Extra* eo) {
    so->x = s.x + w * d.d.x;
    so->v = s.v + w * d.d.v;
    so->p1 = s.p1 + w * d.d.p1;
    so->p2 = s.p2 + w * d.d.p2;
    so->xi1 = s.xi1 + w * d.d.xi1;
    so->xi2 = s.xi2 + w * d.d.xi2;
    eo->z = e.z + w * de.z;
    eo->m1 = e.m1 + w * de.m1;
    eo->m2 = e.m2 + w * de.m2;
    eo->line_pa = e.line_pa + w * de.line_pa;
  };
  for (int i = 0; i < n; ++i) {
    const State<double> s = data_.state;
    const Extra e = extra_;
    Extra e1, e2, e3, e4, et;
    State<double> st;
    const Derivative<double> k1 = extended_rates(s, e, xi1, xi2, &e1);
    add(s, e, k1, e1, 0.5 * h, &st, &et);
    const Derivative<double> k2 = extended_rates(st, et, xi1, xi2, &e2);
    add(s, e, k2, e2, 0.5 * h, &st, &et);
    const Derivative<double> k3 = extended_rates(st, et, xi1, xi2, &e3);
    add(s, e, k3, e3, h, &st, &et);
    const Derivative<double> k4 = extended_rates(st, et, xi1, xi2, &e4);
    Derivative<double> sum;
    Extra esum;
    auto acc = [&](double a, double b, double c, double dd) { return (a + 2.0 * b + 2.0 * c + dd) / 6.0; };
    sum.d.x = acc(k1.d.x, k2.d.x, k3.d.x, k4.d.x);
    sum.d.v = acc(k1.d.v, k2.d.v, k3.d.v, k4.d.v);
    sum.d.p1 = acc(k1.d.p1, k2.d.p1, k3.d.p1, k4.d.p1);
    sum.d.p2 = acc(k1.d.p2, k2.d.p2, k3.d.p2, k4.d.p2);
    sum.d.xi1 = acc(k1.d.xi1, k2.d.xi1, k3.d.xi1, k4.d.xi1);
    sum.d.xi2 = acc(k1.d.xi2, k2.d.xi2, k3.d.xi2, k4.d.xi2);
    esum.z = acc(e1.z, e2.z, e3.z, e4.z);
    esum.m1 = acc(e1.m1, e2.m1, e3.m1, e4.m1);
    esum.m2 = acc(e1.m2, e2.m2, e3.m2, e4.m2);
    esum.line_pa = acc(e1.line_pa, e2.line_pa, e3.line_pa, e4.line_pa);
    add(s, e, sum, esum, h, &data_.state, &extra_);
    data_.air_used_kg += h * acc(k1.supply_mass_flow, k2.supply_mass_flow, k3.supply_mass_flow, k4.supply_mass_flow);
    data_.rhs_evaluations += 4;
    data_.steps += 1;
  }
}

void SimulatedRig::reset_to_contact(double f0_n) { reset_to_state(initial_state(model_, f0_n)); }

void SimulatedRig::reset_to_state(const State<double>& state) {
  reset(data_, state);
  reset_extra();
  time_s_ = 0.0;
  period_index_ = 0;
}

double SimulatedRig::true_contact_force() const { return model_.contact_force(data_.state.x, data_.state.v); }

double SimulatedRig::measure(double value, const Channel& channel, const Quantizer& quantizer) {
  if (options_.ideal) return value;
  return quantizer(value + channel.noise_sigma * noise_.normal());
}

RigSample SimulatedRig::read() {
  RigSample s;
  s.t = time_s_;
  const SensorSpec& spec = options_.sensors;
  double df = 0.0, dp1 = 0.0, dp2 = 0.0;
  if (options_.mismatch == Mismatch::sensor_offset) {
    const MismatchConstants& k = options_.mismatch_constants;
    df = k.force_offset_n + k.force_drift_nps * time_s_;
    dp1 = k.p1_offset_pa + k.p1_drift_paps * time_s_;
    dp2 = k.p2_offset_pa + k.p2_drift_paps * time_s_;
  }
  s.f = measure(true_contact_force() + df, spec.force, force_q_);
  s.p1 = measure(data_.state.p1 + dp1, spec.pressure, pressure_q_);
  s.p2 = measure(data_.state.p2 + dp2, spec.pressure, pressure_q_);
  s.x = measure(data_.state.x, spec.position, position_q_);
  return s;
}

void SimulatedRig::write_and_advance(double u1, double u2, double* u1_applied, double* u2_applied) {
  // A non-finite command is what a broken controller sends; the D/A outputs its safe zero.
  u1 = std::isfinite(u1) ? std::clamp(u1, -1.0, 1.0) : 0.0;
  u2 = std::isfinite(u2) ? std::clamp(u2, -1.0, 1.0) : 0.0;
  if (!options_.ideal) {
    u1 = command_q_(u1);
    u2 = command_q_(u2);
  }
  if (u1_applied) *u1_applied = u1;
  if (u2_applied) *u2_applied = u2;
  if (has_extra_dynamics(options_.mismatch))
    advance_extended(model_.deadband(u1), model_.deadband(u2));
  else
    step(model_, data_, u1, u2, options_.period_s, options_.integrator);
  ++period_index_;
  time_s_ = static_cast<double>(period_index_) * options_.period_s;
}

}  // namespace pneuforce::plant
