#pragma once
/// What only a formation's design has to say (`emff design --json` on a formation): the trim, the linearization's
/// split (kept, dropped, centre of mass) and the design's mode accounting, named by the scenario's craft names
/// (docs/n-craft-control.md). A formation's runs and scans are written by io/run_output.hpp and
/// io/boundary_output.hpp, as the pair's are.
#include <nlohmann/json.hpp>
#include <string>

#include "emff/io/formation_scenario.hpp"
#include "emff/sim/designed_formation.hpp"

namespace emff::io {

/// A chart coordinate's name with the craft's name from the scenario: "beta.theta_3", "alpha.drho_x".
std::string formation_coordinate_name(const FormationScenario& scenario, const model::RotatingFrameChart& chart,
                                      int index);

/// The steady spin: spin, centre-of-mass shift, per craft its place, dipole (G and body), torque, wheel rates and
/// momenta, motor torques; the residuals and how the least-norm search went.
nlohmann::json formation_trim_to_json(const FormationScenario& scenario, const model::FormationTrim& trim,
                                      double equilibrium_residual);

/// `emff design --json` for a formation: the trim, the linearization's split (kept, dropped, centre of mass), the
/// scaled PBH verdict, the Riccati diagnostics, closed_loop_eigenvalues (every chart coordinate: the designed ones,
/// then the centre of mass's six, then a 0 per dropped coordinate) with their origins, and the gain's size.
nlohmann::json formation_design_to_json(const FormationScenario& scenario, const sim::DesignedFormation& f);
/// Each craft's weights by name, and which families came from the array (Bryson's rule) rather than the scenario.
nlohmann::json formation_weights_to_json(const FormationScenario& scenario, const control::FormationLqrWeights& w);

/// `emff analyze --json` for a closed-loop formation: the trim, the reduced open loop's spectrum with each mode's
/// dominant coordinates, the scaled controllability of the reduced system, and per craft and axis the actuators as
/// built against what the trim needs of them.
nlohmann::json formation_analysis_to_json(const FormationScenario& scenario, const model::FormationTrim& trim,
                                          const model::RotatingFrameChart& chart,
                                          const linear::FormationLinearization& lin);

}  // namespace emff::io
