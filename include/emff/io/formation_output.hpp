#pragma once
/// CSV time series and the JSON summary of an open-loop formation run (`emff simulate` on a formation scenario;
/// column names and keys in docs/scenarios.md, "Formation scenarios").
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "emff/io/formation_scenario.hpp"
#include "emff/sim/formation_simulation.hpp"

namespace emff::io {

/// The 16 per-craft state column suffixes in the model's order ("r_x_m", …, "wheel_3_rad_s"); inertial x y z for
/// position and velocity, body axes 1 2 3 for the rates.
const std::vector<std::string>& formation_state_column_suffixes();

/// time_s, then <name>.<suffix> for every craft and state; full double precision.
std::string formation_states_csv(const FormationScenario& scenario, const sim::FormationSimulationResult& result);

/// time_s, P_x_Ns … P_z_Ns, H_x_kg_m2_s … H_z_kg_m2_s, E_J, then <name>.q_norm for every craft.
std::string formation_invariants_csv(const FormationScenario& scenario, const sim::FormationSimulationResult& result);

/// Scenario source and SHA-256, N, names, settings, solver status and statistics, conservation drifts.
nlohmann::json formation_summary_json(const FormationScenario& scenario, const sim::FormationSimulationResult& result);

}  // namespace emff::io
