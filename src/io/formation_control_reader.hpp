#pragma once
// The closed-loop tables of a formation scenario: [spin], [control] (cost levels and default weights) and a craft's
// [spacecraft.weights] (docs/scenarios.md, "Closed-loop formations").
#include <toml++/toml.h>

#include "emff/io/formation_scenario.hpp"
#include "toml_reader.hpp"

namespace emff::io::detail {

/// [spin] and [control]; the weights are the defaults every craft starts from (weights.craft[0]), and
/// weights.given[0] says which families [control.weights] gave (the table is optional: without it none).
FormationControl read_formation_control(TableReader& root);

/// A craft's weights: `defaults` with the keys `t` gives replaced, each marked in `given`.
control::CraftLqrWeights read_craft_weights(TableReader& t, control::CraftLqrWeights defaults,
                                            control::CraftWeightsGiven& given);

}  // namespace emff::io::detail
