#include "emff/ensemble/latin_hypercube.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "emff/ensemble/dispersion.hpp"

namespace emff::ensemble {
namespace {

/// SplitMix64's finalizer (Steele, Lea & Flood 2014): a bijective 64-bit mix, the Feistel network's round function.
std::uint64_t mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

double standard_normal_cdf(double x) { return 0.5 * std::erfc(-x / std::numbers::sqrt2); }

}  // namespace

long stratum_permutation(std::uint64_t seed, std::uint64_t stream, long count, long index) {
  if (count < 1 || index < 0 || index >= count) {
    throw std::invalid_argument("stratum_permutation: index outside [0, count)");
  }
  if (count == 1) return 0;
  // The smallest even number of bits whose domain holds count: two halves of `half` bits each.
  int bits = 2;
  while ((std::uint64_t{1} << bits) < static_cast<std::uint64_t>(count)) bits += 2;
  const int half = bits / 2;
  const std::uint64_t mask = (std::uint64_t{1} << half) - 1;
  // Four round keys from the sample stream's generator, keyed by (seed, stream): the permutation's identity.
  SampleRandom random(seed, stream, 2);
  std::uint64_t keys[4];
  for (std::uint64_t& k : keys) k = random.next();
  // A Feistel network is a bijection of [0, 2^bits); walking its cycle until the value falls inside [0, count) gives
  // a bijection of [0, count) (Black & Rogaway 2002). The domain is below 4 count, so the walk is short.
  std::uint64_t x = static_cast<std::uint64_t>(index);
  do {
    std::uint64_t left = x >> half, right = x & mask;
    for (const std::uint64_t k : keys) {
      const std::uint64_t next = left ^ (mix(right ^ k) & mask);
      left = right;
      right = next;
    }
    x = (left << half) | right;
  } while (x >= static_cast<std::uint64_t>(count));
  return static_cast<long>(x);
}

double inverse_standard_normal(double p) {
  if (!(p > 0.0 && p < 1.0)) throw std::invalid_argument("inverse_standard_normal: p must lie in (0, 1)");
  // Acklam's coefficients (P. J. Acklam, "An algorithm for computing the inverse normal cumulative distribution
  // function", 2003).
  static constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                                 1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                                 6.680131188771972e+01, -1.328068155288572e+01};
  static constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                                 -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                                 3.754408661907416e+00};
  constexpr double low = 0.02425;
  double x;
  if (p < low) {
    const double q = std::sqrt(-2.0 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  } else if (p <= 1.0 - low) {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  } else {
    const double q = std::sqrt(-2.0 * std::log1p(-p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
  }
  // One Halley step on e = Φ(x) − p (Acklam's refinement), e measured in the tail where it is accurate: above the
  // median as (1 − p) − Φ(−x), 1 − p exact there (Sterbenz).
  const double e = x < 0 ? standard_normal_cdf(x) - p : (1.0 - p) - standard_normal_cdf(-x);
  const double u = e * std::sqrt(2.0 * std::numbers::pi) * std::exp(0.5 * x * x);
  return x - u / (1.0 + 0.5 * x * u);
}

double quantile(const io::Dispersion& dispersion, double u) {
  if (dispersion.distribution == io::Distribution::kUniform) {
    return dispersion.low + (dispersion.high - dispersion.low) * u;
  }
  const double k = dispersion.truncate_sigma;
  const double lower = standard_normal_cdf(-k), upper = standard_normal_cdf(k);
  const double p = lower + u * (upper - lower);
  return dispersion.mean + dispersion.sigma * inverse_standard_normal(std::min(std::max(p, lower), upper));
}

}  // namespace emff::ensemble
