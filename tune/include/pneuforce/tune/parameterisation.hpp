#pragma once
// A controller as a point of the unit box [0, 1]^n, and back (docs/tuning.md, "Parameterisation").
//
// Every coordinate the optimiser sees lies in [0, 1]; the map to the controller is what keeps
// every point valid by construction:
//   linear      v = lower + t*(upper - lower)
//   log         v = lower*(upper/lower)^t            (gains and scales spanning decades)
//   breakpoints (b1, b2) from (t1, t2) by stick breaking with a minimum gap g:
//               b1 = g + t1*(1 - 4g),  b2 = b1 + g + t2*(1 - b1 - 2g)
//               so that b1 >= g, b2 - b1 >= g, 1 - b2 >= g for every (t1, t2) in the box; b1
//               stops at 1 - 3g so that b2 always has room g, which keeps the map a bijection
//               of the closed box (no face collapses); the uniform partition has t2 = 1/2;
//   fraction    gain_min = t*gain_max                (gain_min <= gain_max by construction)
// Which coordinates exist is chosen by ParameterSelection; bounds have documented defaults and
// can be overridden by coordinate name.
#include <functional>
#include <map>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "pneuforce/controller/config.hpp"

namespace pneuforce::tune {

enum class CoordinateScale { linear, log, breakpoint_first, breakpoint_second, fraction };
const char* to_string(CoordinateScale scale);

// The stages of the search move coordinates group by group (docs/tuning.md, "Search"):
//   core         the gains of the law (PI kp, ki; SMC c1, alpha, lambda; the SMFC's gain_max),
//                the boundary layer and the equivalent control's gain, preview and shares
//   scales       input scales, gain_min fractions, filter, beta: the ranges around the core
//   breakpoints  the membership functions' breakpoints
enum class CoordinateGroup { core, scales, breakpoints };
const char* to_string(CoordinateGroup group);

struct Coordinate {
  std::string name;  // e.g. "valve1.alpha2.gain_max", "c1.in_b1", "kp"
  std::string unit;  // of the physical value
  CoordinateScale scale = CoordinateScale::linear;
  double lower = 0.0, upper = 1.0;  // physical bounds (linear, log); fraction: of gain_max
  CoordinateGroup group = CoordinateGroup::core;
};

// What is tuned in one fuzzy system of the SMFC.
struct SystemSelection {
  bool input_scale = true;
  bool in_breakpoints = true;
  bool out_breakpoints = true;
  bool gain_min = true;
  bool gain_max = true;
  friend bool operator==(const SystemSelection&, const SystemSelection&) = default;
};

struct ParameterSelection {
  // SMFC: the four systems (alpha1, alpha2 and lambda are per valve).
  SystemSelection c1, alpha1, alpha2, lambda;
  // Valve 2 uses valve 1's systems (one set of coordinates); false gives valve 2 its own.
  bool share_valves = true;
  // Every kind: the boundary layer (SMC, SMFC), the force filter, beta when not tied to alpha
  // (SMC, SMFC: the ratios in ratio mode, the values in fixed mode).
  bool eps = true;
  bool filter_hz = false;
  bool beta = false;
  // The equivalent control's gain, preview_s, friction_share and deadband_share, when the start
  // has it enabled (otherwise there is nothing to tune).
  bool equivalent = true;
  // With `equivalent`: the active damping's damping_per_s and damping_washout_hz too. false keeps
  // the start's (0 for every preset: no damping, the controllers of before 2026-12-25's seventh
  // sitting).
  bool damping = true;
  // SMC: alpha1 and alpha2 tuned. false keeps the start's values (the model-based SMC preset:
  // alpha = 0, equivalent control plus lambda*sat(s/eps) only).
  bool smc_alpha = true;
  // SMFC ablation: gain_min = gain_max in every system (fixed gains, one coordinate per system;
  // input scales and breakpoints then change nothing and are not tuned).
  bool fixed_gains = false;
  // Smallest gap between breakpoints (and to 0 and 1), in (0, 0.25).
  double min_gap = 0.02;
  // Bounds by coordinate name, replacing the documented defaults (fraction: of gain_max).
  std::map<std::string, std::pair<double, double>> bounds;

  bool IsValid(std::string* error) const;
};

class Parameterisation {
 public:
  // The coordinates of `start`'s kind under `selection`. Throws InputError when a bound
  // override names no coordinate or is not a valid interval. The start defines the values of
  // everything that is not tuned.
  Parameterisation(const controller::ControllerConfig& start, const ParameterSelection& selection);

  int dimension() const { return static_cast<int>(coordinates_.size()); }
  const std::vector<Coordinate>& coordinates() const { return coordinates_; }
  const controller::ControllerConfig& start() const { return start_; }

  // A point of the box (values outside [0, 1] are clamped) to a valid controller.
  controller::ControllerConfig to_config(std::span<const double> t) const;
  // A controller of the same kind to the box point nearest to it (clamped where it lies
  // outside): to_vector(to_config(t)) == t for every t in the box.
  std::vector<double> to_vector(const controller::ControllerConfig& config) const;
  // The physical value of every coordinate in `config` (b1, b2, gain_min, ...), for reports.
  std::vector<double> physical_values(const controller::ControllerConfig& config) const;
  // True when every tuned value of `config` lies inside the box (nothing would be clamped).
  bool contains(const controller::ControllerConfig& config, std::string* why) const;

 private:
  // One tuned quantity: a scalar (one coordinate), a breakpoint pair (two) or a gain_min
  // fraction (one, applied after gain_max). Accessors return the field inside a config.
  using Field = std::function<double&(controller::ControllerConfig&)>;
  struct Item {
    enum class Kind { scalar, breakpoints, fraction, tied } kind = Kind::scalar;
    int first = 0;  // index of its first coordinate
    Field a, b;     // scalar: a; breakpoints: b1, b2; fraction: gain_min, gain_max; tied: gain_max, gain_min
  };

  void add_scalar(const std::string& name, const std::string& unit, CoordinateScale scale, double lower, double upper,
                  Field field, CoordinateGroup group = CoordinateGroup::core);
  void add_equivalent(bool damping);
  void add_rate_schedule(const ParameterSelection& selection);
  void add_system(const std::string& prefix, const SystemSelection& sel, int valve, int system);
  void add_beta(const std::string& prefix, int valve);
  void apply_bound_overrides(const ParameterSelection& selection);
  void write(const Item& item, std::span<const double> t, controller::ControllerConfig& c) const;

  controller::ControllerConfig start_;
  std::vector<Coordinate> coordinates_;
  std::vector<Item> items_;
  double min_gap_ = 0.02;
  bool fixed_gains_ = false;
};

// Stick breaking (see the file comment), exposed for the tests and the documentation.
std::pair<double, double> breakpoints_from_box(double t1, double t2, double min_gap);
std::pair<double, double> box_from_breakpoints(double b1, double b2, double min_gap);

}  // namespace pneuforce::tune
