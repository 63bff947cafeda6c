#pragma once
/// Monte Carlo dispersions: a scenario's [montecarlo] table declares, per scenario key, a normal (truncated at
/// ±truncate_sigma σ) or a uniform distribution. Each sample draws its values from its own random stream, derived
/// from (seed, index) alone, so that a result never depends on how many threads or processes ran it
/// (docs/ensembles.md).
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "emff/io/montecarlo_spec.hpp"

namespace emff::ensemble {

// The declarations a scenario's [montecarlo] table makes (io/montecarlo_spec.hpp), under the names draws use.
using io::Dispersion;
using io::Distribution;
using io::MonteCarloSpec;

/// The random stream of one sample: std::mt19937_64 seeded through std::seed_seq from the 32-bit halves of (seed,
/// index) and a stream number (both algorithms are specified bit for bit by the C++ standard). Stream 0 draws the
/// dispersions, stream 1 the run's small perturbation seed.
class SampleRandom {
 public:
  SampleRandom(std::uint64_t seed, std::uint64_t index, std::uint32_t stream = 0);
  double uniform01();        ///< in [0, 1), from the top 53 bits of one output
  double standard_normal();  ///< Box–Muller on two uniform01 draws (no cached second value)
  std::uint64_t next() { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

/// One draw from a dispersion (rejection for the truncation).
double draw(const Dispersion& dispersion, SampleRandom& random);

/// The values of sample `index` of `count`, one per dispersion in declared order: independent draws (random
/// sampling, which ignores `count`), or each dispersion's stratum of a Latin hypercube of `count` samples
/// (ensemble/latin_hypercube.hpp), at a uniform point of it from the sample's own stream. Throws
/// std::invalid_argument for a Latin hypercube without a count (count < 1) or an index outside it.
std::vector<double> draw_sample(const MonteCarloSpec& spec, std::uint64_t seed, long index, long count = 0);

/// The seed of sample `index`'s small start perturbation (a whole number below 2^53, as perturbation_seed).
std::uint64_t sample_perturbation_seed(std::uint64_t seed, long index);

}  // namespace emff::ensemble
