#include "pneuforce/controller/mamdani.hpp"

#include <algorithm>
#include <cmath>

namespace pneuforce::controller::fuzzy {

namespace {

bool refuse(std::string* error, const std::string& why) {
  if (error) *error = why;
  return false;
}

// One clipped output set: the trapezoid a, b', c', d of height w, where b' and c' are the clip
// points on the rising and falling edges.
struct Clipped {
  double a, b, c, d;     // the set's own corners
  double b_clip, c_clip;  // a + w*(b - a), d - w*(d - c)
  double w;
  // The value at y of the linear piece that holds the point m (an interval's midpoint): the
  // pieces meet at corners only, so one piece covers a whole interval between breakpoints.
  double piece_value(double m, double y) const {
    if (m <= a || m >= d) return 0.0;
    if (m < b_clip) return (y - a) / (b - a);
    if (m <= c_clip) return w;
    return (d - y) / (d - c);
  }
};

// Integral of a linear function from (y0, v0) to (y1, v1): area and first moment.
inline void add_segment(double y0, double v0, double y1, double v1, double& area, double& moment) {
  const double h = y1 - y0;
  area += 0.5 * h * (v0 + v1);
  moment += h * (y0 * (2.0 * v0 + v1) + y1 * (v0 + 2.0 * v1)) / 6.0;
}

// Integrates the upper envelope of n lines over [p, q], each line given by its values at p
// and q. From the line on top at p, follow the earliest crossing by a steeper line.
void integrate_envelope(double p, double q, const double* vp, const double* vq, int n,
                        double& area, double& moment) {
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
    add_segment(y0, vp[cur] + u0 * slope_cur, y1, vp[cur] + (next < 0 ? 1.0 : u_next) * slope_cur,
                area, moment);
    if (next < 0) return;
    cur = next;
    u0 = u_next;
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
                            std::span<const Rule> rules, Range input_range, Range output_range,
                            std::string* error) {
  if (inputs.empty() || inputs.size() > kMaxSets || outputs.empty() || outputs.size() > kMaxSets)
    return refuse(error, "between 1 and " + std::to_string(kMaxSets) + " sets per variable");
  if (rules.empty() || rules.size() > kMaxRules)
    return refuse(error, "between 1 and " + std::to_string(kMaxRules) + " rules");
  for (const auto& set : inputs)
    if (!set.IsValid(error)) return false;
  for (const auto& set : outputs)
    if (!set.IsValid(error)) return false;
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
  return true;
}

double MamdaniSiso::clamp_input(double z) const { return std::clamp(z, in_range_.lo, in_range_.hi); }

void MamdaniSiso::output_strengths(double z, std::array<double, kMaxSets>& strengths) const {
  z = clamp_input(z);
  std::array<double, kMaxSets> mu{};
  for (int i = 0; i < n_in_; ++i) mu[i] = inputs_[i].membership(z);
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

double MamdaniSiso::evaluate(double z) const {
  if (std::isnan(z)) return fallback();
  std::array<double, kMaxSets> w;
  output_strengths(z, w);

  std::array<Clipped, kMaxSets> active;
  int n = 0;
  std::array<double, 4 * kMaxSets + 2> breaks;
  int nb = 0;
  const double lo = out_range_.lo, hi = out_range_.hi;
  breaks[nb++] = lo;
  breaks[nb++] = hi;
  for (int o = 0; o < n_out_; ++o) {
    if (!(w[o] > 0.0)) continue;
    const Trapezoid& t = outputs_[o];
    const Clipped c{t.a, t.b, t.c, t.d, t.a + w[o] * (t.b - t.a), t.d - w[o] * (t.d - t.c), w[o]};
    if (c.d <= lo || c.a >= hi) continue;  // wholly outside the range that is integrated
    active[n++] = c;
    for (double y : {c.a, c.b_clip, c.c_clip, c.d})
      if (y > lo && y < hi) breaks[nb++] = y;
  }
  if (n == 0) return fallback();
  std::sort(breaks.begin(), breaks.begin() + nb);

  double area = 0.0, moment = 0.0;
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
  if (!(area > 0.0)) return fallback();
  return std::clamp(moment / area, lo, hi);
}

std::array<Trapezoid, 4> four_set_partition(double b1, double b2) {
  return {Trapezoid::triangle(0.0, 0.0, b1), Trapezoid::triangle(0.0, b1, b2),
          Trapezoid::triangle(b1, b2, 1.0), Trapezoid::triangle(b2, 1.0, 1.0)};
}

}  // namespace pneuforce::controller::fuzzy
