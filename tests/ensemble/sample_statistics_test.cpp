// The ensemble's statistics against closed forms: the quantiles of 1, 2, …, 21 by linear interpolation between order
// statistics, the sample standard deviation with n − 1, Sturges' bin count, and NumPy's conventions at the edges
// (equal values, the last bin closed). The CLI test compares the same numbers with NumPy on a real Monte Carlo.
#include "emff/ensemble/sample_statistics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace emff::ensemble {
namespace {

TEST(SampleStatistics, QuantilesInterpolateBetweenOrderStatistics) {
  std::vector<double> v;
  for (int k = 21; k >= 1; --k) v.push_back(k);  // unsorted on purpose
  const SampleStatistics s = sample_statistics(v);
  EXPECT_EQ(s.count, 21);
  EXPECT_DOUBLE_EQ(s.mean, 11.0);
  EXPECT_DOUBLE_EQ(s.q05, 2.0);   // 1 + 20 × 0.05
  EXPECT_DOUBLE_EQ(s.q50, 11.0);  // the median
  EXPECT_DOUBLE_EQ(s.q95, 20.0);
  EXPECT_DOUBLE_EQ(s.min, 1.0);
  EXPECT_DOUBLE_EQ(s.max, 21.0);
  // Σ (k − 11)² over k = 1 … 21 is 2 × Σ j² (j = 1 … 10) = 770; / (n − 1) = 38.5.
  EXPECT_NEAR(s.standard_deviation, std::sqrt(38.5), 1e-14);
  // Between order statistics: the 0.3-quantile of {0, 10} is 3.
  EXPECT_DOUBLE_EQ(quantile_of_sorted({0.0, 10.0}, 0.3), 3.0);
}

TEST(SampleStatistics, NonFiniteValuesAreLeftOutAndNoneGiveZeros) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const SampleStatistics s = sample_statistics({1.0, nan, 3.0, inf});
  EXPECT_EQ(s.count, 2);
  EXPECT_DOUBLE_EQ(s.mean, 2.0);
  EXPECT_EQ(sample_statistics({nan}).count, 0);
  EXPECT_TRUE(data_bin_edges({nan}).empty());
  EXPECT_EQ(sample_statistics({5.0}).standard_deviation, 0.0);
}

TEST(SampleStatistics, BinsAreSturgesOverTheDataAndTheLastBinIsClosed) {
  // 100 values 0, 1, …, 99: ⌈log2 100⌉ + 1 = 8 bins over [0, 99] (what numpy.histogram(bins="sturges") gives).
  std::vector<double> v;
  for (int k = 0; k < 100; ++k) v.push_back(k);
  const std::vector<double> edges = data_bin_edges(v);
  ASSERT_EQ(edges.size(), 9U);
  EXPECT_DOUBLE_EQ(edges.front(), 0.0);
  EXPECT_DOUBLE_EQ(edges.back(), 99.0);
  const std::vector<long> counts = bin_counts(v, edges);
  long total = 0;
  for (long c : counts) total += c;
  EXPECT_EQ(total, 100);          // 99 falls in the last bin, closed on the right
  EXPECT_EQ(counts.front(), 13);  // 0 … 12 below 99/8 = 12.375
  // A narrow spread far from zero gets bins across it, not one bin from 0 (the settling times' old histogram).
  const std::vector<double> narrow = data_bin_edges({7000.0, 7001.0, 7002.5, 7003.0});
  EXPECT_DOUBLE_EQ(narrow.front(), 7000.0);
  EXPECT_EQ(narrow.size(), 4U);  // ⌈log2 4⌉ + 1 = 3 bins
  // Equal values: one bin of width 1 about them.
  const std::vector<double> equal = data_bin_edges({2.0, 2.0, 2.0});
  ASSERT_EQ(equal.size(), 2U);
  EXPECT_DOUBLE_EQ(equal.front(), 1.5);
  EXPECT_DOUBLE_EQ(equal.back(), 2.5);
  EXPECT_EQ(bin_counts({2.0, 2.0, 2.0}, equal).front(), 3);
}

}  // namespace
}  // namespace emff::ensemble
