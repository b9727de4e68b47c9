#include "pneuforce/tune/rank_agreement.hpp"

#include <algorithm>
#include <cmath>

namespace pneuforce::tune {

namespace {

std::size_t lowest_finite(const std::vector<double>& v, std::size_t n) {
  std::size_t best = RankAgreement::npos;
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(v[i]) && (best == RankAgreement::npos || v[i] < v[best])) best = i;
  return best;
}

}  // namespace

RankAgreement rank_agreement(const std::vector<double>& model, const std::vector<double>& rig, double rig_tie_ns) {
  RankAgreement out;
  const std::size_t n = std::min(model.size(), rig.size());
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const double dm = model[i] - model[j], dr = rig[i] - rig[j];
      if (!std::isfinite(dm) || !std::isfinite(dr) || std::fabs(dr) < rig_tie_ns || dm == 0.0)
        ++out.left_out;
      else
        ++((dm < 0.0) == (dr < 0.0) ? out.alike : out.opposite);
    }
  out.model_lowest = lowest_finite(model, n);
  out.rig_lowest = lowest_finite(rig, n);
  return out;
}

}  // namespace pneuforce::tune
