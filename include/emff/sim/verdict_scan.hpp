#pragma once
/// The search behind every stability boundary (the paper's radial offset, a formation's expansion): over a
/// one-parameter family of starts, a grid over the whole range first, then every change of verdict class between
/// neighbours bisected to a precision, because the starts that converge need not form one interval from 0 (a lower
/// RW-3 torque weight already gives converge, diverge, converge). It knows offsets and verdict classes only; what a
/// trial runs is the caller's.
#include <cstddef>
#include <functional>
#include <map>
#include <optional>
#include <vector>

#include "emff/sim/verdict.hpp"

namespace emff::sim {

/// Where the verdict changes between two neighbouring trials, narrowed to the precision.
struct BoundaryTransition {
  double below_percent = 0.0, above_percent = 0.0;  ///< the bracketing offsets
  VerdictClass below = VerdictClass::kPass, above = VerdictClass::kFail;
  [[nodiscard]] double at_percent() const { return 0.5 * (below_percent + above_percent); }
};

struct VerdictScanRange {
  double low_percent = 0.0, high_percent = 0.0;
  double grid_step_percent = 2.5;  ///< spacing of the first scan
  double precision_percent = 0.5;  ///< every transition is bisected to this width
};

struct VerdictScan {
  std::vector<double> offsets_percent;          ///< every trial, increasing
  std::vector<VerdictClass> classes;            ///< the verdict class of each
  std::vector<BoundaryTransition> transitions;  ///< in increasing offset
  /// The smallest outward offset from which the loop fails: the middle of the bracket between the last trial at or
  /// above 0 that does not fail and the first that fails (0 if the trial at 0 fails). Unset when nothing fails
  /// outward in range, and when the range starts above 0 with a failing trial (then fails_at_low_end).
  std::optional<double> critical_offset_percent;
  std::optional<BoundaryTransition> critical_bracket;
  std::optional<std::size_t> critical_failure;  ///< index of the first failing trial at or above 0
  bool fails_at_low_end = false;
  bool nothing_fails = false;  ///< no trial in the whole range failed
  int unresolved = 0;          ///< trials that could not be decided
};

/// Runs task(k) for every k < count, in any order and on any threads, and returns when all have finished (rethrowing
/// a task's exception). Unset: one after another on the calling thread. (The ensemble layer's parallel_for is one.)
using TaskRunner = std::function<void(std::size_t count, const std::function<void(std::size_t)>& task)>;

/// Throws std::invalid_argument for a bad range (low ≥ high, a step or precision ≤ 0, anything non-finite).
void check_scan_range(const VerdictScanRange& range);

/// Runs the grid (both ends and every whole multiple of the step between them, so that 0 is a trial when in range)
/// and the bisections. `classify_at` is called once per distinct offset. Checks the range first (check_scan_range).
/// With `run_tasks`, the grid's trials run as one batch and each round of bisection (the midpoints of every open
/// bracket) as another, so `classify_at` must be safe to call from several threads; the trials, and so the result,
/// are the same as one after another, since each bracket is narrowed on its own.
VerdictScan scan_verdicts(const VerdictScanRange& range, const std::function<VerdictClass(double)>& classify_at,
                          const TaskRunner& run_tasks = {});

/// Fills the fields every boundary scan shares (range, trials by offset, transitions, the critical offset and its
/// failure, the flags) from `found`, taking each trial's record from `trials` by its offset.
template <class Scan, class Trial>
void copy_verdict_scan(const VerdictScanRange& range, const VerdictScan& found, const std::map<double, Trial>& trials,
                       Scan& out) {
  out.low_percent = range.low_percent;
  out.high_percent = range.high_percent;
  out.grid_step_percent = range.grid_step_percent;
  out.precision_percent = range.precision_percent;
  out.trials.clear();
  for (const double p : found.offsets_percent) out.trials.push_back(trials.at(p));
  out.transitions = found.transitions;
  out.critical_offset_percent = found.critical_offset_percent;
  out.critical_bracket = found.critical_bracket;
  if (found.critical_failure) out.critical_failure = out.trials[*found.critical_failure];
  out.fails_at_low_end = found.fails_at_low_end;
  out.nothing_fails = found.nothing_fails;
  out.unresolved = found.unresolved;
}

}  // namespace emff::sim
