#pragma once
/// The stability boundary of any closed loop along a one-parameter family of starts (paper Sec. V: 35 % converges,
/// 40 % does not), found by a scan rather than one bisection: the starts from which the loop converges need not form
/// one interval from 0 (a lower RW-3 torque weight already gives converge, diverge, converge), so a grid over the
/// whole range comes first and every change of verdict is then bisected (scan_verdicts). Two families:
/// - kExpansion: the array expanded about its centre of mass by p % (ClosedLoopPlant::expansion; for the pair the
///   paper's radial offset Δr(0) in percent of r0), on top of a fixed base start;
/// - kScaledStart: p % of a given start, so 100 % is that start.
/// The range defaults to just inside the divergence bounds, from −(inward reach − 0.5) % to (outward reach − 0.5) %,
/// with each reach the percent at which the family meets its first bound (the paper's scan: the collision bound at
/// −90 %, the escape bound at 300 %, so −89.5 % to 299.5 %). Beside the trials, where the plant predicts the
/// equilibrium a run ends on, the offsets whose predicted equilibrium is stable.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "emff/sim/closed_loop_plant.hpp"
#include "emff/sim/closed_loop_run.hpp"
#include "emff/sim/verdict_scan.hpp"

namespace emff::sim {

enum class ScanDirection { kExpansion, kScaledStart };
const char* to_string(ScanDirection direction);  ///< "expansion", "start"

struct BoundaryScanOptions {
  ScanDirection direction = ScanDirection::kExpansion;
  /// kExpansion: the fixed part of every start (start coordinates; empty: none), which must not itself move the craft
  /// the expansion moves. kScaledStart: the start that 100 % is (required, not zero).
  Eigen::VectorXd start;
  std::optional<double> low_percent, high_percent;  ///< unset: ±(reach − 0.5) %
  double grid_step_percent = 2.5;                   ///< spacing of the first scan
  double precision_percent = 0.5;                   ///< every transition is bisected to this width
  TaskRunner run_tasks;  ///< runs each batch of trials (the grid, a round of bisection) on threads; unset: serially
};

/// One simulated start: the run's summary at its offset.
struct BoundaryTrial : RunSummary {
  double offset_percent = 0.0;
};

/// The offsets whose predicted final equilibrium is closed-loop stable under the design (a transient can still fail
/// before the final equilibrium matters).
struct StableOffsetPrediction {
  double low_percent = 0.0, high_percent = 0.0, precision_percent = 0.0;  ///< the range searched
  struct Interval {
    double from_percent, to_percent;  ///< stable between these (edges located to precision_percent)
  };
  std::vector<Interval> stable;             ///< in increasing order
  std::vector<double> transitions_percent;  ///< where stability changes (bisection midpoints)
  /// The smallest offset at or above max(0, low) whose predicted equilibrium is not stable, if any in range (low
  /// itself when the range starts there unstable).
  std::optional<double> first_unstable_outward_percent;
  std::optional<EquilibriumStability> at_first_unstable;  ///< the equilibrium there
};

struct BoundaryScan {
  ScanDirection direction = ScanDirection::kExpansion;
  double low_percent = 0.0, high_percent = 0.0, grid_step_percent = 0.0, precision_percent = 0.0;
  double reach_percent = 0.0;                   ///< where the family meets its first divergence bound outward
  std::string reach_bound;                      ///< that bound
  std::vector<BoundaryTrial> trials;            ///< every run, sorted by offset
  std::vector<BoundaryTransition> transitions;  ///< in increasing offset
  /// The smallest outward offset from which the loop fails: the middle of the bracket between the last trial at or
  /// above 0 that does not fail and the first that fails (0 if the trial at 0 fails). Unset when nothing fails
  /// outward in range, and when the range starts above 0 with a failing trial (then fails_at_low_end).
  std::optional<double> critical_offset_percent;
  std::optional<BoundaryTransition> critical_bracket;
  std::optional<BoundaryTrial> critical_failure;  ///< the first failing trial at or above 0
  bool fails_at_low_end = false;  ///< low > 0 and the loop already fails there: the critical offset is at or below it
  bool nothing_fails = false;     ///< no trial in the whole range failed
  int unresolved = 0;             ///< trials that could not be decided
  /// The final-equilibrium prediction over the same range, where the plant predicts (ClosedLoopPlant::
  /// predicted_equilibrium).
  std::optional<StableOffsetPrediction> prediction;
  double wall_time_s = 0.0;
};

/// The failing trial that brackets a verdict change (the one on its fail side), if either side fails.
const BoundaryTrial* failing_trial(const BoundaryScan& scan, const BoundaryTransition& transition);

/// The start of offset `percent` on the scan's family.
Eigen::VectorXd boundary_start(const ClosedLoopPlant& plant, const BoundaryScanOptions& scan, double percent);

/// Runs the scan. `options` (perturbation, horizon, tolerances, bounds) applies to every trial; its start must be
/// empty (the scan sets it). Throws std::invalid_argument for a bad range, a range beyond the bounds, a kScaledStart
/// without a start (or a start of zero), or a family that moves nothing the bounds see.
BoundaryScan scan_boundary(const ClosedLoopPlant& plant, const RunOptions& options, const BoundaryScanOptions& scan);

/// The predicted final equilibrium's stability over [low, high] % of the scan's family, its changes bisected to
/// `precision_percent`. Unset when the plant has no prediction.
std::optional<StableOffsetPrediction> predict_stable_offsets(const ClosedLoopPlant& plant,
                                                             const BoundaryScanOptions& scan, double low_percent,
                                                             double high_percent, double precision_percent);

}  // namespace emff::sim
