#pragma once
/// What happened to a closed-loop run, in words every analysis shares (the run, the boundary scan, the maps, the
/// sweeps and the Monte Carlo samples), whichever plant it ran on (docs/simulation.md, "Verdicts").
#include <optional>
#include <string>

namespace emff::sim {

/// What happened to the nonlinear closed loop.
enum class Verdict {
  kConverged,            ///< settled on a closed-loop-stable equilibrium
  kDiverged,             ///< did not come back: crossed a divergence bound, or blew up (time and bound in Outcome)
  kLimitExceeded,        ///< crossed a deviation limit the scenario made a failure criterion
  kUnstableEquilibrium,  ///< reached the horizon near an equilibrium whose closed-loop linearization is unstable
  kNotSettled,           ///< reached the horizon, equilibrium stable, deviation not yet below the convergence bar
  kStepLimit,            ///< CVODE needed more than max_steps between two outputs (a runaway or a very slow run)
  kTimeLimit,            ///< the run took longer than integrator.max_wall_time_s
  kSolverFailure,        ///< any other CVODE failure
};
/// "converged", "diverged", "limit_exceeded", "unstable_equilibrium", "not_settled", "step_limit", "time_limit",
/// "solver_failure".
const char* to_string(Verdict verdict);

/// Whether a verdict says the loop holds, fails, or cannot tell.
enum class VerdictClass { kPass, kFail, kUnresolved };
VerdictClass classify(Verdict verdict);
const char* to_string(VerdictClass verdict_class);  ///< "pass", "fail", "unresolved"

/// Why a run failed, from a fixed vocabulary (docs/simulation.md, "Causes").
enum class CauseKind {
  kSaturation,           ///< an actuator held at its limit before the failure (`actuator`, `saturated_s`), then `then`
  kRunaway,              ///< a transient that did not come back (`bound`): a runaway rate, an attitude, a blow-up
  kCollision,            ///< two craft closer than the collision bound (`bound` names them)
  kEscape,               ///< two craft farther apart than the escape bound
  kUnstableEquilibrium,  ///< the run ended on an equilibrium whose closed loop is unstable (`modes`)
  kCriterion,            ///< a deviation limit the scenario made a failure criterion (`bound`, `criterion`)
  kSolverFailure,        ///< the integrator stopped (step or wall-time limit, or another CVODE failure)
};
/// "saturation", "runaway", "collision", "escape", "unstable_equilibrium", "criterion", "solver_failure".
const char* to_string(CauseKind kind);

struct FailureCause {
  CauseKind kind = CauseKind::kRunaway;
  std::string bound;         ///< the bound crossed (runaway, collision, escape, criterion; and under a saturation)
  std::string criterion;     ///< for kCriterion: the scenario's key ("rate_per_s", "angle_rad", "separation_fraction")
  std::string modes;         ///< for kUnstableEquilibrium: the dominant DOFs of its unstable modes
  std::string actuator;      ///< for kSaturation: the actuator saturated longest before the failure
  double saturated_s = 0.0;  ///< for kSaturation: how long it was held at its limit before the failure
  std::optional<CauseKind> then;  ///< for kSaturation: what the failure then was
  std::string detail;             ///< one sentence for people
};

struct Outcome {
  Verdict verdict = Verdict::kSolverFailure;
  std::optional<double> diverged_at_s;  ///< the root time, if a divergence bound was crossed
  /// The bound crossed first ("r", "alpha3_dot" for the pair; "<craft>.body_rate" for a formation), empty if none.
  std::string first_failing_bound;
  std::string solver_flag;  ///< CVODE's flag for kStepLimit, kTimeLimit and kSolverFailure
  std::string solver_message;
  double final_scaled_deviation = 0.0;  ///< the plant's scaled deviation where the run ended
  /// When the run settled (RunOptions::settling_fraction): the end of the internal step after the last dense sample
  /// above the bar, so it errs late by at most one sample spacing (a quarter step). Unset if it ended above the bar.
  std::optional<double> settling_time_s;
  double initial_scaled_deviation = 0.0;  ///< of the start actually used (with the perturbation)
  std::optional<FailureCause> cause;      ///< set for every failure (VerdictClass::kFail) and solver failure
  [[nodiscard]] bool converged() const { return verdict == Verdict::kConverged; }
  [[nodiscard]] bool solver_failed() const {
    return verdict == Verdict::kStepLimit || verdict == Verdict::kTimeLimit || verdict == Verdict::kSolverFailure;
  }
};

}  // namespace emff::sim
