// CVODE (SUNDIALS 6.4) behind emff::sim::CvodeIntegrator. Design: docs/integrator.md. Call order follows SUNDIALS'
// examples/cvode/serial/cvRoberts_dns.c: context → vectors → CVodeCreate → CVodeInit → tolerances → matrix and
// linear solver (or nonlinear solver) → Jacobian → roots → CVode loop → statistics → free in reverse order.

#include "emff/sim/cvode_integrator.hpp"

#include <cvode/cvode.h>
#include <fmt/format.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_nonlinearsolver.h>
#include <sundials/sundials_types.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <string_view>
#include <type_traits>

#include "emff/sim/cancellation.hpp"

namespace emff::sim {
namespace {

static_assert(std::is_same_v<sunrealtype, double>, "emff maps SUNDIALS storage onto Eigen double matrices");

// ---------------------------------------------------------------------------------------------------------------
// RAII owners, one per SUNDIALS object. Their destruction order is fixed by the member order of Impl below.
// ---------------------------------------------------------------------------------------------------------------

struct ContextDeleter {
  void operator()(SUNContext context) const noexcept { SUNContext_Free(&context); }
};
struct VectorDeleter {
  void operator()(N_Vector vector) const noexcept { N_VDestroy(vector); }
};
struct MatrixDeleter {
  void operator()(SUNMatrix matrix) const noexcept { SUNMatDestroy(matrix); }
};
struct LinearSolverDeleter {
  void operator()(SUNLinearSolver solver) const noexcept { SUNLinSolFree(solver); }
};
struct NonlinearSolverDeleter {
  void operator()(SUNNonlinearSolver solver) const noexcept { SUNNonlinSolFree(solver); }
};

using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;
using LinearSolverPtr = std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinearSolverDeleter>;
using NonlinearSolverPtr = std::unique_ptr<std::remove_pointer_t<SUNNonlinearSolver>, NonlinearSolverDeleter>;

// CVODE's integrator memory (an opaque void*), freed with CVodeFree.
class CvodeMemory {
 public:
  CvodeMemory() = default;
  explicit CvodeMemory(void* memory) : memory_(memory) {}
  ~CvodeMemory() { reset(); }
  CvodeMemory(const CvodeMemory&) = delete;
  CvodeMemory& operator=(const CvodeMemory&) = delete;
  CvodeMemory(CvodeMemory&& other) noexcept : memory_(other.memory_) { other.memory_ = nullptr; }
  CvodeMemory& operator=(CvodeMemory&& other) noexcept {
    if (this != &other) {
      reset();
      memory_ = other.memory_;
      other.memory_ = nullptr;
    }
    return *this;
  }
  void reset() noexcept {
    if (memory_ != nullptr) CVodeFree(&memory_);
    memory_ = nullptr;
  }
  [[nodiscard]] void* get() const { return memory_; }

 private:
  void* memory_ = nullptr;
};

// CVodeGetReturnFlagName returns a malloc'ed string the caller must free.
std::string return_flag_name(long flag) {
  char* name = CVodeGetReturnFlagName(flag);
  std::string out = name != nullptr ? name : "UNKNOWN";
  std::free(name);  // NOLINT(cppcoreguidelines-no-malloc): SUNDIALS allocated it with malloc
  return out;
}

// At most this many CVODE warnings are kept per integrate() call (CVODE itself repeats "t + h = t" ≤ 10 times).
constexpr std::size_t kMaxWarnings = 32;

// ---------------------------------------------------------------------------------------------------------------
// State shared with the C callbacks through CVODE's user-data pointer.
// ---------------------------------------------------------------------------------------------------------------

struct CallbackData {
  const OdeSystem* system = nullptr;
  Eigen::Index n = 0;
  Eigen::Index root_count = 0;

  std::exception_ptr exception;  // first exception thrown by a user callback; rethrown after CVode returns

  // Non-finite values produced by a user callback (reported, never propagated silently). A "streak" is a run of
  // non-finite values without a finite right-hand side evaluated later in time than the last non-finite one, i.e.
  // without CVODE getting past the bad point; a streak longer than nonfinite_retry_limit ends the integration.
  int nonfinite_retry_limit = 0;
  long nonfinite_count = 0;
  long nonfinite_streak = 0;
  double nonfinite_streak_start = 0.0;
  bool nonfinite_gave_up = false;
  double nonfinite_first_time = 0.0;
  double nonfinite_last_time = 0.0;
  Eigen::Index nonfinite_last_component = -1;
  const char* nonfinite_last_source = "";

