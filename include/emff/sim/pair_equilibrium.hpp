#pragma once
/// The equilibrium a run of the paper's pair ends on, and its prediction from the start.
///
/// K feeds back the 18 spacecraft states only (Eq. 78), so the loop does not return the RW-3 wheels to their trim:
/// every steady spin with other RW-3 momenta (h_A, h_B) is an equilibrium too (model::steady_spin_with_wheel_momenta).
/// Total angular momentum is conserved (dipole forces and torques and the RW-3 motors are internal), so the orbital
/// momentum of an initial offset ends up in the wheels, and with it the gyroscopic stiffening the paper is about
/// changes. Whether the designed K stabilizes the equilibrium the loop really ends on is a question of its own,
/// answered here by linearizing there (docs/simulation.md, "The equilibrium a run ends on").
#include <Eigen/Core>

#include "emff/linear/linearize.hpp"
#include "emff/sim/closed_loop_plant.hpp"
#include "emff/sim/initial_deviation.hpp"
#include "emff/sim/pair_closed_loop.hpp"

namespace emff::sim {

/// Linearizes the loop's plant at steady_spin_with_wheel_momenta(h) (exact AutoDiff Jacobians) and analyzes
/// A(h) − B K. Throws std::invalid_argument as steady_spin_with_wheel_momenta does.
EquilibriumStability equilibrium_stability(const PairClosedLoop& loop, const Eigen::Vector2d& wheel_momenta_Nms);

/// The closed loop linearized where a run ended rather than at a constructed equilibrium: the paper's 18 rows and
/// columns of the loop's exact Jacobian at (t, x). For a plant that differs from its design (the nominal controller on
/// dispersed spacecraft) the steady spin under u0 is no equilibrium of the plant, and a run that settles does so at an
/// offset equilibrium this reads to within its residual.
EquilibriumStability end_state_stability(const PairClosedLoop& loop, double time_s,
                                         const model::StateVector<double>& x);

/// The modes of a closed-loop matrix on the paper's 18 states, scaled by the trim's physical scales.
EquilibriumStability closed_loop_stability(const Eigen::MatrixXd& closed, const model::SteadySpin& trim,
                                           const Eigen::Vector2d& wheel_momenta_Nms);

/// The RW-3 momenta at which a run from x0 ends if the loop brings the spacecraft back to the nominal spin.
struct WheelMomentumPrediction {
  /// h_A + h_B = H_z(x0) − 2 (m r0² + J'3) φ̇0: conservation of the total angular momentum's spin-axis component
  /// (exact while RW-1 and RW-2 are idle; their reaction torques on a tilted craft are second order).
  double total_Nms = 0.0;
  /// Each wheel: half the total plus half the difference that the linear closed loop predicts,
  /// h_A(∞) − h_A(0) = ∫ T_Am3 dt = K_TAm3 (A − BK)⁻¹ Δx0 (first order in Δx0; zero for a start symmetric in A and B).
  Eigen::Vector2d each_Nms = Eigen::Vector2d::Zero();
  /// The linear closed loop's own prediction of both, for comparison (its sum agrees with total_Nms to first order).
  Eigen::Vector2d linear_Nms = Eigen::Vector2d::Zero();
};
WheelMomentumPrediction predict_final_wheel_momenta(const PairClosedLoop& loop,
                                                    const linear::Linearization& linearization,
                                                    const InitialDeviation& deviation);

}  // namespace emff::sim
