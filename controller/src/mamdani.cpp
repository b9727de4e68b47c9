#include "pneuforce/controller/mamdani.hpp"

#include <algorithm>
#include <cmath>

namespace pneuforce::controller::fuzzy {

namespace {

bool refuse(std::string* error, const std::string& why) {
  if (error) *error = why;
  return false;
}

using Clipped = detail::ClippedSet;

// 2*area and 6*moment of the polyline (a, 0) - (b, h) - (c, h) - (d, 0).
inline void add_trapezoid(double a, double b, double c, double d, double h, double& area, double& moment);

double inverse_width(double lo, double hi) { return hi > lo ? 1.0 / (hi - lo) : 0.0; }

// Integral of a linear function from (y0, v0) to (y1, v1): twice the area and six times the
// first moment (the constant factors are divided out once, at the end).
inline void add_segment(double y0, double v0, double y1, double v1, double& area, double& moment) {
  const double h = y1 - y0;
  area += h * (v0 + v1);
  moment += h * (y0 * (2.0 * v0 + v1) + y1 * (v0 + 2.0 * v1));  // six times the moment
}

// Integrates the upper envelope of n lines over [p, q], each line given by its values at p
// and q. From the line on top at p, follow the earliest crossing by a steeper line.
void integrate_envelope(double p, double q, const double* vp, const double* vq, int n, double& area, double& moment) {
  int cur = 0;
  for (int j = 1; j < n; ++j) {
    const double dj = vq[j] - vp[j], dc = vq[cur] - vp[cur];
    if (vp[j] > vp[cur] || (vp[j] == vp[cur] && dj > dc)) cur = j;
  }
  double u0 = 0.0;  // position in [0, 1] along [p, q]
  for (int guard = 0; guard <= n; ++guard) {
    const double slope_cur = vq[cur] - vp[cur];
    double u_next = 1.0;
    int next = -1;
    for (int j = 0; j < n; ++j) {
      const double slope_j = vq[j] - vp[j];
      if (j == cur || slope_j <= slope_cur) continue;
      const double u = (vp[cur] - vp[j]) / (slope_j - slope_cur);
      if (u > u0 && (u < u_next || (u == u_next && next >= 0 && slope_j > vq[next] - vp[next]))) {
        u_next = u;
        next = j;
      }
    }
    const double y0 = p + u0 * (q - p), y1 = next < 0 ? q : p + u_next * (q - p);
    add_segment(y0, vp[cur] + u0 * slope_cur, y1, vp[cur] + (next < 0 ? 1.0 : u_next) * slope_cur, area, moment);
    if (next < 0) return;
    cur = next;
    u0 = u_next;
  }
}

inline void add_trapezoid(double a, double b, double c, double d, double h, double& area, double& moment) {
  add_segment(a, 0.0, b, h, area, moment);
  add_segment(b, h, c, h, area, moment);
  add_segment(c, h, d, 0.0, area, moment);
}

inline void add_clipped(const Clipped& s, double& area, double& moment) {
  add_trapezoid(s.a, s.b_clip, s.c_clip, s.d, s.w, area, moment);
}

// Two clipped sets that overlap only where the left one falls and the right one rises (every
// pair of neighbours of a partition): max(f, g) = f + g - min(f, g), and on the overlap
// min(f, g) = min(w_f, w_g, F, G) with F, G the unclipped edges, a triangle clipped flat.
// False when the sets are not in that position (the sweep handles them).
bool integrate_pair(const Clipped& s0, const Clipped& s1, double& area, double& moment) {
  const bool first_left = s0.a < s1.a || (s0.a == s1.a && s0.d <= s1.d);
  const Clipped& f = first_left ? s0 : s1;
  const Clipped& g = first_left ? s1 : s0;
  if (!(f.c <= g.a && g.b >= f.d)) return false;
  add_clipped(f, area, moment);
  add_clipped(g, area, moment);
  if (!(g.a < f.d)) return true;                    // disjoint supports
  const double fall = f.d - f.c, rise = g.b - g.a;  // both > 0 here
  const double apex = (f.d - g.a) / (fall + rise);
  const double h = std::min(std::min(f.w, g.w), apex);
  double a_min = 0.0, m_min = 0.0;
  add_trapezoid(g.a, g.a + h * rise, f.d - h * fall, f.d, h, a_min, m_min);
  area -= a_min;
  moment -= m_min;
  return true;
}

// The general case: every corner and clip point is a breakpoint; between two breakpoints each
// set is linear and the upper envelope (with its crossings) is integrated exactly.
void integrate_by_sweep(const Clipped* active, int n, double lo, double hi, double& area, double& moment) {
  std::array<double, 4 * kMaxSets + 2> breaks;
  int nb = 0;
  breaks[nb++] = lo;
  breaks[nb++] = hi;
  for (int j = 0; j < n; ++j) {
    for (double y : {active[j].a, active[j].b_clip, active[j].c_clip, active[j].d}) {
      if (!(y > lo && y < hi)) continue;
      int k = nb++;  // insertion sort: a few corners, mostly in order already
      for (; k > 0 && breaks[k - 1] > y; --k) breaks[k] = breaks[k - 1];
      breaks[k] = y;
    }
  }
  std::array<double, kMaxSets> vp, vq;
  for (int k = 0; k + 1 < nb; ++k) {
    const double p = breaks[k], q = breaks[k + 1];
    if (!(q > p)) continue;
    const double m = 0.5 * (p + q);
    bool any = false;
    for (int j = 0; j < n; ++j) {
      vp[j] = active[j].piece_value(m, p);
      vq[j] = active[j].piece_value(m, q);
      any = any || vp[j] > 0.0 || vq[j] > 0.0;
    }
    if (!any) continue;
    if (n == 1) {
      add_segment(p, vp[0], q, vq[0], area, moment);
    } else {
      integrate_envelope(p, q, vp.data(), vq.data(), n, area, moment);
    }
  }
}

}  // namespace

bool Trapezoid::IsValid(std::string* error) const {
  if (!(std::isfinite(a) && std::isfinite(b) && std::isfinite(c) && std::isfinite(d)))
    return refuse(error, "set corners must be finite");
  if (!(a <= b && b <= c && c <= d)) return refuse(error, "set corners must satisfy a <= b <= c <= d");
  return true;
}

bool MamdaniSiso::configure(std::span<const Trapezoid> inputs, std::span<const Trapezoid> outputs,
                            std::span<const Rule> rules, Range input_range, Range output_range, std::string* error) {
  if (inputs.empty() || inputs.size() > kMaxSets || outputs.empty() || outputs.size() > kMaxSets)
    return refuse(error, "between 1 and " + std::to_string(kMaxSets) + " sets per variable");
  if (rules.empty() || rules.size() > kMaxRules)
    return refuse(error, "between 1 and " + std::to_string(kMaxRules) + " rules");
  for (const auto& set : inputs)
    if (!set.IsValid(error)) return false;
  for (const auto& set : outputs)
    if (!set.IsValid(error)) return false;
  // Memberships multiply by the inverse edge widths: an edge too narrow to invert (below
  // ~5.6e-309) would give memberships of inf (found by fuzz_fuzzy_export).
  for (std::span<const Trapezoid> sets : {inputs, outputs})
    for (const auto& t : sets)
      if ((t.b > t.a && !std::isfinite(1.0 / (t.b - t.a))) || (t.d > t.c && !std::isfinite(1.0 / (t.d - t.c))))
        return refuse(error, "a set edge is too narrow to invert (width below 1e-308)");
  for (const auto& r : rules) {
    if (r.input_set < 0 || r.input_set >= static_cast<int>(inputs.size()) || r.output_set < 0 ||
        r.output_set >= static_cast<int>(outputs.size()))
      return refuse(error, "rule refers to a set that does not exist");
  }
  for (const Range& r : {input_range, output_range})
    if (!(std::isfinite(r.lo) && std::isfinite(r.hi) && r.lo < r.hi))
      return refuse(error, "a range must be finite with lo < hi");
  std::copy(inputs.begin(), inputs.end(), inputs_.begin());
  std::copy(outputs.begin(), outputs.end(), outputs_.begin());
  std::copy(rules.begin(), rules.end(), rules_.begin());
  n_in_ = static_cast<int>(inputs.size());
  n_out_ = static_cast<int>(outputs.size());
  n_rules_ = static_cast<int>(rules.size());
  in_range_ = input_range;
  out_range_ = output_range;
  for (int i = 0; i < n_in_; ++i) {
    in_inv_rise_[i] = inverse_width(inputs_[i].a, inputs_[i].b);
    in_inv_fall_[i] = inverse_width(inputs_[i].c, inputs_[i].d);
  }
  for (int o = 0; o < n_out_; ++o) {
    out_inv_rise_[o] = inverse_width(outputs_[o].a, outputs_[o].b);
    out_inv_fall_[o] = inverse_width(outputs_[o].c, outputs_[o].d);
    out_rise_width_[o] = outputs_[o].b - outputs_[o].a;
    out_fall_width_[o] = outputs_[o].d - outputs_[o].c;
    out_width_[o] = outputs_[o].d - outputs_[o].a;
  }
  identity_ = n_rules_ == n_in_ && n_out_ == n_in_;
  for (int r = 0; r < n_rules_ && identity_; ++r) identity_ = rules_[r].input_set == r && rules_[r].output_set == r;
  for (int o = 0; o < n_out_ && identity_; ++o)
    identity_ = outputs_[o].a >= out_range_.lo && outputs_[o].d <= out_range_.hi && outputs_[o].d > out_range_.lo &&
                outputs_[o].a < out_range_.hi;  // inside the range, and not skipped as wholly outside
  for (int o = 0; o + 1 < n_out_; ++o) {
    // integrate_pair()'s decisions and differences, which depend on the corners alone.
    const Trapezoid& s0 = outputs_[o];
    const Trapezoid& s1 = outputs_[o + 1];
    const bool first_left = s0.a < s1.a || (s0.a == s1.a && s0.d <= s1.d);
    NeighbourPair& pair = pairs_[o];
    pair.f = first_left ? o : o + 1;
    pair.g = first_left ? o + 1 : o;
    const Trapezoid& f = outputs_[pair.f];
    const Trapezoid& g = outputs_[pair.g];
    pair.closed_form = f.c <= g.a && g.b >= f.d;
    pair.disjoint = !(g.a < f.d);
    if (pair.closed_form && !pair.disjoint) {
      pair.fall = f.d - f.c;
      pair.rise = g.b - g.a;
      pair.overlap = f.d - g.a;
      pair.apex = pair.overlap / (pair.fall + pair.rise);
    }
  }
  return true;
}

namespace {
// Twice the area and six times the moment of the trapezoid (a, 0) - (a + B, w) - (a + C, w) -
// (a + D, 0), B <= C <= D: the polyline's integrals (add_trapezoid) in closed form, taken about
// a so that no term cancels (every one is >= 0), then moved to the origin.
inline void trapezoid_integrals(double a, double B, double C, double D, double w, double& twice_area,
                                double& six_moment) {
  twice_area = w * ((D - B) + C);
  six_moment = w * ((D * D + D * C) + (C * C - B * B)) + (3.0 * a) * twice_area;
}
}  // namespace

bool MamdaniSiso::evaluate_identity(double z, double* y) const {
  z = clamp_input(z);
  int fired[2] = {0, 0};
  double w[2] = {0.0, 0.0};
  int n = 0;
  for (int i = 0; i < n_in_; ++i) {
    const double mu = input_membership(i, z);
    if (!(mu > 0.0)) continue;
    if (n == 2) return false;
    fired[n] = i;
    w[n++] = mu;
  }
  if (n == 0) {
    *y = fallback();
    return true;
  }
  // The clipped set o is the trapezoid a, a + w (b - a), d - w (d - c), d of height w.
  auto clipped = [this](int o, double strength, double& twice_area, double& six_moment) {
    const Trapezoid& t = outputs_[o];
    trapezoid_integrals(t.a, strength * out_rise_width_[o], out_width_[o] - strength * out_fall_width_[o],
                        out_width_[o], strength, twice_area, six_moment);
  };
  double area = 0.0, moment = 0.0;
  if (n == 1) {
    clipped(fired[0], w[0], area, moment);
  } else {
    if (fired[1] != fired[0] + 1) return false;
    const NeighbourPair& pair = pairs_[fired[0]];
    if (!pair.closed_form) return false;
    // integrate_pair(): f plus g minus the overlap min(f, g), the triangle under f's falling
    // and g's rising edge clipped at h.
    const bool f_first = pair.f == fired[0];
    const double wf = f_first ? w[0] : w[1], wg = f_first ? w[1] : w[0];
    double area_f, moment_f, area_g, moment_g;
    clipped(pair.f, wf, area_f, moment_f);
    clipped(pair.g, wg, area_g, moment_g);
    area = area_f + area_g;
    moment = moment_f + moment_g;
    if (!pair.disjoint) {
      const double h = std::min(std::min(wf, wg), pair.apex);
      double a_min, m_min;
      trapezoid_integrals(outputs_[pair.g].a, h * pair.rise, pair.overlap - h * pair.fall, pair.overlap, h, a_min,
                          m_min);
      area -= a_min;
      moment -= m_min;
    }
  }
  *y = centroid(area, moment);
  return true;
}

double MamdaniSiso::clamp_input(double z) const { return std::clamp(z, in_range_.lo, in_range_.hi); }

double MamdaniSiso::input_membership(int i, double z) const {
  const Trapezoid& t = inputs_[i];
  if (z < t.a || z > t.d) return 0.0;
  if (z < t.b) return (z - t.a) * in_inv_rise_[i];
  if (z <= t.c) return 1.0;
  return (t.d - z) * in_inv_fall_[i];
}

void MamdaniSiso::output_strengths(double z, std::array<double, kMaxSets>& strengths) const {
  z = clamp_input(z);
  std::array<double, kMaxSets> mu;
  for (int i = 0; i < n_in_; ++i) mu[i] = input_membership(i, z);
  strengths.fill(0.0);
  for (int r = 0; r < n_rules_; ++r)
    strengths[rules_[r].output_set] = std::max(strengths[rules_[r].output_set], mu[rules_[r].input_set]);
}

double MamdaniSiso::aggregated(double z, double y) const {
  std::array<double, kMaxSets> w;
  output_strengths(z, w);
  double mu = 0.0;
  for (int o = 0; o < n_out_; ++o) mu = std::max(mu, std::min(w[o], outputs_[o].membership(y)));
  return mu;
}

int MamdaniSiso::clipped_sets(double z, std::array<detail::ClippedSet, kMaxSets>& active) const {
  std::array<double, kMaxSets> w;
  output_strengths(z, w);
  int n = 0;
  for (int o = 0; o < n_out_; ++o) {
    if (!(w[o] > 0.0)) continue;
    const Trapezoid& t = outputs_[o];
    const Clipped c{t.a,
                    t.b,
                    t.c,
                    t.d,
                    t.a + w[o] * (t.b - t.a),
                    t.d - w[o] * (t.d - t.c),
                    w[o],
                    out_inv_rise_[o],
                    out_inv_fall_[o]};
    if (c.d <= out_range_.lo || c.a >= out_range_.hi) continue;  // wholly outside the range
    active[n++] = c;
  }
  return n;
}

double MamdaniSiso::centroid(double area, double moment) const {
  if (!(area > 0.0)) return fallback();
  return std::clamp(moment / (3.0 * area), out_range_.lo, out_range_.hi);  // (6*moment)/(3*(2*area))
}

double MamdaniSiso::evaluate(double z) const {
  if (std::isnan(z)) return fallback();
  if (double y; identity_ && evaluate_identity(z, &y)) return y;
  std::array<Clipped, kMaxSets> active;
  const int n = clipped_sets(z, active);
  if (n == 0) return fallback();
  const double lo = out_range_.lo, hi = out_range_.hi;
  bool inside = true;
  for (int j = 0; j < n; ++j) inside = inside && active[j].a >= lo && active[j].d <= hi;
  double area = 0.0, moment = 0.0;
  // One set, or two neighbours (what a partition ever fires), in closed form; else the sweep.
  if (inside && n == 1) {
    add_clipped(active[0], area, moment);
  } else if (!(inside && n == 2 && integrate_pair(active[0], active[1], area, moment))) {
    area = moment = 0.0;
    integrate_by_sweep(active.data(), n, lo, hi, area, moment);
  }
  return centroid(area, moment);
}

double MamdaniSiso::evaluate_by_sweep(double z) const {
  if (std::isnan(z)) return fallback();
  std::array<Clipped, kMaxSets> active;
  const int n = clipped_sets(z, active);
  double area = 0.0, moment = 0.0;
  integrate_by_sweep(active.data(), n, out_range_.lo, out_range_.hi, area, moment);
  return centroid(area, moment);
}

std::array<Trapezoid, 4> four_set_partition(double b1, double b2) {
  return {Trapezoid::triangle(0.0, 0.0, b1), Trapezoid::triangle(0.0, b1, b2), Trapezoid::triangle(b1, b2, 1.0),
          Trapezoid::triangle(b2, 1.0, 1.0)};
}

}  // namespace pneuforce::controller::fuzzy
