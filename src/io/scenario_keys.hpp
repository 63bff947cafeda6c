#pragma once
// The keys both kinds of scenario share (io/scenario_common.hpp; docs/scenarios.md), read by one piece of code: the
// run's settings and limits in [simulation], the start table [simulation.initial]'s numbers, [coils] and [montecarlo].
#include <toml++/toml.h>

#include <functional>
#include <string>

#include "emff/io/scenario_common.hpp"
#include "toml_reader.hpp"

namespace emff::io::detail {

/// What differs between the kinds in the keys they share.
struct SharedKeyRules {
  double max_angle_rad = 1.5;  ///< divergence_angle_rad's upper end
  std::string angle_reason;    ///< why (the pair: gimbal lock at π/2; a formation: its chart of attitudes ends at π)
  double max_coil_radius_m = 0.0;  ///< [coils] radius_m must stay below this
  std::string coil_radius_reason;  ///< why (the craft's coils must not overlap)
  /// offsets_percent: the range (exclusive, low < 0 < high) they must lie in (the pair: the collision and escape
  /// bounds, −100 × divergence_separation_fraction to 100 × divergence_escape_fraction)
  std::function<std::pair<double, double>(const ScenarioCommon&)> offset_range_percent;
  std::string offset_reason;
};

/// [simulation]'s keys that every closed-loop run reads (horizon, output grid, solver, limits, divergence bounds,
/// convergence, perturbation, offsets_percent) and its table [simulation.limits] (the deviation limits and which are
/// failure criteria), into `out.simulation`, `out.limits` and `out.offsets_percent`. It leaves
/// [simulation.initial] and any other key to the caller (reject_unknown_keys is the caller's).
void read_run_keys(TableReader& t, const SharedKeyRules& rules, ScenarioCommon& out);

/// A craft's own limits in its table: `dipole_limit_Am2` and `torque_limit_Nm` each a number (every body axis) or
/// three (coils 1-3; wheel motors RW-1, RW-2, RW-3), and `wheel_speed_limit_rpm` a number or, where
/// `speed_per_axis`, three (the pair's only momentum wheel is RW-3: a number). Absent keys leave the array's.
sim::CraftActuatorLimits read_craft_limits(TableReader& t, bool speed_per_axis);

/// [coils]: the coils as built, the plant's force model, and the dipole limit the design implies (refused beside
/// [simulation] dipole_limit_Am2).
void read_coils(TableReader& t, const SharedKeyRules& rules, ScenarioCommon& out);

/// [montecarlo]: samples, seed and [montecarlo.dispersions], one inline table per scenario key. The keys' own ranges
/// are checked when a Monte Carlo run starts (ensemble::check_dispersions), not at every load.
void read_montecarlo(TableReader& t, const toml::table& document, MonteCarloSpec& spec);

}  // namespace emff::io::detail
