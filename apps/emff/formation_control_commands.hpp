#pragma once
// The closed-loop formation branches of `emff design` and `emff simulate` (formation_control_commands.cpp).
#include <string>

#include "commands.hpp"
#include "run_options.hpp"

namespace emff::cli {

/// True when `path` names a readable scenario file with a [formation] table; an unreadable one is left to the paper
/// reader, which refuses it with the usual message.
bool names_formation_scenario(const std::string& path);
/// `emff design` on a formation scenario (refused for an open-loop one).
void design_formation_scenario(const ScenarioOption& option, const std::string& cost, bool json);
/// `emff simulate` on a closed-loop formation scenario.
void simulate_formation_closed_loop_scenario(const RunOptions& o);

}  // namespace emff::cli
