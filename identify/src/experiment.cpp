// The identification experiments on the simulated rig.
#include "pneuforce/identify/experiment.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <memory>

#include "pneuforce/controller/pi.hpp"
#include "pneuforce/core/error.hpp"
#include "pneuforce/plant/simulated_rig.hpp"
#include "pneuforce/sim/episode.hpp"

namespace pneuforce::identify {

namespace {
using plant::ParamId;
constexpr double kPi = 3.14159265358979323846;
constexpr double kPeriodS = 1e-3;

// What the loop does besides the PI: a command excitation (differential: u1 up, u2 down;
// common: both up) and, for free motion, a position reference.
struct Excitation {
  bool position_mode = false;
  std::vector<double> differential, common, x_ref;
};

// The PI baseline (or, out of contact, a position loop) plus a designed command excitation.
// Everything is precomputed per period, so step() allocates nothing.
class ExcitedLoop final : public controller::Controller {
 public:
  ExcitedLoop(Excitation e, const plant::Params& nominal) : e_(std::move(e)), pi_(controller::PiConfig{}) {
    constexpr double kPiOver4 = kPi / 4.0;
    area1_ = kPiOver4 * nominal[ParamId::bore_m] * nominal[ParamId::bore_m];
    area2_ = kPiOver4 *
             (nominal[ParamId::bore_m] * nominal[ParamId::bore_m] - nominal[ParamId::rod_m] * nominal[ParamId::rod_m]);
    pa_ = nominal[ParamId::ambient_pa];
  }
  void reset(const controller::Measurement& m, const controller::Reference& r) override {
    pi_.reset(m, r);
    x_start_ = m.x;
    x_prev_ = m.x;
    v_est_ = 0.0;
  }
  controller::Command step(const controller::Measurement& m, const controller::Reference& r) override {
    const std::size_t k = std::min(static_cast<std::size_t>(std::llround(m.t / kPeriodS)), e_.differential.size() - 1);
    double u;
    if (e_.position_mode) {
      // Position PD producing a pneumatic-force demand, then a proportional force loop on the
      // measured chamber pressures (a pure position P loop on a valve is unstable: the chambers
      // integrate the command).
      constexpr double kPosGain = 5000.0, kVelGain = 60.0, kForceGain = 0.004, kVelFilter = 0.1;
      v_est_ += kVelFilter * ((m.x - x_prev_) / kPeriodS - v_est_);
      x_prev_ = m.x;
      const double ramp = std::min(1.0, m.t / 0.5);  // leave the start (the contact point) gently
      const double x_ref = x_start_ + ramp * (e_.x_ref[k] - x_start_);
      const double demand = kPosGain * (x_ref - m.x) - kVelGain * v_est_;
      const double pneumatic = area1_ * (m.p1 - pa_) - area2_ * (m.p2 - pa_);
      u = kForceGain * (demand - pneumatic);
      internals_ = controller::Internals{};
    } else {
      u = pi_.step(m, r).u1;
      internals_ = pi_.internals();
    }
    const double d = e_.differential[k], c = e_.common[k];
    return controller::Command{std::clamp(u + d + c, -1.0, 1.0), std::clamp(-u - d + c, -1.0, 1.0)};
  }
  const controller::Internals& internals() const override { return internals_; }
  std::string kind() const override { return e_.position_mode ? "position+excitation" : "pi+excitation"; }
  double period_s() const override { return kPeriodS; }
  std::unique_ptr<controller::Controller> clone() const override { return std::make_unique<ExcitedLoop>(*this); }

