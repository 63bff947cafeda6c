#include "emff/io/montecarlo_spec.hpp"

#include <cmath>
#include <numbers>

namespace emff::io {

const char* to_string(Distribution distribution) {
  return distribution == Distribution::kNormal ? "normal" : "uniform";
}

const char* to_string(Sampling sampling) { return sampling == Sampling::kRandom ? "random" : "latin_hypercube"; }

const char* to_string(SampleGain gain) { return gain == SampleGain::kNominal ? "nominal" : "redesigned"; }

double Dispersion::support_low() const {
  return distribution == Distribution::kNormal ? mean - truncate_sigma * sigma : low;
}

double Dispersion::support_high() const {
  return distribution == Distribution::kNormal ? mean + truncate_sigma * sigma : high;
}

double Dispersion::expected_mean() const { return distribution == Distribution::kNormal ? mean : 0.5 * (low + high); }

double Dispersion::expected_variance() const {
  if (distribution == Distribution::kUniform) return (high - low) * (high - low) / 12.0;
  // Normal truncated symmetrically at ±k σ: Var = σ² (1 − 2kφ(k) / (2Φ(k) − 1)), φ and Φ the standard normal's
  // density and distribution function.
  const double k = truncate_sigma;
  const double density = std::exp(-0.5 * k * k) / std::sqrt(2.0 * std::numbers::pi);
  const double mass = std::erf(k / std::numbers::sqrt2);  // 2Φ(k) − 1
  return sigma * sigma * (1.0 - 2.0 * k * density / mass);
}

}  // namespace emff::io
