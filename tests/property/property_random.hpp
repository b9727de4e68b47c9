#pragma once
// Seeded random draws for the property tests. plant::NormalSource (xoshiro256**) gives the same
// sequence on every platform, so a failing case is named by its seed and index alone.
#include <cmath>
#include <cstdint>

#include "pneuforce/plant/simulated_rig.hpp"

namespace pneuforce::property {

class Draw {
 public:
  explicit Draw(std::uint64_t seed) : source_(seed) {}
  double uniform(double lo, double hi) { return lo + (hi - lo) * source_.uniform(); }
  // Log-uniform for quantities that span decades (conductances, stiffness); lo > 0.
  double log_uniform(double lo, double hi) { return std::exp(uniform(std::log(lo), std::log(hi))); }
  int integer(int lo, int hi) {  // in [lo, hi]
    const int n = hi - lo + 1;
    const int k = static_cast<int>(source_.uniform() * n);
    return lo + (k < n ? k : n - 1);
  }
  bool chance(double p) { return source_.uniform() < p; }
  double normal() { return source_.normal(); }

 private:
  plant::NormalSource source_;
};

// The seed every property test starts from; a failure message names the case index too.
inline constexpr std::uint64_t kPropertySeed = 20261213;

}  // namespace pneuforce::property
