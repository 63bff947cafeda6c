#pragma once
/// The stability boundary of a formation's closed loop (issue 14; docs/n-craft-control.md §6): the verdict along a
/// one-parameter family of starts, with scan_verdicts' grid and bisections.
/// - kExpansion: the array expanded about its centre of mass by p % (formation_expansion). For the pair this is the
///   paper's radial offset Δr(0) in percent of r0 (Sec. V: 35 % converges, 40 % does not).
/// - kScaledStart: p % of a given start (the scenario's own), so 100 % is that start.
/// The scan's range defaults to just inside the divergence bounds, ±(reach − 0.5) %, with reach the percent at which
/// the start meets the first bound (formation_bound_reach): 89.5 % for the pair's expansion, as for the paper's scan.
/// There is no final-equilibrium prediction beside it: the formation's frame turns at the nominal rate and its
/// RW-1/2 are torque sources, so a run that converges returns to the trim itself; each trial's loop linearized where
/// it ended is in its verdict.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "emff/sim/formation_closed_loop.hpp"
#include "emff/sim/verdict_scan.hpp"

namespace emff::sim {

enum class FormationScanDirection { kExpansion, kScaledStart };
const char* to_string(FormationScanDirection direction);  ///< "expansion", "start"

struct FormationBoundaryOptions {
  FormationScanDirection direction = FormationScanDirection::kExpansion;
  /// The start that kScaledStart scales, in chart coordinates (size chart.size()); must be empty for kExpansion.
  Eigen::VectorXd start;
  std::optional<double> low_percent, high_percent;  ///< unset: ±(reach − 0.5) %
  double grid_step_percent = 2.5;
  double precision_percent = 0.5;
  TaskRunner run_tasks;  ///< runs each batch of trials (the grid, a round of bisection) on threads; unset: serially
};

struct FormationBoundaryTrial {
  double offset_percent = 0.0;
  Verdict verdict = Verdict::kSolverFailure;
  std::string first_failing_dof;        ///< for kDiverged: the bound crossed first ("sc2.body_rate")
  std::optional<double> diverged_at_s;  ///< for kDiverged
  /// For runs that reached the horizon: the largest real part of the loop linearized at the final state.
  std::optional<double> final_spectral_abscissa;
  double final_scaled_deviation = 0.0;
  double final_time_s = 0.0;
  std::string solver_message;  ///< for kStepLimit, kTimeLimit and kSolverFailure
  long steps = 0;
  [[nodiscard]] VerdictClass verdict_class() const { return classify(verdict); }
};

struct FormationBoundaryScan {
  FormationScanDirection direction = FormationScanDirection::kExpansion;
  double low_percent = 0.0, high_percent = 0.0, grid_step_percent = 0.0, precision_percent = 0.0;
  double reach_percent = 0.0;                     ///< where the start meets its first divergence bound
  std::string reach_bound;                        ///< that bound
  std::vector<FormationBoundaryTrial> trials;     ///< every run, sorted by offset
  std::vector<BoundaryTransition> transitions;    ///< in increasing offset
  std::optional<double> critical_offset_percent;  ///< as VerdictScan's
  std::optional<BoundaryTransition> critical_bracket;
  std::optional<FormationBoundaryTrial> critical_failure;
  bool fails_at_low_end = false;
  bool nothing_fails = false;
  int unresolved = 0;
  double wall_time_s = 0.0;
};

/// Runs the scan. `options` (perturbation, horizon, tolerances, bounds) applies to every trial; its
/// initial_deviation must be empty (the scan sets the start). Throws std::invalid_argument for a bad range, a range
/// beyond the bounds, a kScaledStart without a start (or a start of zero) or a kExpansion with one.
FormationBoundaryScan scan_formation_boundary(const FormationLoop& loop, const FormationClosedLoopOptions& options,
                                              const FormationBoundaryOptions& scan);

}  // namespace emff::sim
