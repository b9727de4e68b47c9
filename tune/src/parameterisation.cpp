// The unit-box parameterisation of PI, SMC and SMFC controllers. The default bounds below are
// the table of docs/tuning.md ("Bounds"); each contains the hand-set default value with at least a
// decade of room where the quantity is log-scaled.
#include "pneuforce/tune/parameterisation.hpp"

#include <algorithm>
#include <cmath>

#include "pneuforce/core/error.hpp"

namespace pneuforce::tune {

using controller::ControllerConfig;
using controller::ControllerKind;
using controller::FuzzySystemConfig;

const char* to_string(CoordinateScale scale) {
  switch (scale) {
    case CoordinateScale::linear:
      return "linear";
    case CoordinateScale::log:
      return "log";
    case CoordinateScale::breakpoint_first:
      return "breakpoint b1";
    case CoordinateScale::breakpoint_second:
      return "breakpoint b2";
    case CoordinateScale::fraction:
      return "fraction of gain_max";
  }
  return "?";
}

const char* to_string(CoordinateGroup group) {
  switch (group) {
    case CoordinateGroup::core:
      return "core";
    case CoordinateGroup::scales:
      return "scales";
    case CoordinateGroup::breakpoints:
      return "breakpoints";
  }
  return "?";
}

namespace {

double unit_clamp(double t) { return std::isfinite(t) ? std::clamp(t, 0.0, 1.0) : 0.0; }

struct SystemBounds {
  const char* name;
  const char* input_unit;
  const char* gain_unit;
  double scale_lower, scale_upper;  // input_scale
  double gain_lower, gain_upper;    // gain_max
};

// c1, alpha1, alpha2, lambda in SmfcConfig order.
constexpr SystemBounds kSystems[4] = {
    {"c1", "N s", "1/s", 0.1, 100.0, 1.0, 500.0},
    {"alpha1", "N s", "1/(N s)", 0.1, 100.0, 1.0e-4, 1.0},
    {"alpha2", "N", "1/N", 1.0, 500.0, 1.0e-5, 0.05},
    {"lambda", "N", "-", 1.0, 1000.0, 1.0e-4, 1.0},
};
// A tuner on the reference's rate, whatever its gain: input_scale from a slow drift to several
// times the 2 Hz sine's peak rate (only the input fields are read).
constexpr SystemBounds kReferenceRateInput = {
    "reference_rate", controller::kReferenceRateUnit, "", 10.0, 1.0e4, 0.0, 0.0};
constexpr double kEpsBounds[2] = {0.1, 500.0};     // N (s has the unit of force)
constexpr double kFilterBounds[2] = {5.0, 300.0};  // Hz
constexpr double kPiKp[2] = {1.0e-5, 0.1};         // 1/N
constexpr double kPiKi[2] = {1.0e-4, 5.0};         // 1/(N s)
constexpr double kSmcC1[2] = {0.1, 500.0};         // 1/s
// Equivalent control: gain and shares up to 1.5 (controller's kMaxEquivalentGain, kMaxShare);
// the extra preview up to 20 ms, several valve lags (the controller accepts up to 50 ms).
constexpr double kEqShare[2] = {0.0, 1.5};
constexpr double kEqPreviewS[2] = {0.0, 0.02};
constexpr double kEqDampingPerS[2] = {0.0, 60.0};
constexpr double kRateFilterS[2] = {0.05, 5.0};  // s: the rate schedule's filter
constexpr double kEqWashoutHz[2] = {2.0, 20.0};

FuzzySystemConfig& system_of(ControllerConfig& c, int valve, int system) {
  switch (system) {
    case 0:
      return c.smfc.c1;
    case 1:
      return c.smfc.valve[valve].alpha1;
    case 2:
      return c.smfc.valve[valve].alpha2;
    default:
      return c.smfc.valve[valve].lambda;
  }
}

double forward(const Coordinate& k, double t) {
  if (k.scale == CoordinateScale::log) return k.lower * std::pow(k.upper / k.lower, t);
  return k.lower + t * (k.upper - k.lower);
}

double inverse(const Coordinate& k, double v) {
  if (k.scale == CoordinateScale::log) {
    if (!(v > 0.0)) return -1.0;
    return std::log(v / k.lower) / std::log(k.upper / k.lower);
  }
  return (v - k.lower) / (k.upper - k.lower);
}

}  // namespace

std::pair<double, double> breakpoints_from_box(double t1, double t2, double min_gap) {
  const double g = min_gap;
  t1 = unit_clamp(t1);
  t2 = unit_clamp(t2);
  const double b1 = g + t1 * (1.0 - 4.0 * g);
  const double b2 = b1 + g + t2 * (1.0 - b1 - 2.0 * g);
  return {b1, b2};
}

std::pair<double, double> box_from_breakpoints(double b1, double b2, double min_gap) {
  const double g = min_gap;
  const double t1 = (b1 - g) / (1.0 - 4.0 * g);
  const double b1c = g + unit_clamp(t1) * (1.0 - 4.0 * g);
  return {t1, (b2 - b1c - g) / (1.0 - b1c - 2.0 * g)};
}

bool ParameterSelection::IsValid(std::string* error) const {
  if (!(min_gap > 0.0 && min_gap < 0.25)) {
    if (error) *error = "min_gap: must lie in (0, 0.25)";
    return false;
  }
  for (const auto& [name, b] : bounds)
    if (!(std::isfinite(b.first) && std::isfinite(b.second) && b.first < b.second)) {
      if (error) *error = "bounds." + name + ": expected [lower, upper] with lower < upper";
      return false;
    }
  return true;
}

Parameterisation::Parameterisation(const ControllerConfig& start, const ParameterSelection& selection)
    : start_(start), min_gap_(selection.min_gap) {
  std::string why;
  if (!selection.IsValid(&why)) throw InputError("tune parameters: " + why);
  if (!start.IsValid(&why)) throw InputError("tune: start controller: " + why);
  auto field = [](auto getter) -> Field { return getter; };
  switch (start.kind) {
    case ControllerKind::pi:
      add_scalar("kp", "1/N", CoordinateScale::log, kPiKp[0], kPiKp[1],
                 field([](ControllerConfig& c) -> double& { return c.pi.kp; }));
      add_scalar("ki", "1/(N s)", CoordinateScale::log, kPiKi[0], kPiKi[1],
                 field([](ControllerConfig& c) -> double& { return c.pi.ki; }));
      if (selection.filter_hz)
        add_scalar("filter_hz", "Hz", CoordinateScale::log, kFilterBounds[0], kFilterBounds[1],
                   field([](ControllerConfig& c) -> double& { return c.pi.filter_hz; }), CoordinateGroup::scales);
      break;
    case ControllerKind::smc: {
      add_scalar("c1", "1/s", CoordinateScale::log, kSmcC1[0], kSmcC1[1],
                 field([](ControllerConfig& c) -> double& { return c.smc.c1; }));
      if (selection.smc_alpha) {
        add_scalar("alpha1", "1/(N s)", CoordinateScale::log, kSystems[1].gain_lower, kSystems[1].gain_upper,
                   field([](ControllerConfig& c) -> double& { return c.smc.alpha1; }));
        add_scalar("alpha2", "1/N", CoordinateScale::log, kSystems[2].gain_lower, kSystems[2].gain_upper,
                   field([](ControllerConfig& c) -> double& { return c.smc.alpha2; }));
      }
      add_scalar("lambda", "-", CoordinateScale::log, kSystems[3].gain_lower, kSystems[3].gain_upper,
                 field([](ControllerConfig& c) -> double& { return c.smc.lambda; }));
      if (selection.eps)
        add_scalar("eps", "N", CoordinateScale::log, kEpsBounds[0], kEpsBounds[1],
                   field([](ControllerConfig& c) -> double& { return c.smc.eps; }));
      if (selection.filter_hz)
        add_scalar("filter_hz", "Hz", CoordinateScale::log, kFilterBounds[0], kFilterBounds[1],
                   field([](ControllerConfig& c) -> double& { return c.smc.filter_hz; }), CoordinateGroup::scales);
      if (selection.beta && selection.smc_alpha) add_beta("beta", -1);
      break;
    }
    case ControllerKind::smfc: {
      start_.smfc.share_valve_tuners = selection.share_valves;
      if (selection.share_valves) start_.smfc.valve[1] = start_.smfc.valve[0];
      fixed_gains_ = selection.fixed_gains;
      if (fixed_gains_) {
        // The start itself becomes fixed-gain: gain_min = gain_max in every system.
        for (int v = 0; v < 2; ++v)
          for (int sys = 0; sys < 4; ++sys) {
            FuzzySystemConfig& f = system_of(start_, v, sys);
            f.gain_min = f.gain_max;
          }
      }
      add_system("c1", selection.c1, 0, 0);
      const int valves = selection.share_valves ? 1 : 2;
      for (int v = 0; v < valves; ++v) {
        const std::string prefix = "valve" + std::to_string(v + 1) + ".";
        add_system(prefix + "alpha1", selection.alpha1, v, 1);
        add_system(prefix + "alpha2", selection.alpha2, v, 2);
        add_system(prefix + "lambda", selection.lambda, v, 3);
        if (selection.beta) add_beta(prefix + "beta", v);
      }
      if (controller::rate_scheduled(start_))
        add_rate_schedule(selection);
      else if (selection.eps)
        add_scalar("eps", "N", CoordinateScale::log, kEpsBounds[0], kEpsBounds[1],
                   field([](ControllerConfig& c) -> double& { return c.smfc.eps; }));
      if (selection.filter_hz)
        add_scalar("filter_hz", "Hz", CoordinateScale::log, kFilterBounds[0], kFilterBounds[1],
                   field([](ControllerConfig& c) -> double& { return c.smfc.filter_hz; }), CoordinateGroup::scales);
      break;
    }
  }
  if (selection.equivalent && equivalent_of(start_).enabled) add_equivalent(selection.damping);
  apply_bound_overrides(selection);
}

void Parameterisation::add_equivalent(bool damping) {
  using EC = controller::EquivalentControlConfig;
  auto member = [](double EC::*m) -> Field {
    return [m](ControllerConfig& c) -> double& { return equivalent_of(c).*m; };
  };
  add_scalar("equivalent.gain", "-", CoordinateScale::linear, kEqShare[0], kEqShare[1], member(&EC::gain));
  add_scalar("equivalent.preview_s", "s", CoordinateScale::linear, kEqPreviewS[0], kEqPreviewS[1],
             member(&EC::preview_s));
  add_scalar("equivalent.friction_share", "-", CoordinateScale::linear, kEqShare[0], kEqShare[1],
             member(&EC::friction_share));
  add_scalar("equivalent.deadband_share", "-", CoordinateScale::linear, kEqShare[0], kEqShare[1],
             member(&EC::deadband_share));
  if (!damping) return;
  // In the second stage (with the scales): the multi-start searches the gains and the
  // feedforward as without damping, and the damping is refined from there. Measured: searched
  // with the core, it left the PI 20 N s worse held out than the PI without it.
  if (!controller::rate_scheduled(start_))  // a rate schedule carries its own (add_rate_schedule)
    add_scalar("equivalent.damping_per_s", "1/s", CoordinateScale::linear, kEqDampingPerS[0], kEqDampingPerS[1],
               member(&EC::damping_per_s), CoordinateGroup::scales);
  add_scalar("equivalent.damping_washout_hz", "Hz", CoordinateScale::log, kEqWashoutHz[0], kEqWashoutHz[1],
             member(&EC::damping_washout_hz), CoordinateGroup::scales);
}

// The SMFC's eps and damping at rest and in motion in place of its eps and damping_per_s, with
// the eps where eps is searched and the damping where it is; the rate's scale and filter with
// the scales.
void Parameterisation::add_rate_schedule(const ParameterSelection& selection) {
  using RS = controller::RateScheduleConfig;
  auto member = [](double RS::*m) -> Field {
    return [m](ControllerConfig& c) -> double& { return c.smfc.rate_schedule.*m; };
  };
  if (selection.eps) {
    add_scalar("rate_schedule.eps_at_rest", "N", CoordinateScale::log, kEpsBounds[0], kEpsBounds[1],
               member(&RS::eps_at_rest));
    add_scalar("rate_schedule.eps_in_motion", "N", CoordinateScale::log, kEpsBounds[0], kEpsBounds[1],
               member(&RS::eps_in_motion));
  }
  if (selection.equivalent && selection.damping && start_.smfc.equivalent.enabled) {
    add_scalar("rate_schedule.damping_at_rest_per_s", "1/s", CoordinateScale::linear, kEqDampingPerS[0],
               kEqDampingPerS[1], member(&RS::damping_at_rest_per_s), CoordinateGroup::scales);
    add_scalar("rate_schedule.damping_in_motion_per_s", "1/s", CoordinateScale::linear, kEqDampingPerS[0],
               kEqDampingPerS[1], member(&RS::damping_in_motion_per_s), CoordinateGroup::scales);
  }
  add_scalar("rate_schedule.scale_nps", controller::kReferenceRateUnit, CoordinateScale::log,
             kReferenceRateInput.scale_lower, kReferenceRateInput.scale_upper, member(&RS::scale_nps),
             CoordinateGroup::scales);
  add_scalar("rate_schedule.filter_s", "s", CoordinateScale::log, kRateFilterS[0], kRateFilterS[1],
             member(&RS::filter_s), CoordinateGroup::scales);
}

void Parameterisation::add_scalar(const std::string& name, const std::string& unit, CoordinateScale scale, double lower,
                                  double upper, Field field, CoordinateGroup group) {
  items_.push_back(Item{Item::Kind::scalar, dimension(), std::move(field), {}});
  coordinates_.push_back(Coordinate{name, unit, scale, lower, upper, group});
}

void Parameterisation::add_system(const std::string& prefix, const SystemSelection& sel, int valve, int system) {
  const SystemBounds& b = kSystems[system];
  auto member = [valve, system](double FuzzySystemConfig::*m) -> Field {
    return [valve, system, m](ControllerConfig& c) -> double& { return system_of(c, valve, system).*m; };
  };
  if (fixed_gains_) {
    // Ablation: one gain per system, gain_min tied to it; the memberships have no effect.
    if (!sel.gain_max) return;
    items_.push_back(Item{Item::Kind::tied, dimension(), member(&FuzzySystemConfig::gain_max),
                          member(&FuzzySystemConfig::gain_min)});
    coordinates_.push_back(Coordinate{prefix + ".gain", b.gain_unit, CoordinateScale::log, b.gain_lower, b.gain_upper,
                                      CoordinateGroup::core});
    return;
  }
  const FuzzySystemConfig& fixed = system_of(start_, valve, system);
  if (sel.input_scale) {
    // The input's unit and range follow what the tuner schedules on.
    const bool rate = fixed.input == controller::TunerInput::reference_rate;
    const SystemBounds& in = rate ? kReferenceRateInput : b;
    add_scalar(prefix + ".input_scale", in.input_unit, CoordinateScale::log, in.scale_lower, in.scale_upper,
               member(&FuzzySystemConfig::input_scale), CoordinateGroup::scales);
  }
  auto add_pair = [&](const char* k1, const char* k2, double FuzzySystemConfig::*m1, double FuzzySystemConfig::*m2) {
    items_.push_back(Item{Item::Kind::breakpoints, dimension(), member(m1), member(m2)});
    coordinates_.push_back(
        Coordinate{prefix + "." + k1, "-", CoordinateScale::breakpoint_first, 0.0, 1.0, CoordinateGroup::breakpoints});
    coordinates_.push_back(
        Coordinate{prefix + "." + k2, "-", CoordinateScale::breakpoint_second, 0.0, 1.0, CoordinateGroup::breakpoints});
  };
  if (sel.in_breakpoints) add_pair("in_b1", "in_b2", &FuzzySystemConfig::in_b1, &FuzzySystemConfig::in_b2);
  if (sel.out_breakpoints) add_pair("out_b1", "out_b2", &FuzzySystemConfig::out_b1, &FuzzySystemConfig::out_b2);
  if (sel.gain_max) {
    // A fixed gain_min must stay below every gain_max of the box.
    const double lower = sel.gain_min ? b.gain_lower : std::max(b.gain_lower, fixed.gain_min);
    if (!(lower < b.gain_upper))
      throw InputError("tune parameters: " + prefix + ".gain_max: the fixed gain_min " +
                       std::to_string(fixed.gain_min) + " leaves no room below the upper bound " +
                       std::to_string(b.gain_upper) + " (tune gain_min too or override the bound)");
    add_scalar(prefix + ".gain_max", b.gain_unit, CoordinateScale::log, lower, b.gain_upper,
               member(&FuzzySystemConfig::gain_max));
  }
  if (sel.gain_min) {
    items_.push_back(Item{Item::Kind::fraction, dimension(), member(&FuzzySystemConfig::gain_min),
                          member(&FuzzySystemConfig::gain_max)});
    coordinates_.push_back(
        Coordinate{prefix + ".gain_min", b.gain_unit, CoordinateScale::fraction, 0.0, 1.0, CoordinateGroup::scales});
  }
}

void Parameterisation::add_beta(const std::string& prefix, int valve) {
  auto beta_of = [valve](ControllerConfig& c) -> controller::BetaConfig& {
    return valve < 0 ? c.smc.beta : c.smfc.valve[valve].beta;
  };
  const controller::BetaConfig start_beta = beta_of(start_);
  if (start_beta.mode == controller::BetaMode::ratio) {
    add_scalar(
        prefix + ".ratio1", "-", CoordinateScale::linear, -1.0, 1.0,
        [beta_of](ControllerConfig& c) -> double& { return beta_of(c).ratio1; }, CoordinateGroup::scales);
    add_scalar(
        prefix + ".ratio2", "-", CoordinateScale::linear, -1.0, 1.0,
        [beta_of](ControllerConfig& c) -> double& { return beta_of(c).ratio2; }, CoordinateGroup::scales);
  } else {
    add_scalar(
        prefix + ".value1", "1/(N s)", CoordinateScale::linear, -kSystems[1].gain_upper, 0.0,
        [beta_of](ControllerConfig& c) -> double& { return beta_of(c).value1; }, CoordinateGroup::scales);
    add_scalar(
        prefix + ".value2", "1/N", CoordinateScale::linear, -kSystems[2].gain_upper, 0.0,
        [beta_of](ControllerConfig& c) -> double& { return beta_of(c).value2; }, CoordinateGroup::scales);
  }
}

void Parameterisation::apply_bound_overrides(const ParameterSelection& selection) {
  for (const auto& [name, bounds] : selection.bounds) {
    auto it = std::find_if(coordinates_.begin(), coordinates_.end(),
                           [&key = name](const Coordinate& k) { return k.name == key; });
    if (it == coordinates_.end())
      throw InputError("tune bounds: '" + name + "' is not a tuned coordinate of this " +
                       controller::kind_name(start_.kind) + " parameterisation");
    const auto [lower, upper] = bounds;
    switch (it->scale) {
      case CoordinateScale::breakpoint_first:
      case CoordinateScale::breakpoint_second:
        throw InputError("tune bounds: '" + name + "': breakpoints are bounded by min_gap, not by bounds");
      case CoordinateScale::log:
        if (!(lower > 0.0)) throw InputError("tune bounds: '" + name + "': a log-scaled bound must be > 0");
        break;
      case CoordinateScale::fraction:
        if (!(lower >= 0.0 && upper <= 1.0))
          throw InputError("tune bounds: '" + name + "': a fraction of gain_max lies in [0, 1]");
        break;
      case CoordinateScale::linear:
        break;
    }
    if (!(lower < upper)) throw InputError("tune bounds: '" + name + "': expected lower < upper");
    it->lower = lower;
    it->upper = upper;
  }
}

void Parameterisation::write(const Item& item, std::span<const double> t, ControllerConfig& c) const {
  const Coordinate& k = coordinates_[static_cast<std::size_t>(item.first)];
  const double t0 = unit_clamp(t[static_cast<std::size_t>(item.first)]);
  switch (item.kind) {
    case Item::Kind::scalar:
      item.a(c) = forward(k, t0);
      break;
    case Item::Kind::breakpoints: {
      const auto [b1, b2] = breakpoints_from_box(t0, t[static_cast<std::size_t>(item.first) + 1], min_gap_);
      item.a(c) = b1;
      item.b(c) = b2;
      break;
    }
    case Item::Kind::fraction:
      item.a(c) = forward(k, t0) * item.b(c);
      break;
    case Item::Kind::tied:
      item.a(c) = item.b(c) = forward(k, t0);
      break;
  }
}

ControllerConfig Parameterisation::to_config(std::span<const double> t) const {
  if (static_cast<int>(t.size()) != dimension())
    throw std::invalid_argument("Parameterisation::to_config: expected " + std::to_string(dimension()) +
                                " coordinates");
  ControllerConfig c = start_;
  for (const Item& item : items_) write(item, t, c);  // gain_max items precede their fractions
  if (c.kind == ControllerKind::smfc && c.smfc.share_valve_tuners) c.smfc.valve[1] = c.smfc.valve[0];
  return c;
}

std::vector<double> Parameterisation::to_vector(const ControllerConfig& config) const {
  std::vector<double> t(static_cast<std::size_t>(dimension()), 0.0);
  ControllerConfig c = config;
  for (const Item& item : items_) {
    const auto i = static_cast<std::size_t>(item.first);
    const Coordinate& k = coordinates_[i];
    switch (item.kind) {
      case Item::Kind::scalar:
      case Item::Kind::tied:
        t[i] = inverse(k, item.a(c));
        break;
      case Item::Kind::breakpoints: {
        const auto [t1, t2] = box_from_breakpoints(item.a(c), item.b(c), min_gap_);
        t[i] = t1;
        t[i + 1] = t2;
        break;
      }
      case Item::Kind::fraction: {
        const double gain_max = item.b(c);
        t[i] = inverse(k, gain_max > 0.0 ? item.a(c) / gain_max : 0.0);
        break;
      }
    }
  }
  for (double& v : t) v = unit_clamp(v);
  return t;
}

std::vector<double> Parameterisation::physical_values(const ControllerConfig& config) const {
  std::vector<double> v(static_cast<std::size_t>(dimension()), 0.0);
  ControllerConfig c = config;
  for (const Item& item : items_) {
    const auto i = static_cast<std::size_t>(item.first);
    v[i] = item.a(c);
    if (item.kind == Item::Kind::breakpoints) v[i + 1] = item.b(c);
  }
  return v;
}

bool Parameterisation::contains(const ControllerConfig& config, std::string* why) const {
  if (config.kind != start_.kind) {
    if (why)
      *why = std::string("controller kind ") + controller::kind_name(config.kind) + " is not " +
             controller::kind_name(start_.kind);
    return false;
  }
  ControllerConfig c = config;
  constexpr double kSlack = 1e-12;
  for (const Item& item : items_) {
    const auto i = static_cast<std::size_t>(item.first);
    double t[2] = {0.5, 0.5};
    switch (item.kind) {
      case Item::Kind::scalar:
        t[0] = inverse(coordinates_[i], item.a(c));
        break;
      case Item::Kind::tied:
        t[0] = inverse(coordinates_[i], item.a(c));
        if (item.a(c) != item.b(c)) t[0] = -1.0;  // not a fixed-gain system
        break;
      case Item::Kind::breakpoints:
        std::tie(t[0], t[1]) = box_from_breakpoints(item.a(c), item.b(c), min_gap_);
        break;
      case Item::Kind::fraction: {
        const double gain_max = item.b(c);
        t[0] = inverse(coordinates_[i], gain_max > 0.0 ? item.a(c) / gain_max : 0.0);
        break;
      }
    }
    for (int j = 0; j < (item.kind == Item::Kind::breakpoints ? 2 : 1); ++j)
      if (!(t[j] >= -kSlack && t[j] <= 1.0 + kSlack)) {
        if (why) *why = coordinates_[i + static_cast<std::size_t>(j)].name + ": outside the tuning box";
        return false;
      }
  }
  return true;
}

}  // namespace pneuforce::tune
