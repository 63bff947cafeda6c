#pragma once
/// CSV time series and JSON summaries of closed-loop runs and boundary scans (stable column names and keys;
/// docs/simulation.md).
#include <nlohmann/json.hpp>
#include <string>

#include "emff/sim/closed_loop_simulation.hpp"
#include "emff/sim/stability_boundary.hpp"

namespace emff::io {

/// time_s, the 18 nonlinear deviations d_<state>, the 12 applied inputs u_<input>, the RW-3 momenta h_A and h_B
/// (N·m·s), then lin_d_<state> and lin_u_<input> of the linear closed loop (SI units; angles in rad).
std::string simulation_csv(const sim::SimulationResult& result);

/// The 20 initial deviations by name (initial_deviation_names()).
nlohmann::json initial_deviation_to_json(const sim::InitialDeviation& deviation);

/// h, stability, max Re λ, the 18 eigenvalues and the modes that are not strictly stable with their DOFs.
nlohmann::json equilibrium_to_json(const sim::EquilibriumStability& equilibrium);

/// outcome (verdict), converged, divergence, peaks over the dense output, RW-3 momenta (initial, final, predicted),
/// the angular momentum budget, the predicted and final equilibria, the start and its perturbation, solver settings
/// and statistics.
nlohmann::json simulation_summary_json(const sim::SimulationResult& result, const std::string& cost_level);

/// A scan's verdict changes: below_percent, above_percent, at_percent, below, above (classes).
nlohmann::json boundary_transitions_json(const std::vector<sim::BoundaryTransition>& transitions);

/// The boundary scan: critical offset and its bracket, every transition and trial, the final-equilibrium prediction.
nlohmann::json boundary_json(const sim::BoundaryScan& scan, const std::string& cost_level,
                             const sim::Perturbation& perturbation);

/// offset_percent, outcome, verdict_class, converged, diverged_at_s, first_failing_dof, unstable_mode_dofs, final
/// RW-3 momenta, steps: one row per trial.
std::string boundary_csv(const sim::BoundaryScan& scan);

}  // namespace emff::io
