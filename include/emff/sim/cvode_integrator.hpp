#pragma once
// Generic initial-value-problem integrator over SUNDIALS 6.4 CVODE (the role MATLAB's ode15s plays in the paper's
// Sec. V): ẋ = f(t, x), x(t₀) = x₀, output at requested times, optional root functions g(t, x) = 0, full solver
// statistics. It knows nothing about spacecraft. Design notes (ownership order, exceptions across the C boundary,
// tolerances, statistics, method choice): docs/integrator.md.
//
// Error model:
//   * invalid set-up (sizes, tolerances, times, missing callbacks)   -> std::invalid_argument, before any solving;
//   * an exception thrown by a user callback                          -> rethrown to the caller intact (same type,
//                                                                        same message) once CVode has returned;
//   * a solver failure (CV_TOO_MUCH_WORK, CV_CONV_FAILURE, non-finite -> IntegrationResult::status == kFailed with
//     right-hand side, ...)                                              flag, time reached and message; the partial
//                                                                        trajectory is kept. throw_if_failed()
//                                                                        turns it into an IntegrationError.
// SUNDIALS headers stay out of this header (the library links SUNDIALS privately).

#include <Eigen/Core>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace emff::sim {

/// Right-hand side ẋ = f(t, x): t [time unit], x size n [state units]; writes xdot, size n [state units/time unit].
/// Called on CVODE's own storage (no copy); it must not allocate if the integration is to be allocation-free.
/// Write a NaN into xdot to signal "x is outside the model's domain": CVODE retries with a smaller step (at most
/// IntegratorOptions::nonfinite_retry_limit times in a row, then the integration fails).
using RhsFunction =
    std::function<void(double t, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> xdot)>;

/// Jacobian J = ∂f/∂x at (t, x): writes jacobian, n×n column-major, J(i, j) = ∂fᵢ/∂xⱼ [1/time unit]. The matrix
/// arrives zeroed (the wrapper zeroes it before each call), so only non-zero entries need writing.
using JacobianFunction =
    std::function<void(double t, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> jacobian)>;

/// Root functions g(t, x), size root_count; CVODE locates the times where a component changes sign.
using RootFunction = std::function<void(double t, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> g)>;

/// The solution over one internal step, [start(), end()], from CVODE's interpolating polynomial (the dense output,
/// CVodeGetDky): the same accuracy as the values at the output times, which are read off the same polynomial.
/// A DenseStep is valid only during the StepObserver call that receives it.
class DenseStep {
 public:
  virtual ~DenseStep() = default;
  [[nodiscard]] virtual double start() const = 0;  ///< step start [time unit]
  [[nodiscard]] virtual double end() const = 0;    ///< step end [time unit] (a root time if the step ends at a root)
  /// x(t), size n, for start() ≤ t ≤ end() [state units] (a few ulps beyond either end are clamped, as CVODE's own
  /// interpolation allows); std::invalid_argument farther outside the step.
  virtual void state(double t, Eigen::Ref<Eigen::VectorXd> x) const = 0;
};

/// Called once per internal step, in time order, after the step is accepted; the steps tile [t₀, final_time] without
/// gaps or overlaps. The internal steps, and so what an observer sees, do not depend on the output times. It may
/// throw: the exception reaches the caller of integrate() intact.
using StepObserver = std::function<void(const DenseStep& step)>;

/// The problem ẋ = f(t, x) of dimension `size`, with an optional Jacobian, optional root functions and an optional
/// observer of every internal step.
struct OdeSystem {
  int size = 0;                ///< state dimension n ≥ 1
  RhsFunction rhs;             ///< f(t, x); required
  JacobianFunction jacobian;   ///< ∂f/∂x; optional (empty → CVODE's difference quotients when Newton is used)
  int root_count = 0;          ///< number of root functions, ≥ 0
  RootFunction roots;          ///< g(t, x), size root_count; required when root_count > 0
  StepObserver step_observer;  ///< optional: sees the dense output of every internal step (peaks, quadratures)
};

/// Linear multistep family: BDF orders 1–5 (stiff; ode15s's family) or Adams–Moulton orders 1–12 (non-stiff).
enum class Method { kBdf, kAdams };

/// Nonlinear solver for the implicit corrector equation of each step.
enum class NonlinearSolver {
  kDefault,     ///< Newton for BDF, fixed point (functional iteration) for Adams
  kNewton,      ///< modified Newton with the dense direct linear solver (needs a Jacobian: exact or DQ)
  kFixedPoint,  ///< fixed-point iteration, no Jacobian and no linear algebra (only sensible for non-stiff problems)
};