  // Text CVODE passed to the error handler: the last error, and warnings.
  std::string last_error;
  std::vector<std::string> warnings;

  void reset_for_run() {
    exception = nullptr;
    nonfinite_count = 0;
    nonfinite_streak = 0;
    nonfinite_streak_start = 0.0;
    nonfinite_gave_up = false;
    nonfinite_first_time = nonfinite_last_time = 0.0;
    nonfinite_last_component = -1;
    nonfinite_last_source = "";
    last_error.clear();
    warnings.clear();
  }

  // Records a non-finite callback value; returns the code for CVODE: recoverable while the streak is within the
  // limit (CVODE retries with a smaller step), unrecoverable once it is exceeded.
  int record_nonfinite(double t, Eigen::Index component, const char* source) noexcept {
    if (nonfinite_count == 0) nonfinite_first_time = t;
    if (nonfinite_streak == 0) nonfinite_streak_start = t;
    ++nonfinite_count;
    ++nonfinite_streak;
    nonfinite_last_time = t;
    nonfinite_last_component = component;
    nonfinite_last_source = source;
    if (nonfinite_streak > nonfinite_retry_limit) {
      nonfinite_gave_up = true;
      return -1;
    }
    return 1;
  }

  // A finite right-hand side later in time than the last non-finite value: CVODE got past the bad point.
  void record_finite(double t) noexcept {
    if (nonfinite_streak > 0 && t > nonfinite_last_time) nonfinite_streak = 0;
  }
};

template <typename Derived>
Eigen::Index first_nonfinite(const Eigen::DenseBase<Derived>& values) {
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values.derived().data()[i])) return i;
  }
  return -1;
}

// Return codes to CVODE: 0 success, > 0 recoverable (CVODE retries with a smaller step), < 0 unrecoverable.
constexpr int kCallbackSuccess = 0;
constexpr int kCallbackUnrecoverable = -1;

int rhs_trampoline(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) noexcept {
  auto& data = *static_cast<CallbackData*>(user_data);
  try {
    const Eigen::Map<const Eigen::VectorXd> x(N_VGetArrayPointer(y), data.n);
    Eigen::Map<Eigen::VectorXd> xdot(N_VGetArrayPointer(ydot), data.n);
    data.system->rhs(t, x, xdot);
    if (!xdot.allFinite()) return data.record_nonfinite(t, first_nonfinite(xdot), "right-hand side");
    data.record_finite(t);
    return kCallbackSuccess;
  } catch (...) {
    data.exception = std::current_exception();
    return kCallbackUnrecoverable;
  }
}

int jacobian_trampoline(sunrealtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix jacobian, void* user_data,
                        N_Vector /*tmp1*/, N_Vector /*tmp2*/, N_Vector /*tmp3*/) noexcept {
  auto& data = *static_cast<CallbackData*>(user_data);
  try {
    const Eigen::Map<const Eigen::VectorXd> x(N_VGetArrayPointer(y), data.n);
    // SUNDIALS' dense matrix stores columns contiguously with leading dimension = rows: Eigen's default layout.
    Eigen::Map<Eigen::MatrixXd> J(SUNDenseMatrix_Data(jacobian), data.n, data.n);
    J.setZero();
    data.system->jacobian(t, x, J);
    if (!J.allFinite()) return data.record_nonfinite(t, first_nonfinite(J), "Jacobian");
    return kCallbackSuccess;
  } catch (...) {
    data.exception = std::current_exception();
    return kCallbackUnrecoverable;
  }
}

int root_trampoline(sunrealtype t, N_Vector y, sunrealtype* gout, void* user_data) noexcept {
  auto& data = *static_cast<CallbackData*>(user_data);
  try {
    const Eigen::Map<const Eigen::VectorXd> x(N_VGetArrayPointer(y), data.n);
    Eigen::Map<Eigen::VectorXd> g(gout, data.root_count);
    data.system->roots(t, x, g);
    if (!g.allFinite()) {
      // CVODE has no recoverable path for root functions: any non-zero return is CV_RTFUNC_FAIL.
      (void)data.record_nonfinite(t, first_nonfinite(g), "root function");
      return kCallbackUnrecoverable;
    }
    return kCallbackSuccess;
  } catch (...) {
    data.exception = std::current_exception();
    return kCallbackUnrecoverable;
  }
}

