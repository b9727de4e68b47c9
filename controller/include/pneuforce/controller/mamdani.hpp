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

namespace detail {
// One output set clipped at its rule strength w: the trapezoid a, b', c', d of height w, where
// b' = a + w*(b - a) and c' = d - w*(d - c) are the clip points; edge slopes precomputed.
struct ClippedSet {
  double a, b, c, d;  // the set's own corners
  double b_clip, c_clip;
  double w;
  double inv_rise, inv_fall;
  // The value at y of the linear piece that holds m (an interval's midpoint): pieces meet at
  // corners only, so one piece covers a whole interval between breakpoints.
  double piece_value(double m, double y) const {
    if (m <= a || m >= d) return 0.0;
    if (m < b_clip) return (y - a) * inv_rise;
    if (m <= c_clip) return w;
    return (d - y) * inv_fall;
  }
};
}  // namespace detail

class MamdaniSiso {
 public:
  MamdaniSiso() = default;
  // Refuses (false, with the reason) too many sets or rules, invalid sets, rule indices out of
  // range and empty ranges. Everything that depends only on the configuration is kept here.
  bool configure(std::span<const Trapezoid> inputs, std::span<const Trapezoid> outputs, std::span<const Rule> rules,
                 Range input_range, Range output_range, std::string* error);

  // The crisp output for input z (clamped to the input range; NaN gives the midpoint).
  // Allocates nothing.
  double evaluate(double z) const;

  // The same by the general sweep alone, without the closed forms evaluate() uses for one set or
  // two neighbouring sets (tests compare the two).
  double evaluate_by_sweep(double z) const;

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
  // The clipped output sets that can contribute to the centroid; returns how many.
  int clipped_sets(double z, std::array<detail::ClippedSet, kMaxSets>& active) const;
  double centroid(double twice_area, double six_moment) const;
  // Membership with the precomputed inverse edge widths (no division on the hot path).
  double input_membership(int i, double z) const;
  // evaluate() for identity rules (rule i: input set i -> output set i, in order) with every
  // output set inside the output range: when at most two neighbouring sets fire (what a
  // partition ever does) the integrals of integrate_pair() in closed form on the
  // configuration's constants precomputed (the same centroid up to rounding); false (the
  // general path decides) otherwise.
  bool evaluate_identity(double z, double* y) const;

  // Config-only parts of integrate_pair() for output sets o and o + 1 (f: the left one, g: the
  // right one): computed by configure() with the same operations.
  struct NeighbourPair {
    int f = 0, g = 0;
    bool closed_form = false;  // the sets are in integrate_pair()'s position
    bool disjoint = false;     // supports that do not overlap
    double fall = 0.0, rise = 0.0, apex = 0.0;
    double overlap = 0.0;  // f.d - g.a
  };

  std::array<Trapezoid, kMaxSets> inputs_{}, outputs_{};
  // 1/(b - a) and 1/(d - c) of every set (0 for a vertical edge, which is never evaluated).
  std::array<double, kMaxSets> in_inv_rise_{}, in_inv_fall_{}, out_inv_rise_{}, out_inv_fall_{};
  // b - a, d - c and d - a of every output set.
  std::array<double, kMaxSets> out_rise_width_{}, out_fall_width_{}, out_width_{};
  std::array<NeighbourPair, kMaxSets - 1> pairs_{};
  bool identity_ = false;  // evaluate_identity() applies
  std::array<Rule, kMaxRules> rules_{};
  int n_in_ = 0, n_out_ = 0, n_rules_ = 0;
  Range in_range_{}, out_range_{};
};

// The four sets Zero, Small, Medium, Large of docs/controller.md on [0, 1] from breakpoints 0 < b1 < b2 < 1:
// Zero = (0, 0, b1), Small = (0, b1, b2), Medium = (b1, b2, 1), Large = (b2, 1, 1).
std::array<Trapezoid, 4> four_set_partition(double b1, double b2);
inline constexpr std::array<const char*, 4> kFourSetNames = {"Zero", "Small", "Medium", "Large"};

}  // namespace pneuforce::controller::fuzzy
