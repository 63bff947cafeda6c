#pragma once
/// The settings of one closed-loop run, whichever plant it runs on: where it starts, how long and how finely it is
/// integrated, and the rules of its verdict (docs/simulation.md). One struct for the pair and for formations, read
/// from the same [simulation] keys of either kind of scenario (docs/scenarios.md).
#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "emff/sim/cvode_integrator.hpp"

namespace emff::sim {

/// The closed loop's solver settings unless a scenario says otherwise: BDF (the paper's ode15s) with Newton and the
/// exact AutoDiff Jacobian, rtol 1e-10, at most 100 000 steps between two output times.
IntegratorOptions closed_loop_integrator_defaults();

/// Where a run has diverged: crossing any of these ends it (CVODE root functions watch them), because the trajectory
/// cannot come back from there (docs/simulation.md, "Verdicts"). Each plant turns them into its own bounds
/// (ClosedLoopPlant::divergence_bounds).
struct DivergenceBounds {
  /// Collision: two craft closer than (1 − this) of their nominal distance (the pair: Δr ≤ −this · r0).
  double separation_fraction = 0.9;
  /// Escape: two craft farther apart than (1 + this) of their nominal distance (the pair: Δr ≥ this · r0). The far
  /// field falls as 1/d⁴; at 4 × the nominal distance the same dipoles give 1/256 of the nominal force.
  double escape_fraction = 3.0;
  double angle_rad = 1.0;  ///< attitude error (the pair: |Δψ|, |Δφ|, |Δα_i|, |Δβ_i|; α2 = ±π/2 is gimbal lock)
  /// A runaway: rate deviations in rad/s (body and angle rates) and velocities per half separation in 1/s. The
  /// dipole feedback's bilinear yaw torque blows the rates up in finite time while the angles are still small; from
  /// 1 to 100 rad/s takes 26 ms there, while the transients that come back peak at 4.1 rad/s at most over the
  /// paper's three designs (docs/simulation.md, "Verdicts").
  double rate_per_s = 100.0;
};

/// Limits a run is measured against but not ended by: each run reports, for every bound it exceeded, the peak, when,
/// and for how long (RunResult::limits_exceeded). A family listed as a failure criterion ends the run when crossed,
/// with the verdict limit_exceeded naming it.
struct DeviationLimits {
  double separation_fraction = 0.9;  ///< |Δ position| per half the closest nominal separation (the pair: |Δr| / r0)
  double angle_rad = 1.0;            ///< attitude errors, as DivergenceBounds::angle_rad
  double rate_per_s = 1.0;           ///< rates and velocities per half separation, as DivergenceBounds::rate_per_s
  bool fail_on_separation = false, fail_on_angle = false, fail_on_rate = false;
};

/// A small random deviation added to every run's start; size 0 switches it off.
struct Perturbation {
  /// Fraction of each start coordinate's natural scale: entry i gets size · scale_i · u_i, u_i uniform in [−1, 1].
  /// Its default 1e-6 is far below anything physical (7.5 µm, 1 µrad for the pair) and far above the integrator's
  /// absolute tolerances (rtol · scale); docs/simulation.md shows that the verdicts are the same from 1e-9 to 1e-5
  /// (and with none), and that 1e-4 starts to move a transition.
  double size = 1e-6;
  std::uint64_t seed = 1;  ///< the same seed gives the same perturbation on every machine
};
/// Largest accepted perturbation size: beyond it the "perturbation" is a start of its own.
inline constexpr double kMaxPerturbationSize = 1e-2;
/// Throws std::invalid_argument for a size outside [0, kMaxPerturbationSize] (NaN included).
void validate(const Perturbation& perturbation);

/// `count` numbers u_i in [−1, 1) from std::mt19937_64(seed) (its output is specified bit for bit by the standard),
/// each from the top 53 bits of one output: what every plant's perturbation is drawn from.
Eigen::VectorXd seeded_unit_draws(std::uint64_t seed, Eigen::Index count);

struct RunOptions {
  /// The start, in the plant's start coordinates (ClosedLoopPlant::start_size; build it from named values with
  /// ClosedLoopPlant::start); empty: the nominal itself.
  Eigen::VectorXd start;
  Perturbation perturbation;               ///< added to `start` so that no subspace stays unexcited (size 0: off)
  double horizon_s = 36000.0;              ///< end time (default 10 h)
  double output_interval_s = 20.0;         ///< spacing of the output times after the initial transient
  double initial_output_interval_s = 1.0;  ///< finer spacing over [0, initial_output_until_s] (0: none)
  double initial_output_until_s = 600.0;
  /// Output times given explicitly (SciPy's t_eval), replacing the grid above: finite, strictly increasing, from 0 to
  /// horizon_s exactly, at most kMaxOutputTimes. Empty: the grid.
  std::vector<double> output_times_s;
  /// CVODE settings. Absolute tolerances are rtol × each state's natural scale (ClosedLoopPlant::state_scales)
  /// unless absolute_tolerance has one entry per plant state; root_action is always kStop.
  IntegratorOptions integrator = closed_loop_integrator_defaults();
  DivergenceBounds bounds;  ///< leaving them is divergence
  DeviationLimits limits;   ///< exceeding them is reported (and is failure where the scenario says so)
  /// Converged: no divergence, the equilibrium the run ends on is closed-loop stable, and at the horizon the largest
  /// scaled deviation is below this fraction of the requested start's (of 1 when the start is the nominal itself:
  /// the seeded perturbation only breaks symmetry, as in the paper's runs).
  double convergence_fraction = 1e-3;
  /// Settling time: the first time after which the largest scaled deviation stays at or below this fraction of its
  /// initial value (the textbook 2 % criterion), read off the dense output of every internal step.
  double settling_fraction = 0.02;
  bool linear = true;  ///< also propagate the linear closed loop
};

/// Throws std::invalid_argument naming the option for a horizon or interval that is not finite and > 0, a fine grid
/// that is negative, non-finite bounds, or fractions outside (0, 1].
void validate(const RunOptions& options);

/// The output times: options.output_times_s when given, else a fine grid over the initial transient, then a coarse
/// one, both ending exactly on the horizon. Throws std::invalid_argument for bad options (explicit times that do not
/// run from 0 to the horizon, strictly increasing) and for more than sim::kMaxOutputTimes points, naming the limit.
std::vector<double> closed_loop_output_times(const RunOptions& options);

}  // namespace emff::sim
