#pragma once
/// A scenario's [montecarlo] table: per scenario key, a normal (truncated at ±truncate_sigma σ) or a uniform
/// distribution, and the run's default size and seed (docs/ensembles.md). Drawing from it is ensemble::draw_sample's.
#include <cstdint>
#include <string>
#include <vector>

namespace emff::io {

enum class Distribution { kNormal, kUniform };
const char* to_string(Distribution distribution);  ///< "normal", "uniform"

struct Dispersion {
  std::string key;  ///< the scenario key it sets, as for --set: "simulation.initial.r", "spacecraft.body_mass_kg"
  Distribution distribution = Distribution::kNormal;
  double mean = 0.0, sigma = 0.0;  ///< normal (mean: the scenario's nominal value unless given)
  double truncate_sigma = 3.0;     ///< normal: draws beyond mean ± truncate_sigma·σ are redrawn
  double low = 0.0, high = 0.0;    ///< uniform on [low, high]
  /// The values a draw can take: [mean − kσ, mean + kσ] or [low, high].
  [[nodiscard]] double support_low() const;
  [[nodiscard]] double support_high() const;
  /// The distribution's own mean and variance, in closed form (the truncated normal's variance is
  /// σ²(1 − 2kφ(k)/(2Φ(k) − 1))): what the sample statistics must agree with.
  [[nodiscard]] double expected_mean() const;
  [[nodiscard]] double expected_variance() const;
};

/// Which controller a Monte Carlo sample runs (docs/ensembles.md, "The nominal controller on dispersed spacecraft").
enum class SampleGain {
  kNominal,     ///< the nominal scenario's trim, reference and gain, once, on each sample's spacecraft (the default)
  kRedesigned,  ///< each sample trimmed and designed anew for its own parameters (tests the design procedure)
};
const char* to_string(SampleGain gain);  ///< "nominal", "redesigned"

/// How the samples' values are drawn (docs/ensembles.md, "Sampling").
enum class Sampling {
  kRandom,          ///< each sample's values independent draws
  kLatinHypercube,  ///< each dispersion stratified into as many equal-probability strata as samples, one per sample
};
const char* to_string(Sampling sampling);  ///< "random", "latin_hypercube"

struct MonteCarloSpec {
  long samples = 100;                      ///< the default of `emff montecarlo` (--samples overrides)
  std::uint64_t seed = 1;                  ///< the run's seed (--seed overrides)
  SampleGain gain = SampleGain::kNominal;  ///< [montecarlo] gain (--redesign overrides)
  Sampling sampling = Sampling::kRandom;   ///< [montecarlo] sampling (--sampling overrides)
  std::vector<Dispersion> dispersions;
};

}  // namespace emff::io
