#include "emff/ensemble/montecarlo.hpp"

#include <fmt/format.h>

#include <cmath>

namespace emff::ensemble {

void check_dispersions(const io::Scenario& scenario) {
  const MonteCarloSpec& spec = scenario.montecarlo;
  if (spec.dispersions.empty()) {
    throw io::ScenarioError(scenario.source, 0, "montecarlo.dispersions", "the scenario declares no dispersions",
                            "a [montecarlo.dispersions] table (docs/ensembles.md; the paper scenario has one)");
  }
  for (const Dispersion& d : spec.dispersions) {
    if (d.key == "simulation.perturbation_seed") {
      throw io::ScenarioError(scenario.source, 0, "montecarlo.dispersions." + d.key,
                              "each sample's perturbation seed is derived from (seed, index)",
                              "a dispersion of any other key");
    }
    for (const double value : {d.support_low(), d.support_high()}) {
      const std::string origin = fmt::format("montecarlo dispersion {}", d.key);
      try {
        (void)io::reparse_scenario(scenario, std::vector<io::Override>{io::number_override(d.key, value, origin)});
      } catch (const io::ScenarioError& e) {
        throw io::ScenarioError(scenario.source, 0, "montecarlo.dispersions." + d.key,
                                fmt::format("{} {} can draw {:g}, which the scenario refuses: {}",
                                            to_string(d.distribution), d.key, value, e.what()),
                                "a support inside the key's range (narrow sigma or truncate_sigma, or low/high)");
      }
    }
  }
}

std::vector<io::Override> sample_overrides(const MonteCarloSpec& spec, std::uint64_t seed, long index) {
  const std::vector<double> values = draw_sample(spec, seed, index);
  std::vector<io::Override> out;
  out.reserve(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::string& key = spec.dispersions[i].key;
    out.push_back(io::number_override(key, values[i], fmt::format("montecarlo sample {}: {}", index, key)));
  }
  return out;
}

bool disperses_the_design(const MonteCarloSpec& spec) {
  for (const Dispersion& d : spec.dispersions) {
    if (d.key.rfind("simulation.", 0) != 0) return true;
  }
  return false;
}

ProportionInterval wilson_interval(long successes, long n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double nn = static_cast<double>(n), p = static_cast<double>(successes) / nn, z2 = z * z;
  const double centre = (p + z2 / (2.0 * nn)) / (1.0 + z2 / nn);
  const double half = z / (1.0 + z2 / nn) * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn));
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

}  // namespace emff::ensemble
