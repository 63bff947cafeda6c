// Monte Carlo draws: the sample statistics of each declared distribution agree with its closed-form mean and variance
// (and the truncated normal's variance with SciPy's truncnorm), and every draw depends on (seed, index) alone.
#include "emff/ensemble/dispersion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace emff::ensemble {
namespace {

struct Moments {
  double mean = 0.0, variance = 0.0, low = INFINITY, high = -INFINITY;
};

Moments moments_of(const Dispersion& d, long n, std::uint64_t seed) {
  MonteCarloSpec spec;
  spec.dispersions = {d};
  std::vector<double> v;
  for (long i = 0; i < n; ++i) v.push_back(draw_sample(spec, seed, i).front());
  Moments m;
  for (double x : v) {
    m.mean += x / static_cast<double>(n);
    m.low = std::min(m.low, x);
    m.high = std::max(m.high, x);
  }
  for (double x : v) m.variance += (x - m.mean) * (x - m.mean) / static_cast<double>(n - 1);
  return m;
}

// With n draws the sample mean's standard error is sqrt(var/n) and the sample variance's relative standard error is
// sqrt((kurtosis - 1)/n) <= sqrt(2/n) for these platykurtic distributions: 4 standard errors bound a pass.
void expect_moments(const Dispersion& d, long n) {
  const Moments m = moments_of(d, n, 12345);
  const double var = d.expected_variance();
  EXPECT_NEAR(m.mean, d.expected_mean(), 4.0 * std::sqrt(var / static_cast<double>(n))) << d.key;
  EXPECT_NEAR(m.variance / var, 1.0, 4.0 * std::sqrt(2.0 / static_cast<double>(n))) << d.key;
  EXPECT_GE(m.low, d.support_low()) << d.key;
  EXPECT_LE(m.high, d.support_high()) << d.key;
}

TEST(Dispersion, TruncatedNormalVarianceMatchesScipy) {
  // scipy.stats.truncnorm(-1, 1).var() and truncnorm(-3, 3).var(), printed by SciPy 1.10 on this machine.
  Dispersion d;
  d.sigma = 1.0;
  d.truncate_sigma = 1.0;
  EXPECT_NEAR(d.expected_variance(), 0.291125094772793, 1e-14);
  d.truncate_sigma = 3.0;
  EXPECT_NEAR(d.expected_variance(), 0.9733369246625415, 1e-14);
}

TEST(Dispersion, SampleStatisticsAgreeWithTheDeclaredDistributions) {
  Dispersion normal{"spacecraft.body_mass_kg", Distribution::kNormal, 600.0, 6.0, 3.0, 0.0, 0.0};
  expect_moments(normal, 20000);
  Dispersion narrow{"simulation.initial.alpha1", Distribution::kNormal, 0.0, 0.02, 1.0, 0.0, 0.0};
  expect_moments(narrow, 20000);  // truncation at ±1σ: the variance is 0.29 σ², which the test must see
  Dispersion uniform{"simulation.initial.r", Distribution::kUniform, 0.0, 0.0, 3.0, -2.25, 2.25};
  expect_moments(uniform, 20000);
}

TEST(Dispersion, ASampleDependsOnSeedAndIndexAlone) {
  MonteCarloSpec spec;
  spec.dispersions = {{"a", Distribution::kNormal, 0.0, 1.0, 3.0, 0.0, 0.0},
                      {"b", Distribution::kUniform, 0.0, 0.0, 3.0, -1.0, 1.0}};
  const std::vector<double> seventh = draw_sample(spec, 7, 41);
  for (long i = 0; i < 41; ++i) (void)draw_sample(spec, 7, i);  // other samples drawn first change nothing
  EXPECT_EQ(draw_sample(spec, 7, 41), seventh);
  EXPECT_NE(draw_sample(spec, 7, 42), seventh);
  EXPECT_NE(draw_sample(spec, 8, 41), seventh);
  EXPECT_NE(sample_perturbation_seed(7, 41), sample_perturbation_seed(7, 42));
  EXPECT_LT(sample_perturbation_seed(7, 41), 1ull << 53);
}

TEST(Dispersion, UniformDrawsCoverTheirInterval) {
  SampleRandom random(1, 0);
  double low = 1.0, high = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const double u = random.uniform01();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    low = std::min(low, u);
    high = std::max(high, u);
  }
  EXPECT_LT(low, 1e-3);
  EXPECT_GT(high, 1.0 - 1e-3);
}

}  // namespace
}  // namespace emff::ensemble
