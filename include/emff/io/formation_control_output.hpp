#pragma once
/// Outputs of the closed-loop formation commands (issue 14): the trim, the design with its mode accounting, and a
/// run's summary and time series, named by the scenario's craft names (docs/n-craft-control.md).
#include <nlohmann/json.hpp>
#include <string>

#include "emff/io/formation_scenario.hpp"
#include "emff/sim/designed_formation.hpp"
#include "emff/sim/formation_boundary.hpp"

namespace emff::io {

/// A chart coordinate's name with the craft's name from the scenario: "beta.theta_3", "alpha.drho_x".
std::string formation_coordinate_name(const FormationScenario& scenario, const model::RotatingFrameChart& chart,
                                      int index);

/// A divergence bound's name with the craft's name from the scenario: "sc2.body_rate" → "centre.body_rate".
std::string formation_bound_label(const FormationScenario& scenario, const std::string& bound);

/// The steady spin: spin, centre-of-mass shift, per craft its place, dipole (G and body), torque, wheel rates and
/// momenta, motor torques; the residuals and how the least-norm search went.
nlohmann::json formation_trim_to_json(const FormationScenario& scenario, const sim::DesignedFormation& f);

/// `emff design --json` for a formation: the trim, the linearization's split (kept, dropped, centre of mass), the
/// scaled PBH verdict, the Riccati diagnostics, closed_loop_eigenvalues (every chart coordinate: the designed ones,
/// then the centre of mass's six, then a 0 per dropped coordinate) with their origins, and the gain's size.
nlohmann::json formation_design_to_json(const FormationScenario& scenario, const sim::DesignedFormation& f);

/// `emff simulate --json` for a closed-loop formation: converged, the verdict, the momentum budget, nonlinear minus
/// linear, the loop at the final state, the integrator's statistics.
nlohmann::json formation_closed_loop_summary_json(const FormationScenario& scenario, const sim::DesignedFormation& f,
                                                  const sim::FormationClosedLoopResult& r);

/// `emff boundary --json` for a formation: the direction and range, the reach of the bounds, the critical offset
/// and its bracket, the failure there, the transitions and every trial.
nlohmann::json formation_boundary_json(const FormationScenario& scenario, const sim::DesignedFormation& f,
                                       const sim::FormationClosedLoopOptions& options,
                                       const sim::FormationBoundaryScan& b);

/// time_s, then every chart coordinate of the nonlinear run, then of the linear one ("linear." prefix), then the
/// applied inputs ("<craft>.mu_1_Am2", …, "<craft>.motor_3_Nm").
std::string formation_closed_loop_csv(const FormationScenario& scenario, const sim::DesignedFormation& f,
                                      const sim::FormationClosedLoopResult& r);

}  // namespace emff::io
