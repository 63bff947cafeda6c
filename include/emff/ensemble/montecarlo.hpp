#pragma once
/// Monte Carlo over a scenario's [montecarlo] dispersions: each sample is the scenario with its drawn values applied
/// as overrides (checked like the file), designed and run from its own start; the converged fraction carries a
/// Wilson score interval (docs/ensembles.md).
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/ensemble/dispersion.hpp"
#include "emff/io/scenario.hpp"

namespace emff::ensemble {

/// Refuses (io::ScenarioError naming the dispersion and what the scenario refuses) a scenario without dispersions,
/// a dispersion of a key that shapes the design when the samples run the nominal gain (is_plant_key), and a
/// dispersion whose support [support_low, support_high] reaches a value the scenario's rules refuse: every sample it
/// can draw must be a valid scenario key by key.
void check_dispersions(const io::Scenario& scenario);

/// Sample `index`'s overrides: one exact number per dispersion, named "montecarlo sample <index>: <key>".
std::vector<io::Override> sample_overrides(const MonteCarloSpec& spec, std::uint64_t seed, long index, long count);

/// Whether a scenario key describes the plant rather than its design: the spacecraft as built (the pair's
/// [spacecraft] keys; a formation craft's mass, inertias and wheel inertias), their actuator limits, the coils, the
/// run's settings and its start. The other keys (the operating point, the weights, the trim) shape the design, which
/// a nominal-gain Monte Carlo computes once.
bool is_plant_key(const io::Scenario& scenario, const std::string& key);

/// True when each sample is trimmed and designed anew: gain = "redesigned" and a dispersion changes more than the
/// start and the run's settings (keys outside "simulation.").
bool redesigns_each_sample(const MonteCarloSpec& spec);

/// The Wilson score interval of a proportion (successes of n) at the normal quantile z (1.96: 95 %).
struct ProportionInterval {
  double low = 0.0, high = 1.0;
};
ProportionInterval wilson_interval(long successes, long n, double z = 1.959963984540054);

/// What names a Monte Carlo run in its journal and its outputs: the kind, the scenario's hash, the cost level, the
/// sample count and seed, the dispersions, whether each sample is designed anew, and the runs' settings.
nlohmann::json montecarlo_header(const ClosedLoopCase& nominal, const sim::RunOptions& options, long samples,
                                 std::uint64_t seed);

/// The run's summary: its header (without the emff version), the scenario, the records by index, and the statistics
/// a run reports: the converged count and fraction with its 95 % Wilson interval, the count of each outcome, the
/// `worst` worst samples (failures first, then unresolved, then the slowest to converge; within a class the largest
/// final/initial scaled deviation first), each dispersion's sample mean and variance beside its distribution's, and
/// histograms (20 bins over each dispersion's support, converged or not, and of the settling times).
nlohmann::json montecarlo_summary(const io::Scenario& scenario, nlohmann::json header,
                                  const std::vector<nlohmann::json>& records, int worst);

/// One row per sample: index, the record's keys, then the drawn values.
std::string montecarlo_csv(const MonteCarloSpec& spec, const std::vector<nlohmann::json>& records);

}  // namespace emff::ensemble
