#pragma once
/// The closed loop of an N-craft formation (issue 14; docs/n-craft-control.md §4): the inertial N-craft model under
/// the formation LQR, Δu = −K W z with z the rotating-frame deviation the chart reads off the state, integrated by
/// CVODE BDF with the exact AutoDiff Jacobian of the whole loop; the linear closed loop beside it (the matrix
/// exponential of the full chart loop); the verdicts of the paper's closed loop (docs/simulation.md): divergence at a
/// bound (a CVODE root), convergence judged relative to the centre of mass, and the loop linearized where the run
/// ends; and the angular-momentum budget.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "emff/control/formation_lqr.hpp"
#include "emff/linear/formation_linearization.hpp"
#include "emff/model/rotating_frame.hpp"
#include "emff/sim/closed_loop_simulation.hpp"
#include "emff/sim/cvode_integrator.hpp"

namespace emff::sim {

/// A trimmed, linearized and designed formation: what a closed-loop run needs. The chart's model is the plant.
struct FormationLoop {
  const model::RotatingFrameChart& chart;
  const Eigen::VectorXd& nominal_input;  ///< u0, the trim's inputs
  const linear::FormationLinearization& linearization;
  const control::FormationLqr& design;
};

struct FormationClosedLoopOptions {
  /// The start, as a deviation in chart coordinates (size chart.size(), physical units); empty: none.
  Eigen::VectorXd initial_deviation;
  /// Added to every reduced coordinate (y, relative to the centre of mass): size × its natural scale × a seeded
  /// uniform number in [−1, 1], so that no mode stays unexcited by a symmetric start. 0 switches it off.
  double perturbation_size = 1e-6;
  std::uint64_t perturbation_seed = 1;
  double horizon_s = 36000.0;
  double output_interval_s = 20.0;
  /// BDF, Newton with the exact Jacobian, rtol 1e-10; absolute tolerances rtol × each state's natural size.
  IntegratorOptions integrator = closed_loop_integrator_defaults();
  /// Divergence: a craft moves more than this fraction of half the closest nominal separation from its place
  /// relative to the centre of mass (so no two craft can meet), turns more than divergence_angle_rad from its
  /// nominal attitude, or a rate deviation (body rate, rad/s; velocity / closest separation, 1/s) exceeds
  /// divergence_rate_per_s.
  double divergence_separation_fraction = 0.9;
  double divergence_angle_rad = 1.0;
  double divergence_rate_per_s = 1.0;
  /// Converged: no divergence, the loop linearized at the final state is stable, and the largest scaled deviation
  /// relative to the centre of mass has fallen below this fraction of the requested start's (of 1 when the start is
  /// the nominal itself: the seeded perturbation only breaks symmetry, as in the paper's runs).
  double convergence_fraction = 1e-3;
  bool linear = true;  ///< also propagate the linear closed loop
};

/// Total angular momentum H about the inertial origin at the start and end, and the impulse of the torque-source
/// wheels' motor torques, the only torques from outside the modelled array (docs/n-craft-model.md §1), integrated with
/// the state: H_end − H_start − impulse is the integration error.
struct FormationMomentumBudget {
  Eigen::Vector3d initial_Nms = Eigen::Vector3d::Zero();
  Eigen::Vector3d final_Nms = Eigen::Vector3d::Zero();
  Eigen::Vector3d external_impulse_Nms = Eigen::Vector3d::Zero();
  double residual_Nms = 0.0;
  double scale_Nms = 0.0;                  ///< Σ m_i |ρ_i|² |Ω| + Σ |J_i ω_i| + Σ |h_i|, the momenta that move
  double linear_momentum_change_Ns = 0.0;  ///< |P_end − P_start| (internal forces only: 0 up to the integration)
  double linear_momentum_scale_Ns = 0.0;   ///< Σ m_i |v_i| at the start
};

struct FormationClosedLoopResult {
  FormationClosedLoopOptions options;
  Eigen::VectorXd initial_deviation;  ///< the start actually used (options' plus the perturbation), chart coordinates
  std::vector<double> times_s;        ///< output times reached
  Eigen::MatrixXd states;             ///< 16N × k, the N-craft state
  Eigen::MatrixXd deviation;          ///< chart.size() × k, z read off the states
  Eigen::MatrixXd inputs;             ///< 6N × k, u0 − K W z as applied
  Eigen::MatrixXd linear_deviation;   ///< chart.size() × k, the linear loop (empty unless options.linear)
  Eigen::MatrixXd linear_inputs;      ///< 6N × k
  /// max over output times and reduced coordinates of |W (z − z_linear)| / natural scale
  double max_nonlinear_minus_linear = 0.0;
  Outcome outcome;  ///< verdict, first failing bound ("sc2.attitude", ...), scaled deviations
  /// Largest real part of the loop linearized at the final state (reduced coordinates), and whether it is stable.
  double final_spectral_abscissa = 0.0;
  bool final_equilibrium_stable = false;
  FormationMomentumBudget momentum;
  double final_time_s = 0.0;
  IntegratorStatistics statistics;
  double wall_time_s = 0.0;
};

/// How far a start can be scaled before it leaves the divergence bounds: the largest s such that s z lies strictly
/// inside every bound (judged, as the run judges, relative to the centre of mass), and the bound it meets first
/// ("sc2.position"). Infinite, with no bound named, for a z that no bound sees (a move of the centre of mass).
struct FormationBoundReach {
  double factor = 0.0;
  std::string bound;
};
FormationBoundReach formation_bound_reach(const FormationLoop& loop, const FormationClosedLoopOptions& options,
                                          const Eigen::VectorXd& z);

/// The chart deviation that expands the array about its centre of mass by `percent` %: every craft's position
/// offset is percent/100 times its nominal place relative to the centre of mass, and nothing else moves (its velocity
/// relative to the spinning frame stays 0, so it keeps the nominal spin rate at the larger radius). For the pair this
/// is the paper's radial offset Δr(0) in percent of r0.
Eigen::VectorXd formation_expansion(const model::RotatingFrameChart& chart, double percent);

/// The closed loop as an ODE on the 16N states plus three that integrate the external torque: its right-hand side
/// and exact Jacobian (forward AutoDiff, one direction per state). The loop must outlive the system.
OdeSystem formation_closed_loop_system(const FormationLoop& loop);

/// Runs the nonlinear closed loop (and the linear one). Throws std::invalid_argument for bad options or a start
/// outside the divergence bounds; solver failures are verdicts, never exceptions.
FormationClosedLoopResult simulate_formation_closed_loop(const FormationLoop& loop,
                                                         const FormationClosedLoopOptions& options);

}  // namespace emff::sim
