#pragma once
/// The actuators as built against the trim, for `emff analyze --json` and the Python module's analyze:
/// each limit beside what the steady spin needs of it (the trim dipole, Eq. 49; RW-3's rate, Eqs. 56-57), the plant's
/// force model, and with [coils] the ratio of the coils' exact attraction at the nominal separation to the dipoles'.
#include <nlohmann/json.hpp>

#include "emff/io/pair_scenario.hpp"
#include "emff/model/steady_spin.hpp"

namespace emff::io {

nlohmann::json actuators_to_json(const PairScenario& scenario, const model::SteadySpin& trim);

}  // namespace emff::io
