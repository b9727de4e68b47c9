#include "decimate.hpp"

#include <cmath>
#include <limits>

namespace pneuforce::reports {

Decimation plan_decimation(std::size_t rows, std::size_t max_points) {
  Decimation plan;
  plan.rows = rows;
  if (max_points < 2 || rows <= max_points) return plan;
  // rows > max_points >= 2 * buckets: every bucket holds at least two rows.
  plan.buckets = max_points / 2;
  return plan;
}

std::vector<double> decimate_min_max(const std::vector<double>& values, const Decimation& plan) {
  if (!plan.active() || values.size() != plan.rows) return values;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> out;
  out.reserve(plan.points());
  for (std::size_t b = 0; b < plan.buckets; ++b) {
    const std::size_t end = plan.begin(b + 1);
    std::size_t lo = end, hi = end;  // indices of the bucket's min and max (end = none yet)
    for (std::size_t k = plan.begin(b); k < end; ++k) {
      const double v = values[k];
      if (!std::isfinite(v)) continue;
      if (lo == end || v < values[lo]) lo = k;
      if (hi == end || v > values[hi]) hi = k;
    }
    if (lo == end) {
      out.push_back(nan);
      out.push_back(nan);
    } else if (lo <= hi) {
      out.push_back(values[lo]);
      out.push_back(values[hi]);
    } else {
      out.push_back(values[hi]);
      out.push_back(values[lo]);
    }
  }
  return out;
}

std::vector<double> decimate_time(const std::vector<double>& t, const Decimation& plan) {
  if (!plan.active() || t.size() != plan.rows) return t;
  std::vector<double> out;
  out.reserve(plan.points());
  for (std::size_t b = 0; b < plan.buckets; ++b) {
    out.push_back(t[plan.begin(b)]);
    out.push_back(t[plan.begin(b + 1) - 1]);
  }
  return out;
}

}  // namespace pneuforce::reports