// Replaces CVODE's default handler (which prints to stderr): the text goes into the result instead.
void error_handler(int error_code, const char* module, const char* function, char* message, void* user_data) noexcept {
  auto& data = *static_cast<CallbackData*>(user_data);
  try {
    std::string text = fmt::format("[{} {}] {}", module != nullptr ? module : "?", function != nullptr ? function : "?",
                                   message != nullptr ? message : "");
    if (error_code == CV_WARNING) {
      if (data.warnings.size() < kMaxWarnings) data.warnings.push_back(std::move(text));
    } else {
      data.last_error = std::move(text);
    }
  } catch (...) {
    // Out of memory while formatting a diagnostic: drop the text, the flag still reports the failure.
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Validation (std::invalid_argument, before anything is allocated)
// ---------------------------------------------------------------------------------------------------------------

constexpr const char* kWho = "emff::sim::CvodeIntegrator";

[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument(fmt::format("{}: {}", kWho, what)); }

bool uses_newton(const IntegratorOptions& options) {
  switch (options.nonlinear_solver) {
    case NonlinearSolver::kNewton:
      return true;
    case NonlinearSolver::kFixedPoint:
      return false;
    case NonlinearSolver::kDefault:
      break;
  }
  return options.method == Method::kBdf;
}

void validate(const OdeSystem& system, const IntegratorOptions& options) {
  if (system.size < 1) invalid(fmt::format("OdeSystem::size must be >= 1 (got {})", system.size));
  if (!system.rhs) invalid("OdeSystem::rhs is empty; supply the right-hand side f(t, x, xdot)");
  if (system.root_count < 0) invalid(fmt::format("OdeSystem::root_count must be >= 0 (got {})", system.root_count));
  if (system.root_count > 0 && !system.roots) {
    invalid(
        fmt::format("OdeSystem::root_count is {} but OdeSystem::roots is empty; supply g(t, x, g) or set "
                    "root_count = 0",
                    system.root_count));
  }
  if (options.jacobian == JacobianSource::kExact && !system.jacobian) {
    invalid(
        "IntegratorOptions::jacobian is kExact but OdeSystem::jacobian is empty; supply the Jacobian or use "
        "kAutomatic/kDifferenceQuotient");
  }
  const double rtol = options.relative_tolerance;
  if (!std::isfinite(rtol) || rtol <= 0.0) {
    invalid(fmt::format("IntegratorOptions::relative_tolerance must be finite and > 0 (got {})", rtol));
  }
  const auto& atol = options.absolute_tolerance;
  if (atol.size() != 1 && atol.size() != system.size) {
    invalid(fmt::format("IntegratorOptions::absolute_tolerance must have size 1 or n = {} (got size {})", system.size,
                        atol.size()));
  }
  for (Eigen::Index i = 0; i < atol.size(); ++i) {
    if (!std::isfinite(atol[i]) || atol[i] < 0.0) {
      invalid(fmt::format("IntegratorOptions::absolute_tolerance[{}] must be finite and >= 0 (got {})", i, atol[i]));
    }
  }
  if (options.nonfinite_retry_limit < 0) {
    invalid(
        fmt::format("IntegratorOptions::nonfinite_retry_limit must be >= 0 (got {})", options.nonfinite_retry_limit));
  }
  if (options.max_steps <= 0)
    invalid(fmt::format("IntegratorOptions::max_steps must be > 0 (got {})", options.max_steps));
  if (!std::isfinite(options.max_wall_time_s) || options.max_wall_time_s < 0.0) {
    invalid(fmt::format("IntegratorOptions::max_wall_time_s must be finite and >= 0 (0 = unlimited; got {})",
                        options.max_wall_time_s));
  }
  const int order_limit = options.method == Method::kBdf ? 5 : 12;
  if (options.max_order < 0 || options.max_order > order_limit) {
    invalid(fmt::format("IntegratorOptions::max_order must be 0 (method maximum) or 1..{} for {} (got {})", order_limit,
                        options.method == Method::kBdf ? "BDF" : "Adams", options.max_order));
  }
  if (!std::isfinite(options.initial_step) || options.initial_step < 0.0) {
    invalid(fmt::format("IntegratorOptions::initial_step must be finite and >= 0 (0 = estimate; got {})",
                        options.initial_step));
  }
  if (std::isnan(options.max_step) || options.max_step < 0.0) {
    invalid(fmt::format("IntegratorOptions::max_step must be >= 0 (0 = unbounded; got {})", options.max_step));
  }
}

void validate_run(const OdeSystem& system, const Eigen::VectorXd& x0, const std::vector<double>& times) {
  if (x0.size() != system.size) {
    invalid(fmt::format("x0 has size {} but OdeSystem::size is {}", x0.size(), system.size));
  }
  if (const Eigen::Index i = first_nonfinite(x0); i >= 0) {
    invalid(fmt::format("x0[{}] = {} is not finite", i, x0[i]));
  }
  if (times.size() < 2) {
    invalid(fmt::format("times needs at least 2 entries (t0 and one output time; got {})", times.size()));
  }
  for (std::size_t k = 0; k < times.size(); ++k) {
    if (!std::isfinite(times[k])) invalid(fmt::format("times[{}] = {} is not finite", k, times[k]));
    if (k > 0 && !(times[k] > times[k - 1])) {
      invalid(fmt::format("times must be strictly increasing, but times[{}] = {} <= times[{}] = {}", k, times[k], k - 1,
                          times[k - 1]));
    }
  }
}

// What to try, per CVODE failure flag.
std::string advice(int flag, const IntegratorOptions& options) {
  switch (flag) {
    case CV_TOO_MUCH_WORK:
      return fmt::format(
          "CVODE took max_steps = {} internal steps without reaching the next output time. Raise "
          "IntegratorOptions::max_steps or add output times if the problem is merely long; if the step size "
          "collapsed, look for a finite-time singularity; if the problem is stiff, use Method::kBdf with Newton.",
          options.max_steps);
    case CV_TOO_MUCH_ACC:
      return "The tolerances ask for more accuracy than double precision allows at this state; loosen "
             "relative_tolerance or absolute_tolerance.";
    case CV_ERR_FAILURE:
      return "The local error test failed repeatedly (or with the minimum step): the solution probably has a "
             "singularity (finite-time blow-up) or a discontinuity near this time. Check the model there, or "
             "integrate in pieces across the discontinuity.";
    case CV_CONV_FAILURE:
      return "The corrector iteration failed to converge repeatedly. For stiff problems use Method::kBdf with "
             "Newton; if you supplied a Jacobian, check it against finite differences; a singularity near this "
             "time also causes this.";
    case CV_LSETUP_FAIL:
    case CV_LSOLVE_FAIL:
      return "The dense linear solver failed (singular Newton matrix I - gamma*J, or a failing Jacobian). Check "
             "the Jacobian, or switch JacobianSource.";
    case CV_RHSFUNC_FAIL:
    case CV_FIRST_RHSFUNC_ERR:
    case CV_REPTD_RHSFUNC_ERR:
    case CV_UNREC_RHSFUNC_ERR:
      return "The right-hand side failed; make it return finite values for every state CVODE may try near "
             "this time (or write NaN only outside the model's domain).";
    case CV_RTFUNC_FAIL:
      return "A root function failed; root functions must return finite values for every state.";
    default:
      return "See the CVODE message above.";
  }
}

std::string nonfinite_note(const CallbackData& data) {
  if (data.nonfinite_count == 0) return {};
  if (data.nonfinite_gave_up && std::string_view(data.nonfinite_last_source) != "root function") {
    return fmt::format(
        " The {} returned a non-finite value (last: component {} at t = {}) {} times in a row without CVODE getting "
        "past t = {}, so emff stopped retrying (IntegratorOptions::nonfinite_retry_limit = {}). The model is "
        "probably undefined or singular beyond this time: check its domain there.",
        data.nonfinite_last_source, data.nonfinite_last_component, data.nonfinite_last_time, data.nonfinite_streak,
        data.nonfinite_streak_start, data.nonfinite_retry_limit);
  }
  if (std::string_view(data.nonfinite_last_source) == "root function") {
    return fmt::format(" The root function returned a non-finite value (component {}) at t = {}.",
                       data.nonfinite_last_component, data.nonfinite_last_time);
  }
  return fmt::format(
      " The {} returned a non-finite value {} time(s), first at t = {}, last at t = {} (component {}); each was "
      "treated as a recoverable failure (smaller step).",
      data.nonfinite_last_source, data.nonfinite_count, data.nonfinite_first_time, data.nonfinite_last_time,
      data.nonfinite_last_component);
}

// The dense output of CVODE's last step, for a StepObserver: CVodeGetDky into a work vector, then a copy.
class CvodeDenseStep final : public DenseStep {
 public:
  /// `end_state`: CVODE's solution at `end` as CVode returned it (the step's y_n, or y at a root or the stop time,
  /// which CVODE itself interpolated with CVodeGetDky): the same bits CVodeGetDky(end) gives, without the work.
  CvodeDenseStep(void* memory, N_Vector work, N_Vector end_state, Eigen::Index n, double start, double end)
      : memory_(memory), work_(work), end_state_(end_state), n_(n), start_(start), end_(end) {}
  [[nodiscard]] double start() const override { return start_; }
  [[nodiscard]] double end() const override { return end_; }
  void state(double t, Eigen::Ref<Eigen::VectorXd> x) const override {
    // CVODE's own slack (CVodeGetDky's tfuzz): start + (end − start)·j/n may round a few ulps past the end.
    const double fuzz = 100.0 * std::numeric_limits<double>::epsilon() * (std::abs(end_) + std::abs(end_ - start_));
    if (!(t >= start_ - fuzz && t <= end_ + fuzz)) {
      throw std::invalid_argument(
          fmt::format("DenseStep::state: t = {} lies outside the step [{}, {}]", t, start_, end_));
    }
    t = std::clamp(t, start_, end_);
    if (x.size() != n_)
      throw std::invalid_argument(fmt::format("DenseStep::state: x has size {}, not {}", x.size(), n_));
    if (t == end_) {
      x = Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(end_state_), n_);
      return;
    }
    if (CVodeGetDky(memory_, t, 0, work_) != CV_SUCCESS) {
      throw std::logic_error(fmt::format("DenseStep::state: CVodeGetDky refused t = {} in [{}, {}]", t, start_, end_));
    }
    x = Eigen::Map<const Eigen::VectorXd>(N_VGetArrayPointer(work_), n_);
  }

 private:
  void* memory_;
  N_Vector work_, end_state_;
  Eigen::Index n_;
  double start_, end_;
};

}  // namespace

