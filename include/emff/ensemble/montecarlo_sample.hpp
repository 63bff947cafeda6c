#pragma once
/// One Monte Carlo sample as a task: the scenario with the sample's draws applied (checked like the file), trimmed and
/// designed anew when a draw changes more than the start and the run's settings, run from its own start, and
/// summarised as a record. Either kind of scenario; shared by `emff montecarlo` and the Python module, so that both
/// give the same records.
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/io/scenario.hpp"
#include "emff/sim/closed_loop_run.hpp"

namespace emff::ensemble {

struct MonteCarloSampleOptions {
  std::uint64_t seed = 1;
  long samples = 0;  ///< the run's sample count (a Latin hypercube's strata; random sampling does not use it)
  /// Applied to each sample's run options after its scenario's own (the command line's --horizon, ...).
  std::function<void(sim::RunOptions&)> adjust;
  /// Give each sample its own perturbation seed, derived from (seed, index) (sample_perturbation_seed). `emff
  /// montecarlo --perturbation 0` turns this off, so that the record names no seed it did not use.
  bool derive_perturbation_seed = true;
  bool keep_run = false;  ///< also return the whole run (its trajectory), for --trajectories
};

struct MonteCarloSample {
  /// io::run_record's keys with perturbation_seed and values (key → drawn value); a sample that could not run has
  /// converged false, class "unresolved", outcome "invalid_sample" (its values break a scenario rule) or
  /// "design_failed" (no relative equilibrium, or the design failed), and the reason in solver_message.
  nlohmann::json record;
  std::optional<sim::RunResult> run;                  ///< with keep_run, for a sample that ran
  std::shared_ptr<const sim::ClosedLoopPlant> plant;  ///< the plant it ran on (with keep_run)
};

/// SHA-256 of the law a plant runs, its gain K (column-major) then its trim input u0, as the machine's doubles: a
/// sample's record holds it ("design_sha256"), so that the nominal-gain default can be seen to run one design.
std::string design_digest(const sim::ClosedLoopPlant& plant);

/// A sample's metrics with their units in the names: settling_time_s (null unless it settled), final_scaled_deviation
/// (the final error, 1), peak_dipole_Am2, peak_torque_Nm, time_in_saturation_s (the longest any one coil or motor was
/// held at its limit).
nlohmann::json sample_metrics(const sim::RunSummary& summary, const sim::RunResult& result);

/// Runs sample `index` of `scenario`'s [montecarlo] dispersions; `nominal` is the scenario's own case at the run's
/// cost level (reused when the draws leave the design alone). The start is the sample's scenario's (its
/// [simulation.initial] with the draws), else the nominal.
MonteCarloSample run_montecarlo_sample(const io::Scenario& scenario, const ClosedLoopCase& nominal, long index,
                                       const MonteCarloSampleOptions& options);

}  // namespace emff::ensemble
