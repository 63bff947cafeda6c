#include "emff/ensemble/failure_sensitivity.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>

#include "emff/ensemble/sample_statistics.hpp"

namespace emff::ensemble {

DecileFailureRates failure_rates_by_decile(const std::vector<double>& values, const std::vector<bool>& failed) {
  if (values.size() != failed.size()) throw std::invalid_argument("failure_rates_by_decile: sizes differ");
  DecileFailureRates out;
  if (values.empty()) return out;
  std::vector<double> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  for (int k = 0; k <= 10; ++k) out.edges.push_back(quantile_of_sorted(sorted, k / 10.0));
  out.samples.assign(10, 0);
  out.failures.assign(10, 0);
  for (std::size_t i = 0; i < values.size(); ++i) {
    // The decile whose [e_k, e_k+1) holds the value; the largest belongs to the last.
    auto k =
        static_cast<std::size_t>(std::upper_bound(out.edges.begin(), out.edges.end(), values[i]) - out.edges.begin());
    k = std::min(k == 0 ? 0 : k - 1, std::size_t{9});
    ++out.samples[k];
    if (failed[i]) ++out.failures[k];
  }
  for (std::size_t k = 0; k < 10; ++k) {
    out.rates.push_back(out.samples[k] > 0 ? static_cast<double>(out.failures[k]) / static_cast<double>(out.samples[k])
                                           : 0.0);
  }
  return out;
}

double regularized_upper_gamma(double a, double x) {
  if (!(a > 0.0) || !(x >= 0.0)) throw std::invalid_argument("regularized_upper_gamma: a > 0 and x >= 0");
  if (x == 0.0) return 1.0;
  const double log_prefactor = -x + a * std::log(x) - std::lgamma(a);
  if (x < a + 1.0) {
    // P(a, x) by its series Σ x^n / (a (a+1) … (a+n)), then Q = 1 − P.
    double term = 1.0 / a, sum = term;
    for (int n = 1; n < 10000 && std::abs(term) > 1e-17 * std::abs(sum); ++n) {
      term *= x / (a + n);
      sum += term;
    }
    return std::max(0.0, 1.0 - sum * std::exp(log_prefactor));
  }
  // Q(a, x) by the continued fraction 1/(x + 1 − a − 1·(1 − a)/(x + 3 − a − …)), modified Lentz.
  constexpr double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 10000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1.0) < 1e-16) break;
  }
  return std::exp(log_prefactor) * h;
}

DecileHomogeneityTest decile_homogeneity(const DecileFailureRates& deciles) {
  DecileHomogeneityTest out;
  long n = 0, failures = 0;
  int bins = 0;
  for (std::size_t k = 0; k < deciles.samples.size(); ++k) {
    if (deciles.samples[k] == 0) continue;
    ++bins;
    n += deciles.samples[k];
    failures += deciles.failures[k];
  }
  if (bins < 2 || failures == 0 || failures == n) return out;  // one bin, or no variation to test
  const double p = static_cast<double>(failures) / static_cast<double>(n);
  for (std::size_t k = 0; k < deciles.samples.size(); ++k) {
    const double nk = static_cast<double>(deciles.samples[k]);
    if (nk == 0) continue;
    const double expected_fail = nk * p, expected_pass = nk * (1.0 - p);
    const double f = static_cast<double>(deciles.failures[k]), s = nk - f;
    out.chi_square += (f - expected_fail) * (f - expected_fail) / expected_fail +
                      (s - expected_pass) * (s - expected_pass) / expected_pass;
  }
  out.degrees_of_freedom = bins - 1;
  out.p_value = regularized_upper_gamma(0.5 * out.degrees_of_freedom, 0.5 * out.chi_square);
  return out;
}

std::optional<LogisticFit> logistic_failure_fit(const std::vector<double>& values, const std::vector<bool>& failed) {
  if (values.size() != failed.size()) throw std::invalid_argument("logistic_failure_fit: sizes differ");
  const SampleStatistics st = sample_statistics(values);
  if (st.count < 2 || !(st.standard_deviation > 0)) return std::nullopt;
  const std::size_t n = values.size();
  std::vector<double> x(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = (values[i] - st.mean) / st.standard_deviation;
  LogisticFit fit;
  long failures = 0;
  for (bool f : failed) failures += f ? 1 : 0;
  // Separation: every failure above every success (or below), which includes none or all failing. The likelihood
  // then increases without bound along the slope, and Newton's method would only walk away.
  double lowest_fail = INFINITY, highest_fail = -INFINITY, lowest_pass = INFINITY, highest_pass = -INFINITY;
  for (std::size_t i = 0; i < n; ++i) {
    if (failed[i]) {
      lowest_fail = std::min(lowest_fail, x[i]);
      highest_fail = std::max(highest_fail, x[i]);
    } else {
      lowest_pass = std::min(lowest_pass, x[i]);
      highest_pass = std::max(highest_pass, x[i]);
    }
  }
  if (failures == 0 || failures == static_cast<long>(n) || lowest_fail >= highest_pass || highest_fail <= lowest_pass) {
    fit.separated = true;
    return fit;
  }
  // Newton's method from the rate's log-odds and slope 0; the log-likelihood is concave, so each step is taken whole
  // unless it lowers the likelihood, then halved.
  auto log_likelihood = [&](double a, double b) {
    double l = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double eta = a + b * x[i];
      // log σ(η) = −log(1 + e^−η), log(1 − σ(η)) = −log(1 + e^η), evaluated without overflow.
      l -= failed[i] ? std::log1p(std::exp(-std::abs(eta))) + std::max(-eta, 0.0)
                     : std::log1p(std::exp(-std::abs(eta))) + std::max(eta, 0.0);
    }
    return l;
  };
  const double rate = static_cast<double>(failures) / static_cast<double>(n);
  double a = std::log(rate / (1.0 - rate)), b = 0.0;
  double info_aa = 0, info_ab = 0, info_bb = 0;
  for (fit.iterations = 1; fit.iterations <= 100; ++fit.iterations) {
    double grad_a = 0, grad_b = 0;
    info_aa = info_ab = info_bb = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double p = 1.0 / (1.0 + std::exp(-(a + b * x[i])));
      const double residual = (failed[i] ? 1.0 : 0.0) - p, w = p * (1.0 - p);
      grad_a += residual;
      grad_b += residual * x[i];
      info_aa += w;
      info_ab += w * x[i];
      info_bb += w * x[i] * x[i];
    }
    const double det = info_aa * info_bb - info_ab * info_ab;
    if (!(det > 0)) break;
    double step_a = (info_bb * grad_a - info_ab * grad_b) / det, step_b = (info_aa * grad_b - info_ab * grad_a) / det;
    const double before = log_likelihood(a, b);
    double t = 1.0;
    while (t > 1e-8 && log_likelihood(a + t * step_a, b + t * step_b) < before) t *= 0.5;
    a += t * step_a;
    b += t * step_b;
    if (std::abs(t * step_a) < 1e-12 * (1 + std::abs(a)) && std::abs(t * step_b) < 1e-12 * (1 + std::abs(b))) break;
  }
  fit.intercept = a;
  fit.slope_per_sigma = b;
  const double det = info_aa * info_bb - info_ab * info_ab;
  fit.slope_std_error = det > 0 ? std::sqrt(info_aa / det) : INFINITY;
  fit.z = fit.slope_std_error > 0 ? b / fit.slope_std_error : 0.0;
  return fit;
}

}  // namespace emff::ensemble