 private:
  Excitation e_;
  controller::PiController pi_;
  controller::Internals internals_;
  double area1_ = 0, area2_ = 0, pa_ = 0, x_start_ = 0, x_prev_ = 0, v_est_ = 0;
};

// A logarithmic sweep from f0 to f1 Hz over the duration.
double chirp(double t, double duration, double f0, double f1) {
  const double k = std::log(f1 / f0) / duration;
  return std::sin(2.0 * kPi * f0 * (std::exp(k * t) - 1.0) / k);
}

// Schroeder phases keep the multisine's crest factor low.
double multisine(double t, const std::vector<double>& freqs) {
  double s = 0.0;
  const double n = static_cast<double>(freqs.size());
  for (std::size_t i = 0; i < freqs.size(); ++i) {
    const double phase = -kPi * static_cast<double>(i) * static_cast<double>(i + 1) / n;
    s += std::sin(2.0 * kPi * freqs[i] * t + phase);
  }
  return s / std::sqrt(n / 2.0);  // unit RMS-ish amplitude
}

struct Design {
  sim::Scenario scenario;
  Excitation excitation;
};

Design make_design(const ExperimentOptions& o) {
  const std::size_t n = static_cast<std::size_t>(std::llround(o.duration_s / kPeriodS)) + 1;
  Design d;
  sim::Scenario& s = d.scenario;
  s.name = o.design;
  s.shape = sim::ReferenceShape::table;
  s.duration_s = o.duration_s;
  s.payload_kg = o.payload_kg;
  Excitation& e = d.excitation;
  e.differential.assign(n, 0.0);
  e.common.assign(n, 0.0);
  plant::NormalSource rng(o.seed * 7919 + 17);
  auto add_reference = [&](double t, double f) {
    s.table_t.push_back(t);
    s.table_f.push_back(f);
  };
  if (o.design == "chirp") {
    for (std::size_t k = 0; k < n; k += 5) {
      const double t = static_cast<double>(k) * kPeriodS;
      add_reference(t, 150.0 + 55.0 * chirp(t, o.duration_s, 0.1, 4.0));
    }
    for (std::size_t k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) * kPeriodS;
      e.differential[k] = 0.12 * chirp(t, o.duration_s, 1.0, 40.0);
      e.common[k] = 0.06 * chirp(t, o.duration_s, 0.3, 12.0);
    }
  } else if (o.design == "multisine") {
    const std::vector<double> ref_f{0.15, 0.35, 0.75, 1.55, 3.1};
    const std::vector<double> cmd_f{2.1, 3.7, 5.3, 7.9, 11.3, 15.1, 19.7, 24.1, 31.3, 44.9};
    const std::vector<double> common_f{0.45, 1.3, 2.9, 6.1};
    for (std::size_t k = 0; k < n; k += 5) {
      const double t = static_cast<double>(k) * kPeriodS;
      add_reference(t, 150.0 + 32.0 * multisine(t, ref_f));
    }
    for (std::size_t k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) * kPeriodS;
      e.differential[k] = 0.07 * multisine(t, cmd_f);
      e.common[k] = 0.05 * multisine(t, common_f);
    }
  } else if (o.design == "random-steps") {
    double t = 0.0;
    double level = 140.0;
    while (t <= o.duration_s + 1.0) {
      add_reference(t, level);
      t += 0.3 + 0.8 * rng.uniform();
      add_reference(t - 1e-3, level);
      // Steps of at most 80 N: a larger step down makes the PI overshoot out of contact.
      level = std::clamp(level + 160.0 * (rng.uniform() - 0.5), 60.0, 240.0);
    }
    double dither = 0.0, common = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      if (k % 8 == 0 && rng.uniform() < 0.5) dither = rng.uniform() < 0.5 ? -0.1 : 0.1;
      if (k % 50 == 0 && rng.uniform() < 0.5) common = rng.uniform() < 0.5 ? -0.06 : 0.06;
      e.differential[k] = dither;
      e.common[k] = common;
    }
  } else if (o.design == "free-motion") {
    // Out of contact: the nominal (reference rig) contact point with a wide margin bounds the
    // travel, so that a contact 30 % nearer than nominal is still not touched.
    e.position_mode = true;
    e.x_ref.assign(n, 0.0);
    const double top = 0.6 * plant::reference_params()[ParamId::contact_m];
    const double bottom = 0.15 * top + 0.004;
    const double mid = 0.5 * (top + bottom), half = 0.5 * (top - bottom);
    for (std::size_t k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) * kPeriodS;
      e.x_ref[k] = mid + half * (0.6 * chirp(t, o.duration_s, 0.2, 3.0) + 0.35 * std::sin(2 * kPi * 0.13 * t));
      e.common[k] = 0.05 * std::sin(2.0 * kPi * 0.7 * t);
    }
    add_reference(0.0, 0.0);
    s.f0_n = 0.0;
    return d;
  } else {
    throw InputError("--design: unknown design '" + o.design +
                     "' (expected chirp, multisine, random-steps or free-motion)");
  }
  s.f0_n = s.table_f.front();
  return d;
}

