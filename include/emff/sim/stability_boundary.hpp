#pragma once
/// The stability boundary in the initial radial offset (paper Sec. V: 35 % converges, 40 % does not), found by a scan
/// rather than one bisection: the offsets from which the loop converges need not form one interval from 0 (a lower
/// RW-3 torque weight already gives converge, diverge, converge), so a grid over the whole physical range comes
/// first and every change of verdict is then bisected (scan_verdicts). Beside it, the prediction from the final
/// equilibrium.
#include <optional>
#include <string>
#include <vector>

#include "emff/sim/closed_loop_simulation.hpp"
#include "emff/sim/final_equilibrium.hpp"
#include "emff/sim/verdict_scan.hpp"

namespace emff::sim {

struct BoundaryScanOptions {
  /// The range of Δr(0) in percent of r0. Unset: just inside the divergence bounds (the collision bound inward, the
  /// escape bound outward), ±(100 · radius_fraction − 0.5).
  std::optional<double> low_percent, high_percent;
  double grid_step_percent = 2.5;  ///< spacing of the first scan
  double precision_percent = 0.5;  ///< every transition is bisected to this width
  TaskRunner run_tasks;  ///< runs each batch of trials (the grid, a round of bisection) on threads; unset: serially
};

/// One simulated start.
struct BoundaryTrial {
  double offset_percent = 0.0;
  Verdict verdict = Verdict::kSolverFailure;
  std::string first_failing_dof;        ///< for kDiverged: the bound crossed first
  std::optional<double> diverged_at_s;  ///< for kDiverged
  /// For kUnstableEquilibrium: the dominant DOFs of the unstable modes (e.g. "alpha1 beta1").
  std::string unstable_mode_dofs;
  Eigen::Vector2d final_wheel_momenta_Nms = Eigen::Vector2d::Zero();  ///< h_A, h_B where the run ended
  std::string solver_message;                                         ///< for kStepLimit and kSolverFailure
  long steps = 0;
  [[nodiscard]] VerdictClass verdict_class() const { return classify(verdict); }
};

struct BoundaryScan {
  double low_percent = 0.0, high_percent = 0.0, grid_step_percent = 0.0, precision_percent = 0.0;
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
  StableOffsetPrediction prediction;  ///< the final-equilibrium prediction over the same range
  double wall_time_s = 0.0;
};

/// Runs the scan: options.initial (other than Δr, which the scan sets) and the perturbation apply to every trial.
/// Throws std::invalid_argument for a bad range or an initial Δr given in options.
BoundaryScan scan_stability_boundary(const ClosedLoop& loop, const linear::Linearization& linearization,
                                     const SimulationOptions& options, const BoundaryScanOptions& scan);

}  // namespace emff::sim
