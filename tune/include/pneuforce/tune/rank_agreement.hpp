#pragma once
// Whether the tuning's own held-out costs (on the identified model) rank tuned controllers as
// their held-out sums on the rig do: what a user who has only the model and the tuning's report
// can trust (docs/tuning.md, "Where it stands"). tune_evidence and pneuforce demo print it.
#include <cstddef>
#include <vector>

namespace pneuforce::tune {

// Pairs the rig puts closer than this (N s of summed IAE) are not counted either way.
inline constexpr double kRigTieNs = 0.05;

struct RankAgreement {
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);
  int alike = 0, opposite = 0;  // pairs ordered alike and opposite by the model and the rig
  // Pairs the rig cannot tell apart (within rig_tie_ns), the model scores the same, or with a
  // cost that is not finite.
  int left_out = 0;
  std::size_t model_lowest = npos, rig_lowest = npos;  // index of the lowest finite cost on each
};

// model[i], rig[i]: candidate i's held-out cost on the model and summed IAE on the rig.
RankAgreement rank_agreement(const std::vector<double>& model, const std::vector<double>& rig,
                             double rig_tie_ns = kRigTieNs);

}  // namespace pneuforce::tune
