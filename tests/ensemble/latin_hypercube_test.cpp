// Latin hypercube sampling: each permutation is a bijection, each dispersion's draws fill every one of its strata
// once, the inverse normal CDF inverts std::erfc's Φ and gives SciPy's quantiles, and a stratified mean converges
// faster than an independent one (its error against the closed-form mean, over many seeds).
#include "emff/ensemble/latin_hypercube.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "emff/ensemble/dispersion.hpp"

namespace emff::ensemble {
namespace {

double phi(double x) { return 0.5 * std::erfc(-x / std::numbers::sqrt2); }

TEST(LatinHypercube, EachPermutationIsABijectionOfItsIndices) {
  for (long n : {1L, 2L, 3L, 7L, 64L, 100L, 1000L, 4097L}) {
    for (std::uint64_t stream : {0ULL, 5ULL}) {
      std::vector<int> hits(static_cast<std::size_t>(n), 0);
      for (long i = 0; i < n; ++i) ++hits[static_cast<std::size_t>(stratum_permutation(11, stream, n, i))];
      EXPECT_TRUE(std::all_of(hits.begin(), hits.end(), [](int h) { return h == 1; })) << n;
    }
  }
  // Another key is another permutation.
  int same = 0;
  for (long i = 0; i < 1000; ++i) same += stratum_permutation(11, 0, 1000, i) == stratum_permutation(12, 0, 1000, i);
  EXPECT_LT(same, 20);
  EXPECT_THROW((void)stratum_permutation(1, 0, 10, 10), std::invalid_argument);
}

TEST(LatinHypercube, TheInverseNormalInvertsPhiAndGivesSciPysQuantiles) {
  for (double p = 1e-12; p < 1.0; p = p < 0.01 ? p * 3.0 : p + 0.0137) {
    const double x = inverse_standard_normal(p);
    EXPECT_NEAR(phi(x), p, 4e-16 * std::max(p, 1e-300) + 1e-17) << p;
  }
  // scipy.stats.norm.ppf (SciPy 1.10): the 97.5 % quantile (the 1.96 of every 95 % interval), 1 − 1e-6, and 1e-10.
  EXPECT_NEAR(inverse_standard_normal(0.975), 1.959963984540054, 1e-15);
  EXPECT_NEAR(inverse_standard_normal(1.0 - 1e-6), 4.753424308817087, 1e-12);
  EXPECT_NEAR(inverse_standard_normal(1e-10), -6.361340902404056, 1e-12);
  EXPECT_THROW((void)inverse_standard_normal(0.0), std::invalid_argument);
}

TEST(LatinHypercube, EveryDispersionFillsEachOfItsStrataOnce) {
  MonteCarloSpec spec;
  spec.sampling = io::Sampling::kLatinHypercube;
  Dispersion uniform;
  uniform.key = "a";
  uniform.distribution = Distribution::kUniform;
  uniform.low = -2.0;
  uniform.high = 6.0;
  Dispersion normal;
  normal.key = "b";
  normal.mean = 10.0;
  normal.sigma = 0.5;
  normal.truncate_sigma = 3.0;
  spec.dispersions = {uniform, normal};
  const long n = 250;
  std::vector<int> strata_a(n, 0), strata_b(n, 0);
  const double lower = phi(-3.0), upper = phi(3.0);
  for (long i = 0; i < n; ++i) {
    const std::vector<double> v = draw_sample(spec, 3, i, n);
    // Back to the probability of each value under its own distribution: the stratum is its n-th.
    const double pa = (v[0] + 2.0) / 8.0, pb = (phi((v[1] - 10.0) / 0.5) - lower) / (upper - lower);
    ++strata_a[static_cast<std::size_t>(std::min(n - 1, static_cast<long>(pa * n)))];
    ++strata_b[static_cast<std::size_t>(std::min(n - 1, static_cast<long>(pb * n)))];
    EXPECT_LE(std::abs(v[1] - 10.0), 1.5 + 1e-12);
  }
  EXPECT_TRUE(std::all_of(strata_a.begin(), strata_a.end(), [](int h) { return h == 1; }));
  EXPECT_TRUE(std::all_of(strata_b.begin(), strata_b.end(), [](int h) { return h == 1; }));
  // A sample's values depend on (seed, count, index) alone.
  EXPECT_EQ(draw_sample(spec, 3, 17, n), draw_sample(spec, 3, 17, n));
  EXPECT_NE(draw_sample(spec, 3, 17, n), draw_sample(spec, 3, 17, n + 1));
  EXPECT_THROW((void)draw_sample(spec, 3, 0, 0), std::invalid_argument);
}

TEST(LatinHypercube, AStratifiedMeanConvergesFasterThanAnIndependentOne) {
  // The mean of f(a, b) = a + b² with a uniform on [0, 1] and b uniform on [−1, 1] is 1/2 + 1/3. Over 200 seeds of 64
  // samples, the Latin hypercube's root-mean-square error is a fraction of independent sampling's (the theory: for an
  // additive f it falls as 1/n^(3/2) against 1/n^(1/2)).
  MonteCarloSpec spec;
  Dispersion a;
  a.distribution = Distribution::kUniform;
  a.low = 0.0;
  a.high = 1.0;
  Dispersion b = a;
  b.low = -1.0;
  spec.dispersions = {a, b};
  const double exact = 0.5 + 1.0 / 3.0;
  double squared[2] = {0.0, 0.0};
  const long n = 64;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    for (int kind = 0; kind < 2; ++kind) {
      spec.sampling = kind == 0 ? io::Sampling::kRandom : io::Sampling::kLatinHypercube;
      double mean = 0.0;
      for (long i = 0; i < n; ++i) {
        const std::vector<double> v = draw_sample(spec, seed, i, n);
        mean += (v[0] + v[1] * v[1]) / static_cast<double>(n);
      }
      squared[kind] += (mean - exact) * (mean - exact) / 200.0;
    }
  }
  const double random_rms = std::sqrt(squared[0]), stratified_rms = std::sqrt(squared[1]);
  // Independent: σ/√n with σ² = 1/12 + 4/45 (the variances of a and b²): 0.052.
  EXPECT_NEAR(random_rms, std::sqrt((1.0 / 12 + 4.0 / 45) / n), 0.25 * std::sqrt((1.0 / 12 + 4.0 / 45) / n));
  EXPECT_LT(stratified_rms, 0.05 * random_rms);
}

}  // namespace
}  // namespace emff::ensemble