const IntegrationResult& throw_if_failed(const IntegrationResult& result) {
  if (result.status == IntegrationStatus::kFailed) {
    throw IntegrationError(result.flag_name, result.final_time, result.message);
  }
  return result;
}

// ---------------------------------------------------------------------------------------------------------------
// Impl: members are declared in construction order and destroyed in reverse: CVODE memory first, then the
// nonlinear solver, linear solver, matrix, vectors, and the SUNDIALS context last.
// ---------------------------------------------------------------------------------------------------------------

struct CvodeIntegrator::Impl {
  OdeSystem system;
  IntegratorOptions options;
  bool newton = true;
  bool exact_jacobian = false;
  CallbackData callbacks;  // CVODE holds a pointer to this while cvode is alive

  ContextPtr context;
  VectorPtr state;                 // y: initial state in, current state out
  VectorPtr work;                  // dense output at output times and for the step observer
  VectorPtr absolute_tolerance;    // only when options.absolute_tolerance has size n
  MatrixPtr matrix;                // dense n×n Newton matrix (Newton only)
  LinearSolverPtr linear_solver;   // dense LU (Newton only)
  NonlinearSolverPtr fixed_point;  // fixed-point solver (fixed point only); Newton is CVODE's own
  CvodeMemory cvode;               // recreated by each integrate()

