#pragma once
// The metrics of docs/scenarios.md, accumulated sample by sample without allocating. The error is
// e_k = Fr(t_k) - F(t_k) at the start of each control period k; integrals are sums e_k*T.
#include <string>
#include <utility>
#include <vector>

namespace pneuforce::sim {

struct Metrics {
  double rmse_n = 0.0;
  double rmse_pct = 0.0;
  double iae_ns = 0.0;
  double ise_n2s = 0.0;
  double itae_ns2 = 0.0;
  double max_abs_n = 0.0;
  double tv_per_s = 0.0;
  double air_g = 0.0;

  // Key/value pairs in the spec's order, for tables, JSON and the database.
  std::vector<std::pair<std::string, double>> items() const;
  static const std::vector<std::string>& keys();
};

class MetricsAccumulator {
 public:
  explicit MetricsAccumulator(double period_s) : period_s_(period_s) {}
  void add(double t, double reference_n, double force_n, double u1, double u2);
  // air_kg: supply air used over the run (NaN or negative when unknown: air_g is then 0).
  Metrics finish(double air_kg) const;
  long long samples() const { return count_; }

 private:
  double period_s_;
  long long count_ = 0;
  double sum_sq_ = 0.0, sum_abs_ = 0.0, sum_t_abs_ = 0.0, max_abs_ = 0.0;
  double ref_min_ = 0.0, ref_max_ = 0.0;
  double tv_ = 0.0, last_u1_ = 0.0, last_u2_ = 0.0;
};

}  // namespace pneuforce::sim
