#include "emff/ensemble/dispersion.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "emff/ensemble/latin_hypercube.hpp"

namespace emff::ensemble {

SampleRandom::SampleRandom(std::uint64_t seed, std::uint64_t index, std::uint32_t stream) {
  std::seed_seq sequence{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                         static_cast<std::uint32_t>(index), static_cast<std::uint32_t>(index >> 32), stream};
  engine_.seed(sequence);
}

double SampleRandom::uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

double SampleRandom::standard_normal() {
  const double u1 = 1.0 - uniform01();  // in (0, 1]: the logarithm is finite
  const double u2 = uniform01();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

double draw(const Dispersion& d, SampleRandom& random) {
  if (d.distribution == Distribution::kUniform) return d.low + (d.high - d.low) * random.uniform01();
  if (!(d.truncate_sigma > 0.0)) throw std::invalid_argument("draw: truncate_sigma must be > 0");
  // Rejection: at k = 1 about 68 % of draws are kept, so the loop ends quickly for any allowed k (>= 0.5).
  while (true) {
    const double z = random.standard_normal();
    if (std::abs(z) <= d.truncate_sigma) return d.mean + d.sigma * z;
  }
}

std::vector<double> draw_sample(const MonteCarloSpec& spec, std::uint64_t seed, long index, long count) {
  SampleRandom random(seed, static_cast<std::uint64_t>(index), 0);
  std::vector<double> values;
  values.reserve(spec.dispersions.size());
  if (spec.sampling == io::Sampling::kRandom) {
    for (const Dispersion& d : spec.dispersions) values.push_back(draw(d, random));
    return values;
  }
  if (count < 1 || index < 0 || index >= count) {
    throw std::invalid_argument("draw_sample: a Latin hypercube sample needs its index in [0, count)");
  }
  for (std::size_t k = 0; k < spec.dispersions.size(); ++k) {
    const long stratum = stratum_permutation(seed, k, count, index);
    const double u = (static_cast<double>(stratum) + random.uniform01()) / static_cast<double>(count);
    values.push_back(quantile(spec.dispersions[k], u));
  }
  return values;
}

std::uint64_t sample_perturbation_seed(std::uint64_t seed, long index) {
  SampleRandom random(seed, static_cast<std::uint64_t>(index), 1);
  return random.next() >> 11;
}

}  // namespace emff::ensemble