std::string number_text(double v) {
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, end);
}

db::RigLog to_rig_log(const sim::Trace& tr, const ExperimentOptions& o, const plant::Params& truth) {
  db::RigLog log;
  log.set_meta("rig", "reference-sim");
  log.set_meta("payload_kg", number_text(o.payload_kg));
  log.set_meta("supply_pa", number_text(truth[ParamId::supply_pa]));
  log.set_meta("sample_period_s", number_text(kPeriodS));
  log.set_meta("bore_m", number_text(truth[ParamId::bore_m]));
  log.set_meta("rod_m", number_text(truth[ParamId::rod_m]));
  log.set_meta("stroke_m", number_text(truth[ParamId::stroke_m]));
  log.set_meta("design", o.design);
  log.set_meta("seed", std::to_string(o.seed));
  log.set_meta("duration_s", number_text(o.duration_s));
  if (o.noise_scale != 1.0) log.set_meta("noise_scale", number_text(o.noise_scale));
  if (o.outlier_fraction > 0.0) log.set_meta("outlier_fraction", number_text(o.outlier_fraction));
  if (o.mismatch != plant::Mismatch::none) log.set_meta("mismatch", plant::to_string(o.mismatch));
  auto add = [&](const char* name, const std::vector<double>& values) { log.add_column(name) = values; };
  add("t", tr.t);
  add("u1", tr.u1);
  add("u2", tr.u2);
  add("p1", tr.p1);
  add("p2", tr.p2);
  add("x", tr.x);
  add("f", tr.f);
  add("f_ref", tr.f_ref);
  add("x_true", tr.x_true);
  add("v_true", tr.v_true);
  add("p1_true", tr.p1_true);
  add("p2_true", tr.p2_true);
  add("f_true", tr.f_true);
  return log;
}

// Sensor glitches: a fraction of the rows gets one channel replaced by a value far off (20 to
// 60 noise sigmas), as a loose connector or an EMI spike would.
void add_outliers(db::RigLog& log, const ExperimentOptions& o, const plant::SensorSpec& sensors) {
  plant::NormalSource rng(o.seed * 104729 + 3);
  const char* channels[4] = {"f", "p1", "p2", "x"};
  const double sigmas[4] = {sensors.force.noise_sigma, sensors.pressure.noise_sigma, sensors.pressure.noise_sigma,
                            sensors.position.noise_sigma};
  for (std::size_t k = 0; k < log.rows(); ++k) {
    if (rng.uniform() >= o.outlier_fraction) continue;
    const int c = std::min(3, static_cast<int>(rng.uniform() * 4.0));
    const double size = (20.0 + 40.0 * rng.uniform()) * sigmas[c] * (rng.uniform() < 0.5 ? -1.0 : 1.0);
    std::vector<double>& column = log.data[*log.column_index(channels[c])];
    column[k] = std::max(column[k] + size, c == 1 || c == 2 ? 1000.0 : -1e9);
  }
}
}  // namespace

bool ExperimentOptions::IsValid(std::string* error) const {
  auto refuse = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  const auto names = experiment_designs();
  if (std::find(names.begin(), names.end(), design) == names.end())
    return refuse("--design: unknown design '" + design + "' (expected chirp, multisine, random-steps or free-motion)");
  if (!(duration_s >= 1.0 && duration_s <= 3600.0)) return refuse("--duration: must be in [1, 3600] s");
  if (!(payload_kg >= 0.0 && payload_kg <= 50.0)) return refuse("--payload: must be in [0, 50] kg");
  if (!(noise_scale >= 0.0 && std::isfinite(noise_scale))) return refuse("noise_scale: must be >= 0");
  if (!(outlier_fraction >= 0.0 && outlier_fraction < 0.5)) return refuse("outlier_fraction: must be in [0, 0.5)");
  std::string why;
  if (!plant::is_valid(truth, &why)) return refuse("truth: " + why);
  return true;
}

