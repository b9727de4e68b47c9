#include "pneuforce/sim/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace pneuforce::sim {

const std::vector<std::string>& Metrics::keys() {
  static const std::vector<std::string> k = {"rmse_n",   "rmse_pct",  "iae_ns",   "ise_n2s",
                                             "itae_ns2", "max_abs_n", "tv_per_s", "air_g"};
  return k;
}

std::vector<std::pair<std::string, double>> Metrics::items() const {
  return {{"rmse_n", rmse_n},     {"rmse_pct", rmse_pct},   {"iae_ns", iae_ns},     {"ise_n2s", ise_n2s},
          {"itae_ns2", itae_ns2}, {"max_abs_n", max_abs_n}, {"tv_per_s", tv_per_s}, {"air_g", air_g}};
}

void MetricsAccumulator::add(double t, double reference_n, double force_n, double u1, double u2) {
  const double e = reference_n - force_n;
  const double a = std::abs(e);
  sum_sq_ += e * e;
  sum_abs_ += a;
  sum_t_abs_ += t * a;
  // NaN must not hide behind max(): a non-finite error makes max_abs non-finite.
  max_abs_ = (a > max_abs_ || std::isnan(a)) ? a : max_abs_;
  if (count_ == 0) {
    ref_min_ = ref_max_ = reference_n;
  } else {
    ref_min_ = std::min(ref_min_, reference_n);
    ref_max_ = std::max(ref_max_, reference_n);
    tv_ += std::abs(u1 - last_u1_) + std::abs(u2 - last_u2_);
  }
  last_u1_ = u1;
  last_u2_ = u2;
  ++count_;
}

Metrics MetricsAccumulator::finish(double air_kg) const {
  Metrics m;
  if (count_ == 0) return m;
  const double n = static_cast<double>(count_);
  const double duration = n * period_s_;
  m.rmse_n = std::sqrt(sum_sq_ / n);
  const double half_range = 0.5 * (ref_max_ - ref_min_);
  m.rmse_pct = half_range > 0.0 ? 100.0 * m.rmse_n / half_range : 0.0;
  m.iae_ns = sum_abs_ * period_s_;
  m.ise_n2s = sum_sq_ * period_s_;
  m.itae_ns2 = sum_t_abs_ * period_s_;
  m.max_abs_n = max_abs_;
  m.tv_per_s = tv_ / duration;
  m.air_g = (std::isfinite(air_kg) && air_kg >= 0.0) ? 1000.0 * air_kg : 0.0;
  return m;
}

}  // namespace pneuforce::sim
