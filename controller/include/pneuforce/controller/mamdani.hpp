#pragma once
// An exact single-input single-output Mamdani engine: trapezoidal (and triangular) sets, min
// implication (clipping), max aggregation, centroid defuzzification. The aggregated set is
// piecewise linear, so the centroid is integrated exactly piece by piece over every set corner,
// clip point and crossing of two clipped sets: there is no resolution error (fuzzylite samples
// 100-1,000 points, MATLAB's evalfis 101).
//
// No rule fires (impossible with a full partition, possible with a gap in a hand-made one) or
// the aggregated set has zero area: evaluate() returns the midpoint of the output range. The
// midpoint is stateless (the result depends on the input only, as fuzzylite's with
// "default: midpoint" does), finite, and the centre of the gain range a tuner was given.
#include <array>
#include <span>
#include <string>

namespace pneuforce::controller::fuzzy {

// Membership 0 before a, rising to 1 on [a, b], 1 on [b, c], falling to 0 on [c, d], 0 after d.
// a == b is a left shoulder (1 at a), c == d a right shoulder; a triangle has b == c.
struct Trapezoid {
  double a = 0.0, b = 0.0, c = 0.0, d = 0.0;
  static Trapezoid triangle(double left, double peak, double right) { return {left, peak, peak, right}; }
  double membership(double x) const {
    if (x < a || x > d) return 0.0;
    if (x < b) return (x - a) / (b - a);
    if (x <= c) return 1.0;
    return (d - x) / (d - c);
  }
  bool IsValid(std::string* error) const;  // finite, a <= b <= c <= d
};

struct Range {
  double lo = 0.0, hi = 1.0;
};

struct Rule {
  int input_set = 0;   // IF z is inputs[input_set]
  int output_set = 0;  // THEN y is outputs[output_set]
};

inline constexpr int kMaxSets = 8;
inline constexpr int kMaxRules = 16;

class MamdaniSiso {
 public:
  MamdaniSiso() = default;
  // Refuses (false, with the reason) too many sets or rules, invalid sets, rule indices out of
  // range and empty ranges. Everything that depends only on the configuration is kept here.
  bool configure(std::span<const Trapezoid> inputs, std::span<const Trapezoid> outputs,
                 std::span<const Rule> rules, Range input_range, Range output_range,
                 std::string* error);

  // The crisp output for input z (clamped to the input range; NaN gives the midpoint).
  // Allocates nothing.
  double evaluate(double z) const;

  // The clip level of each output set for input z (max over the rules that conclude it).
  void output_strengths(double z, std::array<double, kMaxSets>& strengths) const;
  // The aggregated membership at y for input z: what evaluate() integrates (tests use it for
  // brute-force integration).
  double aggregated(double z, double y) const;

  std::span<const Trapezoid> inputs() const { return {inputs_.data(), static_cast<std::size_t>(n_in_)}; }
  std::span<const Trapezoid> outputs() const { return {outputs_.data(), static_cast<std::size_t>(n_out_)}; }
  std::span<const Rule> rules() const { return {rules_.data(), static_cast<std::size_t>(n_rules_)}; }
  Range input_range() const { return in_range_; }
  Range output_range() const { return out_range_; }
  double fallback() const { return 0.5 * (out_range_.lo + out_range_.hi); }

 private:
  double clamp_input(double z) const;

  std::array<Trapezoid, kMaxSets> inputs_{}, outputs_{};
  std::array<Rule, kMaxRules> rules_{};
  int n_in_ = 0, n_out_ = 0, n_rules_ = 0;
  Range in_range_{}, out_range_{};
};

// The four sets Zero, Small, Medium, Large of smfc.md on [0, 1] from breakpoints 0 < b1 < b2 < 1:
// Zero = (0, 0, b1), Small = (0, b1, b2), Medium = (b1, b2, 1), Large = (b2, 1, 1).
std::array<Trapezoid, 4> four_set_partition(double b1, double b2);
inline constexpr std::array<const char*, 4> kFourSetNames = {"Zero", "Small", "Medium", "Large"};

}  // namespace pneuforce::controller::fuzzy
