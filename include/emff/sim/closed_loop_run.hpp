#pragma once
/// One closed-loop run on any plant (docs/simulation.md): the nonlinear loop on CVODE beside the linear loop propagated
/// exactly by the matrix exponential (MATLAB's lsim), from any start, with peaks, saturation, the settling time and
/// the angular-momentum budget taken over the dense output of every internal step, and a verdict that names the
/// equilibrium the run ends on. Written once for every ClosedLoopPlant.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "emff/sim/closed_loop_plant.hpp"
#include "emff/sim/cvode_integrator.hpp"
#include "emff/sim/run_options.hpp"
#include "emff/sim/verdict.hpp"

namespace emff::sim {

/// The largest |value| of a signal over the run and when it occurred.
struct Peak {
  double value = 0.0;
  double time_s = 0.0;
};

/// Peaks over the dense output of every internal step (five samples per step, and the vertex of a parabola through
/// the three around any sample that beats the running peak), never over the output samples: they do not depend on
/// the output grid.
struct Peaks {
  std::vector<Peak> inputs;         ///< |u_i| as applied (A·m², N·m), input_channels() order
  std::vector<Peak> deviations;     ///< |z_i|, deviation_names() order
  std::vector<Peak> wheel_momenta;  ///< |h| of each storing wheel (N·m·s), wheel_channels() order: its top speed
  long samples = 0;                 ///< dense-output evaluations behind these peaks
  double max_dipole_Am2 = 0.0;      ///< the largest of every coil's peak
  double max_torque_Nm = 0.0;       ///< the largest of every motor's peak
};

/// One limited actuator against what the loop asked of it.
struct LimitUse {
  std::string actuator;  ///< an input channel's name ("mu_A1", "<craft>.T_m3"), or a wheel's label + " speed"
  std::string unit;      ///< "A·m²", "N·m" or "rad/s"
  double limit = 0.0;    ///< the limit, in that unit
  Peak peak_demand;      ///< the largest |u0 − K z| before the clamp (for a wheel, its speed relative to its body)
  double time_beyond_s = 0.0;  ///< how long the demand exceeded the limit: for a coil or motor, the time saturated
  std::optional<double> first_beyond_s;  ///< when it first did; unset if never
};

/// A deviation limit the run exceeded (ClosedLoopPlant::deviation_limits), over the dense output of every internal
/// step: its peak and when, when it was first crossed, and for how long the run was beyond it.
struct LimitExceeded {
  std::string bound;  ///< the limit's name ("alpha3_dot", "<craft>.body_rate")
  BoundKind kind = BoundKind::kRate;
  std::string unit;
  double limit = 0.0;
  Peak peak;                   ///< the largest |w| over the run
  double first_s = 0.0;        ///< when it was first beyond
  double duration_s = 0.0;     ///< how long it was beyond (trapezoidal in the indicator, as LimitUse)
  bool beyond_at_end = false;  ///< still beyond where the run ended
};

/// Total angular momentum at the start and at the end of the run, and the impulse of the torques from outside the
/// modelled array: H_end − H_start − impulse is the integration error.
struct AngularMomentumBudget {
  Eigen::Vector3d initial_Nms = Eigen::Vector3d::Zero();
  Eigen::Vector3d final_Nms = Eigen::Vector3d::Zero();
  Eigen::Vector3d external_impulse_Nms = Eigen::Vector3d::Zero();  ///< ∫ external torque dt (Boole's rule per step)
  double residual_Nms = 0.0;                                       ///< |H_end − H_start − impulse|
  double scale_Nms = 0.0;                                          ///< ClosedLoopPlant::angular_momentum_scale
};

/// Total linear momentum at the start and the end (internal forces only: they agree to the integration's accuracy).
struct LinearMomentumBudget {
  double change_Ns = 0.0;  ///< |P_end − P_start|
  double scale_Ns = 0.0;   ///< Σ m_i |v_i| at the start
};

struct RunResult {
  RunOptions options;
  Eigen::VectorXd perturbation;  ///< the seeded perturbation that was added (start coordinates)
  Eigen::VectorXd start;         ///< the start actually used: options.start + perturbation
  std::vector<double> times_s;   ///< output times reached by the nonlinear run
  Eigen::MatrixXd states;        ///< state_size() × k
  Eigen::MatrixXd deviation;     ///< deviation_size() × k
  Eigen::MatrixXd inputs;        ///< input count × k, the applied u (A·m², N·m), not deviations (as Figs. 7, 9, 11)
  Eigen::MatrixXd wheel_momenta_Nms;  ///< wheel count × k
  /// Where the run ended (the horizon, the divergence root, or where CVODE stopped) and the state there: a diverged
  /// run's "final" values are those at the root, not at the last output time.
  double final_time_s = 0.0;
  Eigen::VectorXd final_state;
  Eigen::VectorXd final_deviation;
  Eigen::VectorXd final_wheel_momenta_Nms;
  Eigen::MatrixXd linear_deviation;  ///< deviation_size() × k at the same times (empty if options.linear is false)
  Eigen::MatrixXd linear_inputs;     ///< input count × k, u0 − K z_linear
  /// max over the output times of the plant's scaled deviation of z − z_linear (0 without the linear loop)
  double max_nonlinear_minus_linear = 0.0;
  Outcome outcome;
  Peaks peaks;
  AngularMomentumBudget angular_momentum;
  std::optional<LinearMomentumBudget> linear_momentum;  ///< for a plant whose state has one
  /// Each limited actuator: its limit, peak demand and time beyond, over the dense output of every internal step
  /// (samples a quarter step apart, so each crossing's time errs by at most that). Empty without limits.
  std::vector<LimitUse> limit_use;
  /// The linear loop is never saturated: it is u0 − K z_linear however large. Its demand against the same coil and
  /// motor limits, read off the output samples (so each crossing errs by up to one output interval).
  std::vector<LimitUse> linear_limit_use;
  /// Every deviation limit the run exceeded, in deviation_limits() order (none: empty).
  std::vector<LimitExceeded> limits_exceeded;
  std::optional<EquilibriumPrediction> predicted;  ///< where conservation says the run ends (where the plant knows)
  /// The closed loop at the equilibrium the run ended on; set when the run reached the horizon.
  std::optional<EquilibriumStability> final_equilibrium;
  IntegratorStatistics statistics;
  double wall_time_s = 0.0;  ///< nonlinear integration only
};

/// What a record keeps of one run (a map's point, a Monte Carlo sample, a boundary scan's trial): its verdict and the
/// few numbers beside it, the same fields whichever plant ran it (docs/schemas/records.schema.json, "run_record").
struct RunSummary {
  Verdict verdict = Verdict::kSolverFailure;
  std::string first_failing_bound;      ///< for kDiverged: the bound crossed first
  std::optional<double> diverged_at_s;  ///< for kDiverged
  std::optional<double> settling_time_s;
  double initial_scaled_deviation = 0.0;
  double final_scaled_deviation = 0.0;
  /// For runs that reached the horizon: the largest real part of the loop at the equilibrium they ended on, and the
  /// dominant DOFs of its modes that are not strictly stable (e.g. "alpha1 beta1").
  std::optional<double> final_spectral_abscissa;
  std::string unstable_mode_dofs;
  double final_time_s = 0.0;
  Eigen::VectorXd final_wheel_momenta_Nms;  ///< where the run ended, wheel_channels() order
  double peak_dipole_Am2 = 0.0;             ///< Peaks::max_dipole_Am2
  double peak_torque_Nm = 0.0;              ///< Peaks::max_torque_Nm
  long steps = 0;
  std::string solver_message;                  ///< for kStepLimit, kTimeLimit and kSolverFailure
  std::optional<FailureCause> cause;           ///< Outcome::cause
  std::vector<LimitExceeded> limits_exceeded;  ///< RunResult::limits_exceeded
  [[nodiscard]] VerdictClass verdict_class() const { return classify(verdict); }
};
RunSummary summarize(const RunResult& result);

/// The closed loop as an ODE with the bounds as root functions (g = limit² − |w|² for each bound, and |w|² − lower²
/// for one with a lower limit, in that order), as run_closed_loop integrates it; for tests and benchmarks that drive
/// the integrator themselves.
OdeSystem closed_loop_system_with_bounds(const ClosedLoopPlant& plant, const std::vector<DivergenceBound>& bounds);

/// The bounds that end a run with these options: the plant's divergence bounds, then the deviation limits of each
/// family the options make a failure criterion.
struct TerminalBounds {
  std::vector<DivergenceBound> bounds;
  std::size_t divergence_count = 0;  ///< bounds[0, divergence_count) are divergence bounds, the rest criteria
};
TerminalBounds terminal_bounds(const ClosedLoopPlant& plant, const RunOptions& options);

/// Runs the nonlinear closed loop (and the linear one) from the nominal plus options.start plus the seeded
/// perturbation. Throws std::invalid_argument for bad options or a start outside the divergence bounds; solver
/// failures are verdicts, never exceptions.
RunResult run_closed_loop(const ClosedLoopPlant& plant, const RunOptions& options);

}  // namespace emff::sim