std::vector<std::string> experiment_designs() { return {"chirp", "multisine", "random-steps", "free-motion"}; }

std::string describe_design(const std::string& design) {
  if (design == "chirp")
    return "force chirp 0.1-4 Hz under the PI plus a differential command chirp 1-40 Hz: stiffness, mass and damping "
           "near the contact resonance, conductances";
  if (design == "multisine")
    return "force multisine 0.15-3.1 Hz under the PI plus command multisines 2-45 Hz (differential) and 0.45-6 Hz "
           "(common mode): the whole model, both pressure levels";
  if (design == "random-steps")
    return "random force steps 60-240 N under the PI plus a random-binary command dither: stick-slip (static, Coulomb, "
           "Stribeck), large pressure swings (critical ratio, conductances)";
  if (design == "free-motion")
    return "out of contact, a position loop sweeping the piston: mass and friction without the spring, fast strokes "
           "for the polytropic index";
  return "";
}

ExperimentResult run_experiment(const ExperimentOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  Design d = make_design(o);
  sim::EpisodeOptions eo;
  eo.rig.seed = o.seed;
  eo.rig.period_s = kPeriodS;
  eo.rig.mismatch = o.mismatch;
  auto scale = [&](plant::Channel& c) { c.noise_sigma *= o.noise_scale; };
  scale(eo.rig.sensors.force);
  scale(eo.rig.sensors.pressure);
  scale(eo.rig.sensors.position);
  ExcitedLoop loop(std::move(d.excitation), plant::reference_params());
  const sim::EpisodeResult r = sim::run_closed_loop(o.truth, loop, d.scenario, eo);
  plant::Params truth = o.truth;
  truth[ParamId::payload_kg] = o.payload_kg;
  ExperimentResult out;
  out.log = to_rig_log(r.trace, o, truth);
  if (o.outlier_fraction > 0.0) add_outliers(out.log, o, eo.rig.sensors);
  out.ok = r.ok;
  out.failure = r.failure;
  return out;
}

plant::Params SlideOptions::default_truth() {
  plant::Params p = plant::reference_params();
  p[ParamId::bore_m] = 0.04;
  p[ParamId::rod_m] = 0.0;
  p[ParamId::stroke_m] = 0.4;
  p[ParamId::contact_m] = 0.399;  // beyond the travel: never touched
  p[ParamId::mass_kg] = 12.0;
  p[ParamId::viscous_nspm] = 60.0;
  p[ParamId::coulomb_n] = 18.0;
  p[ParamId::static_n] = 22.0;
  p[ParamId::stribeck_mps] = 0.01;
  return p;
}

bool SlideOptions::IsValid(std::string* error) const {
  auto refuse = [&](const std::string& why) {
    if (error) *error = why;
    return false;
  };
  if (!(duration_s >= 1.0 && duration_s <= 3600.0)) return refuse("slide duration_s: must be in [1, 3600] s");
  if (!(encoder_resolution_m > 0.0)) return refuse("slide encoder_resolution_m: must be > 0");
  if (!(pressure_noise_pa >= 0.0)) return refuse("slide pressure_noise_pa: must be >= 0");
  std::string why;
  if (!plant::is_valid(truth, &why)) return refuse("slide truth: " + why);
  return true;
}

