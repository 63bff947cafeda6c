#pragma once
/// The equilibrium a closed-loop run ends on, and its prediction from the initial state.
///
/// K feeds back the 18 spacecraft states only (Eq. 78), so the loop does not return the RW-3 wheels to their trim:
/// every steady spin with other RW-3 momenta (h_A, h_B) is an equilibrium too (model::steady_spin_with_wheel_momenta).
/// Total angular momentum is conserved (dipole forces and torques and the RW-3 motors are internal), so the orbital
/// momentum of an initial offset ends up in the wheels, and with it the gyroscopic stiffening the paper is about
/// changes. Whether the designed K stabilizes the equilibrium the loop really ends on is a question of its own,
/// answered here by linearizing there (docs/simulation.md, "The equilibrium a run ends on").
#include <Eigen/Core>
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "emff/linear/modal_analysis.hpp"
#include "emff/sim/closed_loop.hpp"
#include "emff/sim/initial_deviation.hpp"

namespace emff::sim {

/// Closed-loop stability of the plant linearized at the steady spin with RW-3 momenta h, under the designed K.
struct EquilibriumStability {
  Eigen::Vector2d wheel_momenta_Nms = Eigen::Vector2d::Zero();  ///< h_A, h_B at which the plant was linearized
  Eigen::VectorXcd closed_loop_eigenvalues;                     ///< 18 eigenvalues of A(h) − B K [1/s]
  double max_real_part = 0.0;                                   ///< largest Re λ [1/s]
  /// All Re λ < −1e-9 · spectral radius (of the physically scaled matrix): strictly stable, not merely marginal.
  bool stable = false;
  std::vector<linear::Mode> unstable_modes;  ///< the modes that are not strictly stable, with their dominant DOFs
};

/// The dominant DOFs of the modes that are not strictly stable, each once, in order (e.g. "alpha1 beta1 alpha2").
std::string unstable_dofs(const EquilibriumStability& equilibrium);

/// Linearizes the loop's plant at steady_spin_with_wheel_momenta(h) (exact AutoDiff Jacobians) and analyzes
/// A(h) − B K. Throws std::invalid_argument as steady_spin_with_wheel_momenta does.
EquilibriumStability equilibrium_stability(const ClosedLoop& loop, const Eigen::Vector2d& wheel_momenta_Nms);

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
WheelMomentumPrediction predict_final_wheel_momenta(const ClosedLoop& loop, const linear::Linearization& linearization,
                                                    const InitialDeviation& deviation);

/// The offsets Δr(0) (percent of r0, the paper's radial starts) whose predicted final equilibrium is closed-loop
/// stable under the designed K; a transient can still fail before the final equilibrium matters.
struct StableOffsetPrediction {
  double low_percent = 0.0, high_percent = 0.0, precision_percent = 0.0;  ///< the range searched
  struct Interval {
    double from_percent, to_percent;  ///< stable between these (edges located to precision_percent)
  };
  std::vector<Interval> stable;             ///< in increasing order
  std::vector<double> transitions_percent;  ///< where stability changes (bisection midpoints)
  /// The smallest offset at or above max(0, low) whose predicted equilibrium is not stable, if any in range (low
  /// itself when the range starts there unstable).
  std::optional<double> first_unstable_outward_percent;
  std::optional<EquilibriumStability> at_first_unstable;  ///< the equilibrium there (h, eigenvalues, modes)
};
StableOffsetPrediction predict_stable_offsets(const ClosedLoop& loop, const linear::Linearization& linearization,
                                              double low_percent, double high_percent, double precision_percent);

}  // namespace emff::sim
