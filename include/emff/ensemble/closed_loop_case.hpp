#pragma once
/// One closed-loop case of an ensemble: a validated scenario, its trim, linearization and LQR design at one cost
/// level, and the run of one start summarised as a record (a flat JSON object) without its trajectory, so that an
/// ensemble's memory does not grow with its size. The record holds only numbers that the computation determines:
/// no wall times, no thread or rank, so that records are bitwise the same however they were run.
#include <nlohmann/json.hpp>
#include <string>

#include "emff/control/steady_spin_lqr.hpp"
#include "emff/io/scenario.hpp"
#include "emff/linear/linearize.hpp"
#include "emff/model/two_craft_model.hpp"
#include "emff/sim/closed_loop.hpp"
#include "emff/sim/closed_loop_simulation.hpp"

namespace emff::ensemble {

struct ClosedLoopCase {
  io::Scenario scenario;
  std::string level;
  model::TwoCraftModel model;
  linear::Linearization linearization;
  control::SteadySpinLqr design;
  sim::ClosedLoop loop;
};

/// Trim, linearize and design at `level` (empty: the scenario's default). Throws what the design throws.
ClosedLoopCase prepare_case(io::Scenario scenario, const std::string& level);

/// Runs the nonlinear closed loop (no linear response) and returns the whole run, for a caller that keeps it.
sim::SimulationResult run_case(const ClosedLoopCase& c, sim::SimulationOptions options);

/// Runs the nonlinear closed loop (no linear response, no trajectory kept) and returns its record:
/// converged, outcome, class (pass/fail/unresolved), diverged_at_s, first_failing_dof, unstable_mode_dofs,
/// settling_time_s, initial_ and final_scaled_deviation, final_time_s, final_rw3_momentum_Nms, peak_dipole_Am2,
/// peak_torque_Nm, steps, solver_message (null where it does not apply).
nlohmann::json run_record(const ClosedLoopCase& c, sim::SimulationOptions options);

/// The same record from a finished run (for callers that keep the run).
nlohmann::json run_record(const sim::SimulationResult& r);

}  // namespace emff::ensemble
