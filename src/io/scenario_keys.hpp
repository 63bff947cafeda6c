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
  /// offsets_percent: |value| below this (the pair: 100 × divergence_separation_fraction)
  std::function<double(const ScenarioCommon&)> max_offset_percent;
  std::string offset_reason;
};

/// [simulation]'s keys that every closed-loop run reads (horizon, output grid, solver, limits, divergence bounds,
/// convergence, perturbation, offsets_percent), into `out.simulation`, `out.limits` and `out.offsets_percent`. It
/// leaves [simulation.initial] and any other key to the caller (reject_unknown_keys is the caller's).
void read_run_keys(TableReader& t, const SharedKeyRules& rules, ScenarioCommon& out);

/// [coils]: the coils as built, the plant's force model, and the dipole limit the design implies (refused beside
/// [simulation] dipole_limit_Am2).
void read_coils(TableReader& t, const SharedKeyRules& rules, ScenarioCommon& out);

/// [montecarlo]: samples, seed and [montecarlo.dispersions], one inline table per scenario key. The keys' own ranges
/// are checked when a Monte Carlo run starts (ensemble::check_dispersions), not at every load.
void read_montecarlo(TableReader& t, const toml::table& document, MonteCarloSpec& spec);

}  // namespace emff::io::detail