/// Where the Newton iteration's Jacobian comes from (ignored by the fixed-point solver).
enum class JacobianSource {
  kAutomatic,           ///< the user's OdeSystem::jacobian if set, else difference quotients
  kExact,               ///< the user's OdeSystem::jacobian; std::invalid_argument if it is empty
  kDifferenceQuotient,  ///< CVODE's internal dense difference quotients (n extra RHS evaluations each)
};

/// What to do when a root function changes sign.
enum class RootAction {
  kStop,      ///< record the root and stop (status kRootFound); the default
  kContinue,  ///< record the root and keep integrating to the last output time
};

/// Solver settings; every field has a usable default, the tolerances deserve a thought (docs/integrator.md).
struct IntegratorOptions {
  Method method = Method::kBdf;                                  ///< linear multistep family
  NonlinearSolver nonlinear_solver = NonlinearSolver::kDefault;  ///< see NonlinearSolver
  JacobianSource jacobian = JacobianSource::kAutomatic;          ///< see JacobianSource
  double relative_tolerance = 1e-6;                              ///< rtol > 0 [-]
  /// atol ≥ 0 per component, size n [state units], or size 1 to use one value for every component. CVODE's local
  /// error test per component i: |eᵢ| ≤ rtol·|xᵢ| + atolᵢ. Give states of different units their own atol.
  Eigen::VectorXd absolute_tolerance = Eigen::VectorXd::Constant(1, 1e-9);
  /// Most internal steps CVODE may take between two consecutive output times (CVodeSetMaxNumSteps), > 0.
  long max_steps = 10000;
  /// Most wall-clock time one integrate() call may take [s]; 0 = unlimited. Running out ends the run as a failure
  /// with flag_name "WALL_TIME_LIMIT" and the trajectory so far kept.
  double max_wall_time_s = 0.0;
  int max_order = 0;          ///< highest order used (BDF ≤ 5, Adams ≤ 12); 0 = the method's maximum
  double initial_step = 0.0;  ///< first step size > 0 [time unit]; 0 = CVODE's estimate
  double max_step = 0.0;      ///< largest |step| > 0 [time unit]; 0 = unbounded
  RootAction root_action = RootAction::kStop;  ///< see RootAction
  /// How many non-finite right-hand-side/Jacobian values in a row (without CVODE getting past the time of the last
  /// one) are answered with "recoverable, try a smaller step" before the integration fails, ≥ 0.
  int nonfinite_retry_limit = 20;
};

/// Outcome of one integrate() call.
enum class IntegrationStatus {
  kSuccess,    ///< every output time reached (roots, if any and kContinue, recorded in root_events)
  kRootFound,  ///< stopped at the first root (RootAction::kStop); root_events has exactly one entry
  kFailed,     ///< CVODE gave up; see flag_name and message; outputs up to final_time are kept
};

/// One located root: the time, the state there, and which root functions changed sign in which direction.
struct RootEvent {
  double time = 0.0;      ///< root time [time unit]
  Eigen::VectorXd state;  ///< x at the root, size n [state units]
  /// Size root_count: +1 where gᵢ crossed zero increasing, −1 decreasing, 0 where gᵢ did not cross (from
  /// CVodeGetRootInfo).
  std::vector<int> directions;
};

/// CVODE's counters for one integrate() call (CVodeGet* optional outputs).
struct IntegratorStatistics {
  long steps = 0;                           ///< internal steps taken (CVodeGetNumSteps)
  long rhs_evaluations = 0;                 ///< f calls by the integrator itself (CVodeGetNumRhsEvals)
  long rhs_evaluations_for_jacobian = 0;    ///< f calls by difference-quotient Jacobians (CVodeGetNumLinRhsEvals)
  long jacobian_evaluations = 0;            ///< Jacobian evaluations, exact or DQ (CVodeGetNumJacEvals)
  long error_test_failures = 0;             ///< local error test failures (CVodeGetNumErrTestFails)
  long nonlinear_iterations = 0;            ///< nonlinear solver iterations (CVodeGetNumNonlinSolvIters)
  long nonlinear_convergence_failures = 0;  ///< nonlinear solver convergence failures (CVodeGetNumNonlinSolvConvFails)
  long step_solve_failures = 0;   ///< steps rejected for a nonlinear solver failure (CVodeGetNumStepSolveFails)
  long linear_solver_setups = 0;  ///< Newton matrix I − γJ setups/factorizations (CVodeGetNumLinSolvSetups)
  long root_evaluations = 0;      ///< g calls (CVodeGetNumGEvals); 0 without root functions
  double initial_step = 0.0;      ///< first step size actually used (CVodeGetActualInitStep) [time unit]
  double last_step = 0.0;         ///< size of the last successful step (CVodeGetLastStep) [time unit]
  int last_order = 0;             ///< order of the last successful step (CVodeGetLastOrder)
};

