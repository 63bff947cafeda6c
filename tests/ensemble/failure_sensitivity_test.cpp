#include "emff/ensemble/failure_sensitivity.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace emff::ensemble {
namespace {

// Draws from the C++ standard's mt19937_64 (specified bit for bit) through the uniform's top 53 bits, so the data
// are the same on every machine; the normal by Box–Muller.
struct Draws {
  std::mt19937_64 engine{20261224};
  double uniform() { return static_cast<double>(engine() >> 11) * 0x1.0p-53; }
  double normal() { return std::sqrt(-2.0 * std::log(1.0 - uniform())) * std::cos(2.0 * M_PI * uniform()); }
};

TEST(FailureSensitivity, FailureCausedByOneParameterAloneIsSeenInItsDecilesAndSeparatesIt) {
  // Failure exactly when x1 > 0.7 (x1 uniform on [0, 1]); x2 is drawn beside it and plays no part.
  Draws d;
  std::vector<double> x1, x2;
  std::vector<bool> failed;
  for (int i = 0; i < 2000; ++i) {
    x1.push_back(d.uniform());
    x2.push_back(d.normal());
    failed.push_back(x1.back() > 0.7);
  }
  const DecileFailureRates r1 = failure_rates_by_decile(x1, failed);
  ASSERT_EQ(r1.rates.size(), 10u);
  long total = 0;
  for (long s : r1.samples) total += s;
  EXPECT_EQ(total, 2000);
  for (int k = 0; k < 6; ++k) EXPECT_EQ(r1.rates[k], 0.0) << k;   // deciles wholly below 0.7
  for (int k = 7; k < 10; ++k) EXPECT_EQ(r1.rates[k], 1.0) << k;  // wholly above
  const auto f1 = logistic_failure_fit(x1, failed);
  ASSERT_TRUE(f1.has_value());
  EXPECT_TRUE(f1->separated);
  // The bystander: every decile near the overall 30 % (binomial σ of a 200-sample decile: 3.2 %), and a slope
  // indistinguishable from zero.
  const DecileFailureRates r2 = failure_rates_by_decile(x2, failed);
  for (int k = 0; k < 10; ++k) EXPECT_NEAR(r2.rates[k], 0.3, 0.13) << k;
  const auto f2 = logistic_failure_fit(x2, failed);
  ASSERT_TRUE(f2.has_value());
  EXPECT_FALSE(f2->separated);
  EXPECT_LT(std::abs(f2->z), 4.0);
}

TEST(FailureSensitivity, LogisticFitRecoversAKnownModelWithinItsStandardError) {
  // Failures drawn from P(fail | x) = σ(−1 + 0.8 x), x ~ N(0, 1): the fit on the standardized x must find the
  // intercept and the slope per σ of the draws (0.8 s, s the sample standard deviation) to within 4 standard errors.
  Draws d;
  std::vector<double> x;
  std::vector<bool> failed;
  for (int i = 0; i < 20000; ++i) {
    x.push_back(d.normal());
    const double p = 1.0 / (1.0 + std::exp(-(-1.0 + 0.8 * x.back())));
    failed.push_back(d.uniform() < p);
  }
  double mean = 0, squares = 0;
  for (double v : x) mean += v;
  mean /= static_cast<double>(x.size());
  for (double v : x) squares += (v - mean) * (v - mean);
  const double s = std::sqrt(squares / static_cast<double>(x.size() - 1));
  const auto fit = logistic_failure_fit(x, failed);
  ASSERT_TRUE(fit.has_value());
  ASSERT_FALSE(fit->separated);
  EXPECT_NEAR(fit->slope_per_sigma, 0.8 * s, 4.0 * fit->slope_std_error);
  EXPECT_NEAR(fit->intercept, -1.0 + 0.8 * mean, 0.1);
  EXPECT_GT(fit->z, 20.0);
  // The standard error of a logistic slope at this size: about 1/sqrt(n p(1-p)) ≈ 0.017.
  EXPECT_GT(fit->slope_std_error, 0.01);
  EXPECT_LT(fit->slope_std_error, 0.03);
}

TEST(FailureSensitivity, NoFailureOrEveryFailureIsSeparatedAndTooFewValuesHaveNoFit) {
  const std::vector<double> x = {1, 2, 3, 4};
  EXPECT_TRUE(logistic_failure_fit(x, {false, false, false, false})->separated);
  EXPECT_TRUE(logistic_failure_fit(x, {true, true, true, true})->separated);
  EXPECT_FALSE(logistic_failure_fit({1.0, 1.0}, {true, false}).has_value());
  EXPECT_THROW((void)failure_rates_by_decile(x, {true}), std::invalid_argument);
}

}  // namespace
}  // namespace emff::ensemble

namespace emff::ensemble {
namespace {

TEST(FailureSensitivity, TheIncompleteGammaIsSciPysGammaincc) {
  // scipy.special.gammaincc and scipy.stats.chi2.sf (SciPy 1.10), across the series and the continued fraction.
  EXPECT_NEAR(regularized_upper_gamma(4.5, 16.918977604620448 / 2), 0.05, 1e-14);  // χ²(9) at its 95 % point
  EXPECT_NEAR(regularized_upper_gamma(4.5, 3.0), 0.7399182920946538, 1e-14);
  EXPECT_NEAR(regularized_upper_gamma(0.5, 20.0), 2.5396285894708634e-10, 1e-22);
  EXPECT_NEAR(regularized_upper_gamma(10.0, 2.0), 0.9999535019249828, 1e-14);
  EXPECT_NEAR(regularized_upper_gamma(3.0, 40.0), 3.572865928700233e-15, 1e-27);
  EXPECT_EQ(regularized_upper_gamma(2.0, 0.0), 1.0);
}

TEST(FailureSensitivity, TheDecileTestIsSciPysChiSquareContingencyAndSeesABand) {
  // A band of failures inside the range (deciles 2-4 and the last), as the paper's inward starts give: the logistic
  // fit's slope is small, the χ² test is not. scipy.stats.chi2_contingency(table, correction=False) of this table:
  // χ² = 96, 9 degrees of freedom, p = 1.0109e-16.
  DecileFailureRates d;
  d.failures = {0, 3, 11, 19, 6, 0, 0, 1, 1, 9};
  for (long f : d.failures) {
    d.samples.push_back(20);
    d.rates.push_back(static_cast<double>(f) / 20.0);
  }
  const DecileHomogeneityTest t = decile_homogeneity(d);
  EXPECT_NEAR(t.chi_square, 96.0, 1e-10);
  EXPECT_EQ(t.degrees_of_freedom, 9);
  EXPECT_NEAR(t.p_value, 1.0109131186582559e-16, 1e-19);
  // Nothing to tell: no failure at all.
  DecileFailureRates none = d;
  none.failures.assign(10, 0);
  EXPECT_EQ(decile_homogeneity(none).p_value, 1.0);
}

}  // namespace
}  // namespace emff::ensemble
