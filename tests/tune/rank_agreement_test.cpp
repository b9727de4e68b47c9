// The model-against-rig check (rank_agreement.hpp): pairs ordered alike or opposite, pairs the
// rig cannot tell apart, the model scores the same or a cost is missing left out, and each side's
// lowest.
#include <gtest/gtest.h>

#include <cmath>

#include "pneuforce/tune/rank_agreement.hpp"

namespace pneuforce::tune {
namespace {

TEST(RankAgreement, CountsPairsAndLeavesOutTiesAndMissingCosts) {
  // Rig: 80 < 90 < 100 (and 100.01, a tie with 100); the model agrees except on 1 and 3.
  const std::vector<double> model = {0.50, 0.45, 0.60, 0.40};
  const std::vector<double> rig = {90.0, 80.0, 100.0, 100.01};
  const RankAgreement a = rank_agreement(model, rig);
  EXPECT_EQ(a.alike, 3);     // (0,1), (0,2), (1,2)
  EXPECT_EQ(a.opposite, 2);  // (0,3), (1,3): the model puts 3 lowest, the rig highest
  EXPECT_EQ(a.left_out, 1);  // (2,3): within 0.05 N s on the rig
  EXPECT_EQ(a.model_lowest, 3u);
  EXPECT_EQ(a.rig_lowest, 1u);

  // A missing cost and equal model costs are no evidence either way.
  const RankAgreement b = rank_agreement({0.40, 0.45, NAN, 0.45}, {90.0, 80.0, 70.0, 85.0});
  EXPECT_EQ(b.alike, 0);
  EXPECT_EQ(b.opposite, 2);  // (0,1), (0,3): the model puts 0 lower, the rig higher
  EXPECT_EQ(b.left_out, 4);  // the three pairs with the NaN, and (1,3) at 0.45 each
  EXPECT_EQ(b.model_lowest, 0u);
  EXPECT_EQ(b.rig_lowest, 2u);
}

}  // namespace
}  // namespace pneuforce::tune
