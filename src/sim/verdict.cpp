#include "emff/sim/verdict.hpp"

namespace emff::sim {

const char* to_string(Verdict verdict) {
  switch (verdict) {
    case Verdict::kConverged:
      return "converged";
    case Verdict::kDiverged:
      return "diverged";
    case Verdict::kLimitExceeded:
      return "limit_exceeded";
    case Verdict::kUnstableEquilibrium:
      return "unstable_equilibrium";
    case Verdict::kNotSettled:
      return "not_settled";
    case Verdict::kStepLimit:
      return "step_limit";
    case Verdict::kTimeLimit:
      return "time_limit";
    case Verdict::kSolverFailure:
      return "solver_failure";
  }
  return "unknown";
}

VerdictClass classify(Verdict verdict) {
  switch (verdict) {
    case Verdict::kConverged:
      return VerdictClass::kPass;
    case Verdict::kDiverged:
    case Verdict::kLimitExceeded:
    case Verdict::kUnstableEquilibrium:
      return VerdictClass::kFail;
    case Verdict::kNotSettled:
    case Verdict::kStepLimit:
    case Verdict::kTimeLimit:
    case Verdict::kSolverFailure:
      return VerdictClass::kUnresolved;
  }
  return VerdictClass::kUnresolved;
}

const char* to_string(VerdictClass verdict_class) {
  switch (verdict_class) {
    case VerdictClass::kPass:
      return "pass";
    case VerdictClass::kFail:
      return "fail";
    case VerdictClass::kUnresolved:
      return "unresolved";
  }
  return "unknown";
}

const char* to_string(CauseKind kind) {
  switch (kind) {
    case CauseKind::kSaturation:
      return "saturation";
    case CauseKind::kRunaway:
      return "runaway";
    case CauseKind::kCollision:
      return "collision";
    case CauseKind::kEscape:
      return "escape";
    case CauseKind::kUnstableEquilibrium:
      return "unstable_equilibrium";
    case CauseKind::kCriterion:
      return "criterion";
    case CauseKind::kSolverFailure:
      return "solver_failure";
  }
  return "unknown";
}

}  // namespace emff::sim
