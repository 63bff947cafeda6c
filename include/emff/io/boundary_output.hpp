#pragma once
/// What a boundary scan writes, whichever plant it ran on: its JSON (`emff boundary --json`) and its CSV of trials,
/// under the names of docs/schemas/records.schema.json.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "emff/io/scenario.hpp"
#include "emff/sim/boundary_scan.hpp"

namespace emff::io {

/// A scan's verdict changes: below_percent, above_percent, at_percent, below, above (classes).
nlohmann::json boundary_transitions_json(const sim::BoundaryScan& scan);

/// One trial: offset_percent, outcome, verdict_class, converged, first_failing_bound, diverged_at_s,
/// unstable_mode_dofs, final_spectral_abscissa, final_scaled_deviation, final_time_s, final_wheel_momentum_Nms,
/// solver_message, steps.
nlohmann::json boundary_trial_json(const sim::BoundaryTrial& trial);

/// The scan: its family and range, the reach of the bounds, the critical offset and its bracket, the failure there,
/// every transition and trial, and the final-equilibrium prediction where the plant predicts.
nlohmann::json boundary_json(const Scenario& scenario, const std::string& cost_level, const sim::ClosedLoopPlant& plant,
                             const sim::RunOptions& options, const sim::BoundaryScan& scan);

/// offset_percent, outcome, verdict_class, converged, diverged_at_s, first_failing_bound, unstable_mode_dofs, each
/// storing wheel's final momentum h_<name>, steps: one row per trial.
std::string boundary_csv(const sim::ClosedLoopPlant& plant, const sim::BoundaryScan& scan);

}  // namespace emff::io
