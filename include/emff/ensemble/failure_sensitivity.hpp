#pragma once
/// Which dispersed parameter a Monte Carlo run's failures depend on (docs/ensembles.md, "Which dispersion matters"):
/// for each parameter, the failure rate in each tenth of its drawn values, and a one-parameter logistic regression
/// of failure on the standardized parameter, P(fail | x) = 1 / (1 + exp(−(a + b (x − x̄) / s))), fitted by maximum
/// likelihood (Newton's method on the log-likelihood, which is concave). Each parameter is fitted alone: with
/// independent draws the slopes of the others average out of it.
#include <optional>
#include <vector>

namespace emff::ensemble {

/// The failure rate per decile of one parameter's draws.
struct DecileFailureRates {
  std::vector<double> edges;   ///< 11 edges at the 0, 10, …, 100 % quantiles of the draws (numpy.quantile's)
  std::vector<long> samples;   ///< samples per decile (each value in the bin [e_k, e_k+1), the last closed)
  std::vector<long> failures;  ///< of those, how many failed
  std::vector<double> rates;   ///< failures / samples (0 for an empty bin)
};
DecileFailureRates failure_rates_by_decile(const std::vector<double>& values, const std::vector<bool>& failed);

/// Pearson's χ² test that the failure rate is the same in every decile (the 2 × k table of failures and successes
/// over the k non-empty deciles; k − 1 degrees of freedom): unlike the logistic fit it sees a dependence that is not
/// monotone, a band of failures inside the range. As scipy.stats.chi2_contingency(table, correction=False).
struct DecileHomogeneityTest {
  double chi_square = 0.0;
  int degrees_of_freedom = 0;
  double p_value = 1.0;  ///< Q(dof/2, χ²/2), the regularized upper incomplete gamma; 1 when nothing can be told
};
DecileHomogeneityTest decile_homogeneity(const DecileFailureRates& deciles);

/// Q(a, x) = Γ(a, x)/Γ(a), a > 0, x >= 0: its series below x < a + 1, Lentz's continued fraction above (Numerical
/// Recipes' gammq), to about 1e-14 relative.
double regularized_upper_gamma(double a, double x);

struct LogisticFit {
  double intercept = 0.0;        ///< a: the log-odds of failure at the mean draw
  double slope_per_sigma = 0.0;  ///< b: the change of the log-odds per standard deviation of the draws
  double slope_std_error = 0.0;  ///< from the inverse of the information matrix at the optimum
  double z = 0.0;                ///< b / its standard error: |z| > 2 is a dependence unlikely by chance
  int iterations = 0;
  /// The failures are separated by the parameter (no failure on one side of a value, all on the other), or none or
  /// every sample failed: the likelihood has no maximum, the slope grows without bound; no fit is reported.
  bool separated = false;
};
/// Unset for fewer than two distinct values.
std::optional<LogisticFit> logistic_failure_fit(const std::vector<double>& values, const std::vector<bool>& failed);

}  // namespace emff::ensemble
