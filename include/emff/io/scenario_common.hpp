#pragma once
/// What every closed-loop scenario says, whichever its kind: the keys the paper's pair (io/pair_scenario.hpp) and a
/// formation (io/formation_scenario.hpp) share, read by the same code from the same tables (docs/scenarios.md): the
/// run's settings and start ([simulation], [simulation.initial]), the actuators' limits, the coils ([coils]) and the
/// Monte Carlo dispersions ([montecarlo]).
#include <optional>
#include <string>
#include <vector>

#include "emff/io/montecarlo_spec.hpp"
#include "emff/io/scenario_error.hpp"
#include "emff/io/scenario_overrides.hpp"
#include "emff/model/parameters.hpp"
#include "emff/sim/actuator_limits.hpp"
#include "emff/sim/closed_loop_plant.hpp"
#include "emff/sim/run_options.hpp"
#include "emff/sizing/coil_design.hpp"

namespace emff::io {

struct ScenarioCommon {
  std::string source;     ///< file path, or "<embedded paper scenario>"
  std::string text;       ///< the scenario as run (hashed into reports): the file's text, or with overrides the
                          ///< document they produced, headed by a comment that lists them
  std::string file_text;  ///< the TOML text as read, before any override
  std::vector<Override> overrides;  ///< --set and the like, in the order applied
  /// [simulation]: horizon, output grid, solver, divergence bounds, convergence, perturbation (its start is empty:
  /// `start` below holds the scenario's).
  sim::RunOptions simulation;
  /// The scenario's start by start-axis name (sim::ClosedLoopPlant::start_axes): [simulation.initial], and a
  /// formation's per-craft initial_* keys. Unset when the file gives none (`emff simulate` then starts the pair at
  /// Δr = 10 % of r0, a formation at its nominal).
  std::optional<sim::NamedValues> start;
  /// [simulation] offsets_percent: the expansions (for the pair, Δr(0) in % of r0) of the report's runs and of
  /// `emff near-field`.
  std::vector<double> offsets_percent;
  sim::ActuatorLimits limits;  ///< [simulation] and [coils] limits, and a formation craft's own
  /// [coils]: each craft's coils as built (docs/near-field.md). Unset: no [coils] table (point dipoles, no design).
  std::optional<sizing::CoilDesign> coil_design;
  model::ForceModel force_model = model::ForceModel::kFarField;  ///< [coils] force_model
  std::optional<model::CoilGeometry> near_field_coils;           ///< the coils, when force_model is near field
  /// [montecarlo]: the dispersions of `emff montecarlo` (none if the file has no such table). The means default to
  /// the scenario's nominal values (0 for a start).
  MonteCarloSpec montecarlo;
};

}  // namespace emff::io