  Impl(OdeSystem sys, IntegratorOptions opts) : system(std::move(sys)), options(std::move(opts)) {
    validate(system, options);
    newton = uses_newton(options);
    exact_jacobian =
        newton && options.jacobian != JacobianSource::kDifferenceQuotient && static_cast<bool>(system.jacobian);
    callbacks.system = &system;
    callbacks.n = system.size;
    callbacks.root_count = system.root_count;
    callbacks.nonfinite_retry_limit = options.nonfinite_retry_limit;

    const auto n = static_cast<sunindextype>(system.size);
    SUNContext raw_context = nullptr;
    if (SUNContext_Create(nullptr, &raw_context) != 0 || raw_context == nullptr) {
      throw std::runtime_error(fmt::format("{}: SUNContext_Create failed (out of memory?)", kWho));
    }
    context.reset(raw_context);
    state.reset(require(N_VNew_Serial(n, context.get()), "N_VNew_Serial"));
    work.reset(require(N_VNew_Serial(n, context.get()), "N_VNew_Serial"));
    if (options.absolute_tolerance.size() == system.size) {
      absolute_tolerance.reset(require(N_VNew_Serial(n, context.get()), "N_VNew_Serial"));
      Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(absolute_tolerance.get()), system.size) =
          options.absolute_tolerance;
    }
    if (newton) {
      matrix.reset(require(SUNDenseMatrix(n, n, context.get()), "SUNDenseMatrix"));
      linear_solver.reset(require(SUNLinSol_Dense(state.get(), matrix.get(), context.get()), "SUNLinSol_Dense"));
    } else {
      // m = 0: plain fixed-point (functional) iteration, no Anderson acceleration.
      fixed_point.reset(require(SUNNonlinSol_FixedPoint(state.get(), 0, context.get()), "SUNNonlinSol_FixedPoint"));
    }
  }

  template <typename T>
  static T require(T object, const char* creator) {
    if (object == nullptr)
      throw std::runtime_error(fmt::format("{}: {} returned NULL (out of memory?)", kWho, creator));
    return object;
  }

  // A set-up call failed: this means input that slipped past validate() or exhausted memory.
  void check(int flag, const char* function) const {
    if (flag < 0) {
      throw std::runtime_error(
          fmt::format("{}: {} failed with {} ({}): {}. The options passed validation, so this is "
                      "a bug in emff or out of memory; please report it with the options used.",
                      kWho, function, return_flag_name(flag), flag, callbacks.last_error));
    }
  }

  void set_up(double t0) {
    void* mem = CVodeCreate(options.method == Method::kBdf ? CV_BDF : CV_ADAMS, context.get());
    if (mem == nullptr) throw std::runtime_error(fmt::format("{}: CVodeCreate returned NULL (out of memory?)", kWho));
    cvode = CvodeMemory(mem);
    // Route CVODE's messages into the result first, so that even set-up errors are not printed to stderr.
    check(CVodeSetErrHandlerFn(mem, error_handler, &callbacks), "CVodeSetErrHandlerFn");
    check(CVodeSetUserData(mem, &callbacks), "CVodeSetUserData");
    check(CVodeInit(mem, rhs_trampoline, t0, state.get()), "CVodeInit");
    if (absolute_tolerance) {
      check(CVodeSVtolerances(mem, options.relative_tolerance, absolute_tolerance.get()), "CVodeSVtolerances");
    } else {
      check(CVodeSStolerances(mem, options.relative_tolerance, options.absolute_tolerance[0]), "CVodeSStolerances");
    }
    if (newton) {
      check(CVodeSetLinearSolver(mem, linear_solver.get(), matrix.get()), "CVodeSetLinearSolver");
      // nullptr selects CVODE's internal dense difference-quotient Jacobian.
      check(CVodeSetJacFn(mem, exact_jacobian ? jacobian_trampoline : nullptr), "CVodeSetJacFn");
    } else {
      check(CVodeSetNonlinearSolver(mem, fixed_point.get()), "CVodeSetNonlinearSolver");
    }
    check(CVodeSetMaxNumSteps(mem, options.max_steps), "CVodeSetMaxNumSteps");
    if (options.max_order > 0) check(CVodeSetMaxOrd(mem, options.max_order), "CVodeSetMaxOrd");
    if (options.initial_step > 0.0) check(CVodeSetInitStep(mem, options.initial_step), "CVodeSetInitStep");
    if (options.max_step > 0.0 && std::isfinite(options.max_step)) {
      check(CVodeSetMaxStep(mem, options.max_step), "CVodeSetMaxStep");
    }
    if (system.root_count > 0) check(CVodeRootInit(mem, system.root_count, root_trampoline), "CVodeRootInit");
  }

  IntegratorStatistics statistics() const {
    void* mem = cvode.get();
    IntegratorStatistics s;
    CVodeGetNumSteps(mem, &s.steps);
    CVodeGetNumRhsEvals(mem, &s.rhs_evaluations);
    CVodeGetNumErrTestFails(mem, &s.error_test_failures);
    CVodeGetNumNonlinSolvIters(mem, &s.nonlinear_iterations);
    CVodeGetNumNonlinSolvConvFails(mem, &s.nonlinear_convergence_failures);
    CVodeGetNumStepSolveFails(mem, &s.step_solve_failures);
    CVodeGetNumLinSolvSetups(mem, &s.linear_solver_setups);
    CVodeGetActualInitStep(mem, &s.initial_step);
    CVodeGetLastStep(mem, &s.last_step);
    CVodeGetLastOrder(mem, &s.last_order);
    if (newton) {  // the CVLS getters report an error when no linear solver is attached
      CVodeGetNumJacEvals(mem, &s.jacobian_evaluations);
      CVodeGetNumLinRhsEvals(mem, &s.rhs_evaluations_for_jacobian);
    }
    if (system.root_count > 0) CVodeGetNumGEvals(mem, &s.root_evaluations);
    return s;
  }

  IntegrationResult run(const Eigen::VectorXd& x0, const std::vector<double>& times) {
    validate_run(system, x0, times);
    callbacks.reset_for_run();
    Eigen::Map<Eigen::VectorXd> y(N_VGetArrayPointer(state.get()), system.size);
    y = x0;
    set_up(times.front());
    void* mem = cvode.get();
    // CVODE never steps past the last output time, so f is never evaluated outside the requested interval.
    check(CVodeSetStopTime(mem, times.back()), "CVodeSetStopTime");

    IntegrationResult result;
    const auto k_total = static_cast<Eigen::Index>(times.size());
    result.states.resize(system.size, k_total);
    result.times.reserve(times.size());
    result.times.push_back(times.front());
    result.states.col(0) = x0;
    Eigen::Index recorded = 1;
    double t_reached = times.front();
    std::vector<int> roots_found(static_cast<std::size_t>(system.root_count));

    // One internal step per call (CV_ONE_STEP), always toward the stop time: the step sequence then depends on x0, the
    // options and times.back() only (CV_NORMAL's first step estimate would depend on times[1]), the observer sees
    // every step, and each output time is read off the dense output of the step that covers it, as CV_NORMAL does.
    const Eigen::Map<const Eigen::VectorXd> dense(N_VGetArrayPointer(work.get()), system.size);
    const double t_stop = times.back();
    const auto started = std::chrono::steady_clock::now();
    double t_observed = times.front();  // the observer has seen [t0, t_observed]
    long steps_at_last_output = 0;      // max_steps counts the steps between two output times, as CVODE's mxstep
    Eigen::Index k = 1;                 // next output time
    auto fail = [&](int flag, double t_return, const std::string& cvode_text) {
      result.status = IntegrationStatus::kFailed;
      result.flag = flag;
      result.flag_name = return_flag_name(flag);
      result.diagnosis = fmt::format(
          "{}: CVODE failed with {} ({}) at t = {} while integrating from t = {} toward the output time t = {}. "
          "CVODE says: {}{}",
          kWho, result.flag_name, flag, t_return, times.front(), times[static_cast<std::size_t>(k)],
          cvode_text.empty() ? "(no message)" : cvode_text, nonfinite_note(callbacks));
      result.message = result.diagnosis + " " + advice(flag, options);
    };
    while (k < k_total && result.status == IntegrationStatus::kSuccess) {
      callbacks.last_error.clear();
      sunrealtype t_return = t_reached;
      const int flag = CVode(mem, t_stop, state.get(), &t_return, CV_ONE_STEP);
      if (callbacks.exception) std::rethrow_exception(callbacks.exception);  // the user's exception, intact
      result.flag = flag;
      if (flag < 0) {
        t_reached = t_return;
        fail(flag, t_return, callbacks.last_error);
        break;
      }
      t_reached = t_return;
      if (cancellation_requested()) {  // a signal asked to stop (SIGINT, SIGTERM): abandon the run
        throw Cancelled(fmt::format("at t = {} of an integration toward t = {}", t_return, t_stop));
      }
      if (system.step_observer && t_return > t_observed) {
        system.step_observer(CvodeDenseStep(mem, work.get(), state.get(), system.size, t_observed, t_return));
        t_observed = t_return;
      }
      // Output times this step reached (within CVODE's own roundoff of the step end).
      double last_step = 0.0;
      CVodeGetLastStep(mem, &last_step);
      const double roundoff =
          100.0 * std::numeric_limits<double>::epsilon() * (std::abs(t_return) + std::abs(last_step));
      long steps = 0;
      CVodeGetNumSteps(mem, &steps);
      while (k < k_total && times[static_cast<std::size_t>(k)] <= t_return + roundoff) {
        const double t_out = times[static_cast<std::size_t>(k)];
        if (flag == CV_TSTOP_RETURN && k + 1 == k_total) {
          N_VScale(1.0, state.get(), work.get());  // y(t_stop) itself
        } else {
          check(CVodeGetDky(mem, t_out, 0, work.get()), "CVodeGetDky");
        }
        if (const Eigen::Index i = first_nonfinite(dense); i >= 0) {
          result.status = IntegrationStatus::kFailed;
          result.flag_name = "NONFINITE_STATE";
          result.message = fmt::format(
              "{}: CVODE returned a non-finite state (component {}) at the output time t = {}; the right-hand side "
              "or the tolerances let the solution overflow. Check the model for blow-up before this time.{}",
              kWho, i, t_out, nonfinite_note(callbacks));
          result.diagnosis = result.message;
          break;
        }
        result.times.push_back(t_out);
        result.states.col(recorded++) = dense;
        steps_at_last_output = steps;
        ++k;
      }
      if (result.status != IntegrationStatus::kSuccess) break;
      if (flag == CV_ROOT_RETURN) {
        check(CVodeGetRootInfo(mem, roots_found.data()), "CVodeGetRootInfo");
        result.root_events.push_back(RootEvent{t_return, y, roots_found});
        if (options.root_action == RootAction::kStop) result.status = IntegrationStatus::kRootFound;
        continue;  // kContinue: the next call returns the rest of this step, then steps on
      }
      if (k < k_total && steps - steps_at_last_output >= options.max_steps) {
        fail(CV_TOO_MUCH_WORK, t_return,
             fmt::format("[CVODE CVode] At t = {}, mxstep steps taken before reaching tout.", t_return));
      } else if (k < k_total && options.max_wall_time_s > 0.0 &&
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count() >
                     options.max_wall_time_s) {
        result.status = IntegrationStatus::kFailed;
        result.flag_name = "WALL_TIME_LIMIT";
        result.diagnosis = fmt::format(
            "{}: stopped at t = {} after the wall-time limit of {:g} s, while integrating toward the output time "
            "t = {}; {} steps so far.",
            kWho, t_return, options.max_wall_time_s, times[static_cast<std::size_t>(k)], steps);
        result.message = result.diagnosis + " Raise IntegratorOptions::max_wall_time_s if the run is merely long.";
      }
    }

    if (result.flag_name.empty()) result.flag_name = return_flag_name(result.flag);
    result.states.conservativeResize(Eigen::NoChange, recorded);
    result.final_time = t_reached;
    result.final_state = y;
    result.warnings = callbacks.warnings;
    result.statistics = statistics();
    return result;
  }
};

CvodeIntegrator::CvodeIntegrator(OdeSystem system, IntegratorOptions options)
    : impl_(std::make_unique<Impl>(std::move(system), std::move(options))) {}
CvodeIntegrator::~CvodeIntegrator() = default;
CvodeIntegrator::CvodeIntegrator(CvodeIntegrator&&) noexcept = default;
CvodeIntegrator& CvodeIntegrator::operator=(CvodeIntegrator&&) noexcept = default;

IntegrationResult CvodeIntegrator::integrate(const Eigen::VectorXd& x0, const std::vector<double>& times) {
  return impl_->run(x0, times);
}

const IntegratorOptions& CvodeIntegrator::options() const { return impl_->options; }

IntegrationResult integrate(const OdeSystem& system, const Eigen::VectorXd& x0, const std::vector<double>& times,
                            const IntegratorOptions& options) {
  return CvodeIntegrator(system, options).integrate(x0, times);
}

}  // namespace emff::sim
