// Display decimation: every bucket keeps its minimum and maximum in the order they occur, the
// time axis keeps each bucket's first and last time, short traces go in whole.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "../../reports/src/decimate.hpp"

namespace pneuforce::reports {
namespace {

TEST(Decimate, ShortTracesAreKeptWhole) {
  const std::vector<double> v = {3.0, 1.0, 2.0};
  const Decimation plan = plan_decimation(v.size(), 4);
  EXPECT_FALSE(plan.active());
  EXPECT_EQ(decimate_min_max(v, plan), v);
  EXPECT_EQ(decimate_time(v, plan), v);
  EXPECT_EQ(plan.points(), 3u);
}

TEST(Decimate, EveryBucketKeepsItsMinimumAndMaximumInOrder) {
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (std::size_t rows : {1001u, 10001u, 12345u}) {
    for (std::size_t max_points : {10u, 400u, 1000u}) {
      std::vector<double> v(rows), t(rows);
      for (std::size_t k = 0; k < rows; ++k) {
        t[k] = 0.001 * static_cast<double>(k);
        v[k] = 100.0 * std::sin(0.01 * static_cast<double>(k)) + noise(rng);
      }
      const Decimation plan = plan_decimation(rows, max_points);
      ASSERT_TRUE(plan.active());
      EXPECT_EQ(plan.buckets, max_points / 2);
      const auto out = decimate_min_max(v, plan);
      const auto tt = decimate_time(t, plan);
      ASSERT_EQ(out.size(), plan.points());
      ASSERT_EQ(tt.size(), plan.points());
      EXPECT_LE(out.size(), max_points);
      std::size_t covered = 0;
      for (std::size_t b = 0; b < plan.buckets; ++b) {
        const std::size_t begin = plan.begin(b), end = plan.begin(b + 1);
        ASSERT_GE(end - begin, 2u);
        covered += end - begin;
        const auto first = v.begin() + static_cast<std::ptrdiff_t>(begin), last = v.begin() + static_cast<std::ptrdiff_t>(end);
        const auto lo = std::min_element(first, last), hi = std::max_element(first, last);
        const double a = out[2 * b], c = out[2 * b + 1];
        EXPECT_EQ(std::min(a, c), *lo) << "bucket " << b;
        EXPECT_EQ(std::max(a, c), *hi) << "bucket " << b;
        // The one that occurs first is drawn first, so a rising edge stays a rising edge.
        EXPECT_EQ(a, lo < hi ? *lo : *hi) << "bucket " << b;
        EXPECT_EQ(tt[2 * b], t[begin]);
        EXPECT_EQ(tt[2 * b + 1], t[end - 1]);
      }
      EXPECT_EQ(covered, rows);  // the buckets tile the trace
    }
  }
}

TEST(Decimate, ASingleSampleSpikeSurvives) {
  std::vector<double> v(100000, 0.0);
  v[54321] = 250.0;   // one sample, the kind of peak every-n-th thinning drops
  v[77777] = -80.0;
  const Decimation plan = plan_decimation(v.size(), 2400);
  const auto out = decimate_min_max(v, plan);
  EXPECT_EQ(*std::max_element(out.begin(), out.end()), 250.0);
  EXPECT_EQ(*std::min_element(out.begin(), out.end()), -80.0);
  // Thinning to the same number of points would have lost both.
  bool thinned_has_spike = false;
  const std::size_t stride = (v.size() + 2399) / 2400;
  for (std::size_t k = 0; k < v.size(); k += stride) thinned_has_spike = thinned_has_spike || v[k] != 0.0;
  EXPECT_FALSE(thinned_has_spike);
}

TEST(Decimate, GapsStayGapsAndFiniteValuesWin) {
  const double nan = std::nan("");
  std::vector<double> v = {nan, nan, nan, nan, 1.0, nan, 5.0, 2.0};
  const Decimation plan = plan_decimation(v.size(), 4);  // 2 buckets of 4
  ASSERT_EQ(plan.buckets, 2u);
  const auto out = decimate_min_max(v, plan);
  ASSERT_EQ(out.size(), 4u);
  EXPECT_TRUE(std::isnan(out[0]) && std::isnan(out[1]));  // nothing finite: a gap
  EXPECT_EQ(out[2], 1.0);
  EXPECT_EQ(out[3], 5.0);
}

}  // namespace
}  // namespace pneuforce::reports