db::RigLog simulated_slide_log(const SlideOptions& o) {
  std::string why;
  if (!o.IsValid(&why)) throw InputError(why);
  const plant::Model<double> m(o.truth);
  const double mass = o.truth[ParamId::mass_kg] + o.truth[ParamId::payload_kg];
  const double stroke = o.truth[ParamId::stroke_m], pa = o.truth[ParamId::ambient_pa];
  const std::size_t n = static_cast<std::size_t>(std::llround(o.duration_s / kPeriodS)) + 1;
  plant::NormalSource rng(o.seed * 6151 + 29);
  // A servo of about 2 Hz on the true state to a reference sweeping 60 % of the stroke, plus a
  // force multisine: speeds from 0 to about 0.3 m/s with frequent reversals.
  const double wn = 2.0 * kPi * 2.0, kp = mass * wn * wn, kd = 2.0 * 0.4 * wn * mass;
  const double phase = 2.0 * kPi * rng.uniform();
  const std::vector<double> dither_f{1.3, 2.9, 4.7, 7.1, 11.9};
  plant::Channel pressure{0.0, 1.0e6, 12, o.pressure_noise_pa};
  db::RigLog log;
  std::vector<double> t(n), zero(n, 0.0), p1(n), p2(n), x(n), xt(n), vt(n), drive(n);
  double xs = 0.5 * stroke, vs = 0.0;
  constexpr int kSubsteps = 10;
  const double h = kPeriodS / kSubsteps;
  // The drive is continuous in time (a servo on the true state and a multisine), so that the
  // logged pressures are the force at the sample instants, as a real drive's sensors would give.
  auto drive_at = [&](double tt, double xx, double vv) {
    const double ramp = std::min(1.0, tt / 1.0);
    const double xr =
        0.5 * stroke +
        ramp * stroke * (0.2 * chirp(tt, o.duration_s, 0.1, 1.2) + 0.1 * std::sin(2.0 * kPi * 0.37 * tt + phase));
    return std::clamp(kp * (xr - xx) - kd * vv + 25.0 * multisine(tt + phase, dither_f), -300.0, 300.0);
  };
  auto accel = [&](double tt, double xx, double vv) {
    return (drive_at(tt, xx, vv) - o.truth[ParamId::viscous_nspm] * vv - m.friction_force(vv) +
            m.end_stop_force(xx, vv) - m.contact_force(xx, vv)) /
           mass;
  };
  for (std::size_t k = 0; k < n; ++k) {
    const double tk = static_cast<double>(k) * kPeriodS;
    const double f = drive_at(tk, xs, vs);
    t[k] = tk;
    xt[k] = xs;
    vt[k] = vs;
    drive[k] = f;
    const double p1_true = pa + (f + m.area2 * (o.p2_pa - pa)) / m.area1;
    p1[k] = plant::quantize(p1_true + o.pressure_noise_pa * rng.normal(), pressure);
    p2[k] = plant::quantize(o.p2_pa + o.pressure_noise_pa * rng.normal(), pressure);
    x[k] = o.encoder_resolution_m * std::floor(xs / o.encoder_resolution_m + 0.5);
    for (int i = 0; i < kSubsteps; ++i) {  // RK4, 0.1 ms: the friction mode near v = 0 is slow at 12 kg
      const double ti = tk + i * h;
      const double a1 = accel(ti, xs, vs), x1 = vs;
      const double a2 = accel(ti + 0.5 * h, xs + 0.5 * h * x1, vs + 0.5 * h * a1), x2 = vs + 0.5 * h * a1;
      const double a3 = accel(ti + 0.5 * h, xs + 0.5 * h * x2, vs + 0.5 * h * a2), x3 = vs + 0.5 * h * a2;
      const double a4 = accel(ti + h, xs + h * x3, vs + h * a3), x4 = vs + h * a3;
      xs += h / 6.0 * (x1 + 2.0 * x2 + 2.0 * x3 + x4);
      vs += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
    }
  }
  log.set_meta("rig", "slide-sim");
  log.set_meta("payload_kg", number_text(o.truth[ParamId::payload_kg]));
  log.set_meta("supply_pa", number_text(o.truth[ParamId::supply_pa]));
  log.set_meta("sample_period_s", number_text(kPeriodS));
  log.set_meta("bore_m", number_text(o.truth[ParamId::bore_m]));
  log.set_meta("rod_m", number_text(o.truth[ParamId::rod_m]));
  log.set_meta("stroke_m", number_text(o.truth[ParamId::stroke_m]));
  log.set_meta("design", "slide");
  log.set_meta("seed", std::to_string(o.seed));
  log.set_meta("duration_s", number_text(o.duration_s));
  auto add = [&](const char* name, const std::vector<double>& values) { log.add_column(name) = values; };
  add("t", t);
  add("u1", zero);
  add("u2", zero);
  add("p1", p1);
  add("p2", p2);
  add("x", x);
  add("f", zero);
  add("x_true", xt);
  add("v_true", vt);
  add("f_drive", drive);
  return log;
}

}  // namespace pneuforce::identify