/// Trajectory at the requested output times plus roots, status and statistics.
struct IntegrationResult {
  IntegrationStatus status = IntegrationStatus::kSuccess;  ///< see IntegrationStatus
  std::vector<double> times;  ///< requested output times reached, k' ≤ k entries, times[0] = t₀ [time unit]
  Eigen::MatrixXd states;     ///< n × k', column j is x(times[j]) [state units]
  std::vector<RootEvent> root_events;  ///< roots located, in time order
  double final_time = 0.0;             ///< last time CVODE reached (an output time, a root, or where it failed)
  Eigen::VectorXd final_state;         ///< x(final_time), size n
  /// Last CVode return flag: 0 CV_SUCCESS, 1 CV_TSTOP_RETURN, 2 CV_ROOT_RETURN, < 0 a failure.
  int flag = 0;
  std::string flag_name;  ///< CVodeGetReturnFlagName(flag), e.g. "CV_TOO_MUCH_WORK"
  std::string message;    ///< empty on success; on failure what failed, where, CVODE's text and what to try
  /// The same without what to try in terms of IntegratorOptions: what failed, where and CVODE's text. A caller that
  /// sets those options from its own inputs (a scenario key, a CLI flag) adds advice in its users' terms.
  std::string diagnosis;
  std::vector<std::string> warnings;  ///< CVODE warnings (e.g. "t + h = t"), at most a few dozen, in order
  IntegratorStatistics statistics;    ///< counters, also filled on failure

  /// True unless status is kFailed.
  [[nodiscard]] bool ok() const { return status != IntegrationStatus::kFailed; }
};

/// A failed integration turned into an exception by throw_if_failed(); what() is IntegrationResult::message.
class IntegrationError : public std::runtime_error {
 public:
  /// flag_name: CVODE return flag name; time: time reached [time unit]; message: the full explanation.
  IntegrationError(std::string flag_name, double time, const std::string& message)
      : std::runtime_error(message), flag_name_(std::move(flag_name)), time_(time) {}
  /// CVODE return flag name, e.g. "CV_TOO_MUCH_WORK".
  [[nodiscard]] const std::string& flag_name() const { return flag_name_; }
  /// Time CVODE had reached when it failed [time unit].
  [[nodiscard]] double time() const { return time_; }

 private:
  std::string flag_name_;
  double time_;
};

/// Throws IntegrationError if result.status is kFailed; otherwise returns result unchanged.
const IntegrationResult& throw_if_failed(const IntegrationResult& result);

/// A reusable CVODE integrator for one OdeSystem: owns the SUNDIALS context, vectors, dense matrix, linear and
/// nonlinear solvers across calls; each integrate() starts a fresh CVODE memory. Not thread-safe: one per thread.
class CvodeIntegrator {
 public:
  /// Validates system and options (std::invalid_argument naming the bad field) and allocates the solver objects.
  CvodeIntegrator(OdeSystem system, IntegratorOptions options = {});
  ~CvodeIntegrator();
  CvodeIntegrator(CvodeIntegrator&&) noexcept;
  CvodeIntegrator& operator=(CvodeIntegrator&&) noexcept;
  CvodeIntegrator(const CvodeIntegrator&) = delete;
  CvodeIntegrator& operator=(const CvodeIntegrator&) = delete;

  /// Integrates from x(times[0]) = x0 (size n) and records x at each of times (≥ 2 entries, strictly increasing,
  /// finite) [time unit]. CVODE never steps past times.back() (CVodeSetStopTime), and its internal steps do not
  /// depend on the other output times, which are read off the dense output. Throws std::invalid_argument on bad
  /// x0/times and rethrows any exception a user callback threw; solver failures are returned (status kFailed).
  IntegrationResult integrate(const Eigen::VectorXd& x0, const std::vector<double>& times);

  /// The options this integrator was built with.
  [[nodiscard]] const IntegratorOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-shot convenience: CvodeIntegrator(system, options).integrate(x0, times).
IntegrationResult integrate(const OdeSystem& system, const Eigen::VectorXd& x0, const std::vector<double>& times,
                            const IntegratorOptions& options = {});

}  // namespace emff::sim
