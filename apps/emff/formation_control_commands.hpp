#pragma once
// The closed-loop formation branches of `emff design` and `emff simulate` (formation_control_commands.cpp).
#include <memory>
#include <string>

#include "commands.hpp"
#include "emff/io/formation_scenario.hpp"
#include "emff/sim/designed_formation.hpp"
#include "run_options.hpp"

namespace emff::cli {

/// True when `path` names a readable scenario file with a [formation] table; an unreadable one is left to the paper
/// reader, which refuses it with the usual message.
bool names_formation_scenario(const std::string& path);
/// `emff design` on a formation scenario (refused for an open-loop one).
void design_formation_scenario(const ScenarioOption& option, const std::string& cost, bool json);
/// `emff simulate` on a closed-loop formation scenario.
void simulate_formation_closed_loop_scenario(const RunOptions& o);

/// `emff boundary` on a closed-loop formation scenario: `along` is "expansion" or "start"; the trials run on
/// `threads` threads (0: all cores).
void boundary_formation_scenario(const RunOptions& o, const std::string& along, int threads);

/// The scenario's closed-loop options with --horizon, --rtol, --method, --perturbation, --seed and the caps applied.
sim::FormationClosedLoopOptions formation_run_options(const RunOptions& o, const io::FormationScenario& scenario);
/// Trim, linearize and design at `cost` (empty: the scenario's default); the refusals name the file.
std::unique_ptr<sim::DesignedFormation> design_formation_scenario_at(const io::FormationScenario& scenario,
                                                                     const std::string& cost);

}  // namespace emff::cli
