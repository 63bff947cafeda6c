#pragma once
/// Monte Carlo over a scenario's [montecarlo] dispersions: each sample is the scenario with its drawn values applied
/// as overrides (checked like the file), designed and run from its own start; the converged fraction carries a
/// Wilson score interval (docs/ensembles.md).
#include <cstdint>
#include <vector>

#include "emff/ensemble/dispersion.hpp"
#include "emff/io/scenario.hpp"

namespace emff::ensemble {

/// Refuses (io::ScenarioError naming the dispersion and what the scenario refuses) a scenario without dispersions
/// and a dispersion whose support [support_low, support_high] reaches a value the scenario's rules refuse: every
/// sample it can draw must be a valid scenario key by key.
void check_dispersions(const io::Scenario& scenario);

/// Sample `index`'s overrides: one exact number per dispersion, named "montecarlo sample <index>: <key>".
std::vector<io::Override> sample_overrides(const MonteCarloSpec& spec, std::uint64_t seed, long index);

/// True when any dispersion changes more than the start and the run's settings (keys outside "simulation."): the
/// sample needs its own trim and design.
bool disperses_the_design(const MonteCarloSpec& spec);

/// The Wilson score interval of a proportion (successes of n) at the normal quantile z (1.96: 95 %).
struct ProportionInterval {
  double low = 0.0, high = 1.0;
};
ProportionInterval wilson_interval(long successes, long n, double z = 1.959963984540054);

}  // namespace emff::ensemble
