#pragma once
/// Free responses of the closed loop (Sec. V, Figs. 6-11): the nonlinear plant on CVODE beside the linear model
/// propagated exactly with the matrix exponential (MATLAB's lsim), from any initial deviation, with a verdict that
/// names the equilibrium the run ends on (docs/simulation.md).
#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "emff/linear/linearize.hpp"
#include "emff/sim/closed_loop.hpp"
#include "emff/sim/cvode_integrator.hpp"
#include "emff/sim/final_equilibrium.hpp"
#include "emff/sim/initial_deviation.hpp"
#include "emff/sim/output_grid.hpp"

namespace emff::sim {

/// The closed loop's solver settings unless a scenario says otherwise: BDF (the paper's ode15s) with Newton and the
/// exact AutoDiff Jacobian, rtol 1e-10, at most 100 000 steps between two output times.
IntegratorOptions closed_loop_integrator_defaults();

struct SimulationOptions {
  InitialDeviation initial;         ///< the start, a deviation from the steady spin at t = 0 (default: none)
  Perturbation perturbation;        ///< added to `initial` so that no subspace stays unexcited (size 0: off)
  double horizon_s = 36000.0;       ///< end time (default 10 h)
  double output_interval_s = 20.0;  ///< spacing of the output times after the initial transient
  double initial_output_interval_s =
      1.0;  ///< finer spacing over [0, initial_output_until_s] (fast attitude transients)
  double initial_output_until_s = 600.0;
  /// Output times given explicitly (SciPy's t_eval), replacing the grid above: finite, strictly increasing, from 0 to
  /// horizon_s exactly, at most kMaxOutputTimes. Empty: the grid.
  std::vector<double> output_times_s;
  /// CVODE settings. Absolute tolerances are rtol × each state's natural scale (r0, 1 rad, r0 φ̇0, φ̇0, the wheel
  /// rate) unless absolute_tolerance has one entry per model state (22); root_action is always kStop.
  IntegratorOptions integrator = closed_loop_integrator_defaults();
  ActuatorLimits limits;  ///< saturation (off by default, as in the paper)
  /// The plant's force model ([coils] force_model = "near_field"): these coils' exact loads. Unset: point dipoles.
  std::optional<model::CoilGeometry> near_field_coils;
  DivergenceBounds bounds;  ///< leaving them is divergence
  /// Converged: no divergence, the equilibrium the run ends on is closed-loop stable, and at the horizon the largest
  /// scaled deviation (Δr/r0, angles in rad, rates/φ̇0) is below this fraction of its initial value.
  double convergence_fraction = 1e-3;
  /// Settling time: the first time after which the largest scaled deviation stays at or below this fraction of its
  /// initial value (the textbook 2 % criterion), read off the dense output of every internal step.
  double settling_fraction = 0.02;
  bool linear = true;  ///< also propagate the linear closed loop
};

/// What happened to the nonlinear closed loop.
enum class Verdict {
  kConverged,            ///< settled on a closed-loop-stable equilibrium
  kDiverged,             ///< crossed a divergence bound (time and state in Outcome)
  kUnstableEquilibrium,  ///< reached the horizon near an equilibrium whose closed-loop linearization is unstable
  kNotSettled,           ///< reached the horizon, equilibrium stable, deviation not yet below the convergence bar
  kStepLimit,            ///< CVODE needed more than max_steps between two outputs (a runaway or a very slow run)
  kTimeLimit,            ///< the run took longer than integrator.max_wall_time_s
  kSolverFailure,        ///< any other CVODE failure
};
/// "converged", "diverged", "unstable_equilibrium", "not_settled", "step_limit", "time_limit", "solver_failure".
const char* to_string(Verdict verdict);

/// Whether a verdict says the loop holds, fails, or cannot tell.
enum class VerdictClass { kPass, kFail, kUnresolved };
VerdictClass classify(Verdict verdict);
const char* to_string(VerdictClass verdict_class);  ///< "pass", "fail", "unresolved"

struct Outcome {
  Verdict verdict = Verdict::kSolverFailure;
  std::optional<double> diverged_at_s;  ///< the root time, if a divergence bound was crossed
  std::string first_failing_dof;        ///< the bound crossed ("r", "alpha3", "alpha3_dot", ...), empty if none
  std::string solver_flag;              ///< CVODE's flag for kStepLimit and kSolverFailure
  std::string solver_message;
  double final_scaled_deviation = 0.0;  ///< max |scaled Δx| at the end of the run
  /// When the run settled (options.settling_fraction): the end of the internal step after the last dense sample above
  /// the bar, so it errs late by at most one sample spacing (a quarter step). Unset if the run ended above the bar.
  std::optional<double> settling_time_s;
  double initial_scaled_deviation = 0.0;
  [[nodiscard]] bool converged() const { return verdict == Verdict::kConverged; }
  [[nodiscard]] bool solver_failed() const {
    return verdict == Verdict::kStepLimit || verdict == Verdict::kTimeLimit || verdict == Verdict::kSolverFailure;
  }
};

/// The largest |value| of a signal over the run and when it occurred.
struct Peak {
  double value = 0.0;
  double time_s = 0.0;
};

/// Peaks over the dense output of every internal step (five samples per step, and the vertex of a parabola through
/// the three around any sample that beats the running peak), never over the output samples: they do not depend on
/// the output grid.
struct Peaks {
  std::array<Peak, model::kNumInputs> input;         ///< |u_i| as applied (A·m², N·m), per coil and motor
  std::array<Peak, linear::kPaperStates> deviation;  ///< |Δx_i| (m, rad, m/s, rad/s)
  std::array<Peak, 2> wheel_momentum;                ///< |h| of RW-3 on A and on B (N·m·s): its top speed
  long samples = 0;                                  ///< dense-output evaluations behind these peaks
  [[nodiscard]] double max_dipole_Am2() const;       ///< the largest of the six coils' peaks
  [[nodiscard]] double max_torque_Nm() const;        ///< the largest of the six motors' peaks
};

/// One limited actuator against what the loop asked of it (issue 16).
struct LimitUse {
  std::string actuator;  ///< "mu_A1" … "T_Bm3" (model::input_name), or "RW-3 A speed", "RW-3 B speed"
  std::string unit;      ///< "A·m²", "N·m" or "rad/s"
  double limit = 0.0;    ///< the limit, in that unit
  Peak peak_demand;      ///< the largest |u0 − K Δx| before the clamp (for a wheel, |δ̇3| relative to its body)
  double time_beyond_s = 0.0;  ///< how long the demand exceeded the limit: for a coil or motor, the time saturated
  std::optional<double> first_beyond_s;  ///< when it first did; unset if never
};

/// Total angular momentum at the start and at the end of the run, and the impulse of the torques from outside the
/// modelled array (the RW-1/2 motor reactions): H_end − H_start − impulse is the integration error.
struct AngularMomentumBudget {
  Eigen::Vector3d initial_Nms = Eigen::Vector3d::Zero();
  Eigen::Vector3d final_Nms = Eigen::Vector3d::Zero();
  Eigen::Vector3d external_impulse_Nms = Eigen::Vector3d::Zero();  ///< ∫ model::external_torque_Nm dt (Boole's rule)
  double residual_Nms = 0.0;                                       ///< |H_end − H_start − impulse|
  double scale_Nms = 0.0;                                          ///< 2 m r0² |φ̇0|, the nominal orbital momentum
};

struct SimulationResult {
  SimulationOptions options;
  InitialDeviation perturbation;        ///< the seeded perturbation that was added
  InitialDeviation initial;             ///< the start actually used: options.initial + perturbation
  std::vector<double> times_s;          ///< output times reached by the nonlinear run
  Eigen::MatrixXd nonlinear_state;      ///< 22 × k, the full model state x (with the wheels)
  Eigen::MatrixXd nonlinear_deviation;  ///< 18 × k, paper order
  Eigen::MatrixXd nonlinear_input;      ///< 12 × k, the applied u (A·m², N·m), not deviations (as Figs. 7, 9, 11)
  Eigen::MatrixXd wheel_momenta_Nms;    ///< 2 × k, RW-3 momenta h_A, h_B
  /// Where the run ended (the horizon, the divergence root, or where CVODE stopped) and the state there: a diverged
  /// run's "final" values are those at the root, not at the last output time.
  double final_time_s = 0.0;
  model::StateVector<double> final_state = model::StateVector<double>::Zero();
  Eigen::Matrix<double, linear::kPaperStates, 1> final_deviation =
      Eigen::Matrix<double, linear::kPaperStates, 1>::Zero();  ///< Δx there, paper order
  Eigen::Vector2d final_wheel_momenta_Nms = Eigen::Vector2d::Zero();
  Eigen::MatrixXd linear_deviation;  ///< 18 × k (same times; empty if options.linear is false)
  Eigen::MatrixXd linear_input;      ///< 12 × k, u0 − K Δx_linear
  Outcome outcome;
  Peaks peaks;
  AngularMomentumBudget angular_momentum;
  /// Each limited actuator (options.limits): its limit, peak demand and time beyond, over the dense output of every
  /// internal step (samples a quarter step apart, so each crossing's time errs by at most that). Empty without limits.
  std::vector<LimitUse> limit_use;
  /// The linear loop is never saturated: it is u0 − K Δx_linear however large. Its demand against the same coil and
  /// motor limits, read off the output samples (so each crossing errs by up to one output interval).
  std::vector<LimitUse> linear_limit_use;
  WheelMomentumPrediction predicted_wheel_momenta;  ///< where conservation says the wheels end up
  EquilibriumStability predicted_equilibrium;       ///< the closed loop at those momenta
  /// The closed loop at the momenta the run ended with; set when the run reached the horizon.
  std::optional<EquilibriumStability> final_equilibrium;
  IntegratorStatistics statistics;
  double wall_time_s = 0.0;  ///< nonlinear integration only
};

/// The natural magnitude of each of the 22 model states (r0, 1 rad, r0 |φ̇0|, |φ̇0|, and for the RW-3 rates the larger
/// of |δ̇3,0| and |φ̇0|): the run's absolute tolerances are rtol times these.
Eigen::VectorXd closed_loop_state_scales(const model::SteadySpin& trim);

/// The closed loop as an ODE for the integrator: ẋ = ClosedLoop::state_derivative with its exact AutoDiff Jacobian
/// (no root functions, no observer). The loop must outlive the system.
OdeSystem closed_loop_system(const ClosedLoop& loop);

/// The output times: options.output_times_s when given, else a fine grid over the initial transient, then a coarse
/// one, both ending exactly on the horizon. Throws std::invalid_argument for bad options (explicit times that do not
/// run from 0 to the horizon, strictly increasing) and for more than sim::kMaxOutputTimes points, naming the limit.
std::vector<double> closed_loop_output_times(const SimulationOptions& options);

/// Runs the nonlinear closed loop (and the linear one) from x0(0) + options.initial + the seeded perturbation.
/// Throws std::invalid_argument for bad options or a start outside the divergence bounds.
SimulationResult simulate_closed_loop(const ClosedLoop& loop, const linear::Linearization& linearization,
                                      const SimulationOptions& options);

}  // namespace emff::sim
