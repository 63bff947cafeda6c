#pragma once
/// A scenario of either kind designed at one cost level, behind the closed-loop engine's interface: what every
/// closed-loop command runs (`emff simulate`, `boundary`, `roa`, `sweep`, `montecarlo`, `near-field`) and what the
/// Python module's functions take. The pair is trimmed, linearized and designed as the paper does (Secs. III-IV); a
/// formation by the N-craft path (docs/n-craft-control.md). Both become a sim::ClosedLoopPlant with the scenario's
/// limits and force model.
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>

#include "emff/control/steady_spin_lqr.hpp"
#include "emff/io/scenario.hpp"
#include "emff/linear/linearize.hpp"
#include "emff/model/two_craft_model.hpp"
#include "emff/sim/closed_loop_plant.hpp"
#include "emff/sim/designed_formation.hpp"
#include "emff/sim/run_options.hpp"

namespace emff::ensemble {

/// The paper's design objects, for what only the pair reports (its LQR design, its spectrum).
struct PairDesign {
  model::TwoCraftModel model;
  linear::Linearization linearization;
  control::SteadySpinLqr design;
};

struct ClosedLoopCase {
  io::Scenario scenario;
  std::string level;
  std::shared_ptr<const sim::ClosedLoopPlant> plant;
  std::shared_ptr<const PairDesign> pair;                   ///< set for a pair scenario
  std::shared_ptr<const sim::DesignedFormation> formation;  ///< set for a formation

  /// The scenario's [simulation] settings (the start left empty).
  [[nodiscard]] const sim::RunOptions& run_options() const { return scenario.common().simulation; }
  /// The scenario's start in the plant's start coordinates (zero when it gives none).
  [[nodiscard]] Eigen::VectorXd scenario_start() const;
  /// What a run starts from when the command line gives no start: the scenario's, else for the pair the paper's
  /// Δr = 10 % of r0, else the nominal.
  [[nodiscard]] Eigen::VectorXd default_start() const;
};

/// Trims, linearizes and designs at `level` (empty: the scenario's default) and makes the plant with the scenario's
/// limits and force model. Throws std::invalid_argument for an unknown level or an open-loop formation, what the trim
/// and the design throw, and io::ScenarioError when a formation's trim needs more than its hardware's limits.
ClosedLoopCase prepare_case(io::Scenario scenario, const std::string& level);

/// The case's design on a plant with another force model: the point dipoles (unset) or these coils' exact fields; the
/// limits stay the scenario's. `emff near-field` runs both.
std::shared_ptr<const sim::ClosedLoopPlant> plant_with_force_model(const ClosedLoopCase& c,
                                                                   const std::optional<model::CoilGeometry>& coils);

/// The nominal case's design (its trim, reference trajectory and gain, computed once) on another scenario's plant:
/// its spacecraft (masses, inertias, wheel inertias), actuator limits, force model, run settings and start. This is
/// the nominal controller on dispersed spacecraft of a Monte Carlo sample, and `emff simulate --design-from`. Throws
/// std::invalid_argument naming what differs when the scenario moves the design's operating point (the pair's
/// radius or spin; a formation's craft, places, attitudes, spin or trim) or changes which wheels store momentum.
ClosedLoopCase with_scenario(const ClosedLoopCase& nominal, io::Scenario scenario);

}  // namespace emff::ensemble
