#pragma once
/// What a closed-loop run writes, whichever plant ran it: its CSV time series, its JSON summary (`emff simulate
/// --json`) and its record (one flat JSON object: a map point's, a Monte Carlo sample's), under the names of
/// docs/schemas/records.schema.json, with the scenario's craft names (docs/simulation.md, "Outputs").
#include <nlohmann/json.hpp>
#include <string>

#include "emff/io/scenario.hpp"
#include "emff/sim/closed_loop_plant.hpp"
#include "emff/sim/closed_loop_run.hpp"

namespace emff::io {

/// time_s, the deviations d_<name>, the applied inputs u_<name>, the storing wheels' momenta h_<name> (N·m·s), then
/// lin_d_<name> and lin_u_<name> of the linear closed loop (SI units; angles in rad).
std::string run_csv(const sim::ClosedLoopPlant& plant, const sim::RunResult& result);

/// Values by the start coordinates' names.
nlohmann::json start_to_json(const sim::ClosedLoopPlant& plant, const Eigen::VectorXd& start);

/// The wheels' momenta there, stability, max Re λ, the eigenvalues and the modes that are not strictly stable with
/// their DOFs.
nlohmann::json equilibrium_to_json(const sim::EquilibriumStability& equilibrium);

/// The plant's force model, coils and limits, as the run used them.
nlohmann::json plant_to_json(const sim::ClosedLoopPlant& plant);

/// Each limited actuator's limit, peak demand and time beyond.
nlohmann::json limit_use_to_json(const std::vector<sim::LimitUse>& uses);

/// `emff simulate --json`: the scenario and design, the verdict, the start and its perturbation, peaks over the dense
/// output, saturation, the wheels' momenta (initial, final, predicted), the momentum budgets, the predicted and final
/// equilibria, nonlinear minus linear, solver settings and statistics.
nlohmann::json run_summary_json(const Scenario& scenario, const std::string& cost_level,
                                const sim::ClosedLoopPlant& plant, const sim::RunResult& result);

/// The run as one flat record (a map's point, a Monte Carlo sample, a boundary scan's trial; no trajectory, no wall
/// time, so that records are bitwise the same however they were run): converged, outcome, verdict_class,
/// diverged_at_s, first_failing_bound, unstable_mode_dofs, settling_time_s, initial_ and final_scaled_deviation,
/// final_spectral_abscissa, final_time_s, final_wheel_momentum_Nms, peak_dipole_Am2, peak_torque_Nm, steps,
/// solver_message (null where it does not apply), and the older names class, first_failing_dof and
/// final_rw3_momentum_Nms for one release (docs/schemas/records.schema.json, "run_record").
nlohmann::json run_record(const sim::RunSummary& summary);
/// A failure's cause: {kind, detail, bound, and by kind criterion, modes, or actuator/saturated_s/then}; null for none.
nlohmann::json cause_json(const std::optional<sim::FailureCause>& cause);
/// [{bound, kind, limit, unit, peak, at_s, first_s, duration_s, beyond_at_end}, ...]
nlohmann::json limits_exceeded_json(const std::vector<sim::LimitExceeded>& limits);
/// Which scenario and craft a document is about (records.schema.json's scenario_identity and craft_identity):
/// scenario, scenario_sha256, scenario_kind, formation (null for the pair), spacecraft, spacecraft_count, wheels.
nlohmann::json scenario_identity_json(const Scenario& scenario, const sim::ClosedLoopPlant& plant);
/// The same fields for a run that never started (a Monte Carlo sample whose values the scenario refuses, or whose
/// design failed): converged false, the outcome given, class "unresolved", the reason in solver_message, the rest null.
nlohmann::json unrun_record(const std::string& outcome, const std::string& reason);

/// What names the run's numbers in a journal's header: the start, the perturbation, the output grid, the solver's
/// settings, the divergence bounds and the verdict's fractions.
nlohmann::json run_options_identity(const sim::ClosedLoopPlant& plant, const sim::RunOptions& options);

}  // namespace emff::io
