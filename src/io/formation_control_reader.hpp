#pragma once
// The closed-loop tables of a formation scenario: [spin], [control] (cost levels and default weights), the closed-loop
// keys of [simulation], and a craft's [spacecraft.weights] (docs/scenarios.md, "Closed-loop formations").
#include <toml++/toml.h>

#include "emff/io/formation_scenario.hpp"
#include "toml_reader.hpp"

namespace emff::io::detail {

/// [spin] and [control]; the weights are the defaults every craft starts from.
FormationControl read_formation_control(TableReader& root);

/// The keys of [simulation] that a closed-loop run reads; the open-loop ones (absolute tolerances, close_approach_m)
/// are refused with the reason.
void read_closed_loop_simulation(TableReader& t, sim::FormationClosedLoopOptions& o);

/// A craft's weights: `defaults` with the keys `t` gives replaced.
control::CraftLqrWeights read_craft_weights(TableReader& t, control::CraftLqrWeights defaults);

}  // namespace emff::io::detail
