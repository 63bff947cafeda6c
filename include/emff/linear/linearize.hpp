#pragma once
/// Exact linearization of the two-craft model by forward-mode automatic differentiation (Sec. III.B.4).
///
/// The same templated model is evaluated with AutoDiff scalars seeded at [x0; u0]; A and B are read off the
/// derivative vectors (no finite differences, no hand-derived Jacobians).
#include <Eigen/Core>
#include <array>
#include <string>

#include "emff/model/steady_spin.hpp"
#include "emff/model/two_craft_model.hpp"

namespace emff::linear {

inline constexpr int kPaperStates = 18;  ///< Δx = [Δq̃; Δq̃̇] (Eq. 69), q̃ = [r φ ψ α1 α2 α3 β1 β2 β3]
inline constexpr int kPaperDofs = 9;

/// Jacobians of ẋ = f(x, u) in the model's own order x = [q; q̇] (22 states), u (12 inputs).
struct StateSpaceJacobians {
  Eigen::Matrix<double, model::kNumStates, model::kNumStates> A;
  Eigen::Matrix<double, model::kNumStates, model::kNumInputs> B;
};

/// Second-order form M Δq̃̈ + C Δq̃̇ + K Δq̃ = F Δu (Eq. 58), in the paper's row scaling.
struct SecondOrderForm {
  Eigen::Matrix<double, kPaperDofs, kPaperDofs> M, C, K;
  Eigen::Matrix<double, kPaperDofs, model::kNumInputs> F;
};

/// The RW-3 subsystem (Eq. 70): diag(I3D, I3D) [Δδ̈3; Δε̈3] + K_w [Δφ; Δα3; Δβ3] = F_w [ΔμA2; ΔμB2; ΔTAm3; ΔTBm3].
struct WheelSubsystem {
  Eigen::Matrix2d inertia;                ///< kg·m²
  Eigen::Matrix<double, 2, 3> stiffness;  ///< K_w, N·m/rad
  Eigen::Matrix<double, 2, 4> input;      ///< F_w (N·m per A·m², and 1 per N·m)
  /// The wheel accelerations' full dependence on the 18 paper states and 12 inputs (rows of A, B);
  /// Eq. 70 claims everything outside the columns above is zero.
  Eigen::Matrix<double, 2, kPaperStates> state_coupling;
  Eigen::Matrix<double, 2, model::kNumInputs> input_coupling;
};

/// The linearized model about the steady spin at time t.
struct Linearization {
  double time_s = 0.0;
  model::SteadySpin trim;
  StateSpaceJacobians full;                                  ///< model order, 22 states
  Eigen::Matrix<double, kPaperStates, kPaperStates> A;       ///< Eq. 67, paper order
  Eigen::Matrix<double, kPaperStates, model::kNumInputs> B;  ///< Eq. 68, paper order
  SecondOrderForm second_order;                              ///< Eq. 58
  WheelSubsystem wheels;                                     ///< Eq. 70
  /// Largest |∂(spacecraft rows)/∂(wheel states)|: the paper's claim that the 18 states do not depend on the
  /// wheels (text after Eq. 69) means this is zero.
  double wheel_to_spacecraft_coupling = 0.0;
};

/// A and B of ẋ = f(x, u) at any (x, u), by one forward AutoDiff pass with 34 directions.
StateSpaceJacobians jacobians(const model::TwoCraftModel& model, const model::StateVector<double>& x,
                              const model::InputVector<double>& u);

/// M = ∂res/∂q̈, C = ∂res/∂q̇, K = ∂res/∂q, F = −∂res/∂u of the residual M(q)q̈ − f (all 11 coordinates).
struct ResidualJacobians {
  model::MassMatrix<double> M, C, K;
  Eigen::Matrix<double, model::kNumCoordinates, model::kNumInputs> F;
};
ResidualJacobians residual_jacobians(const model::TwoCraftModel& model, const model::CoordinateVector<double>& q,
                                     const model::CoordinateVector<double>& qdot,
                                     const model::CoordinateVector<double>& qddot, const model::InputVector<double>& u);

/// Linearizes about the steady spin (Eqs. 39-40, 54, 56-57) at time t. Throws std::logic_error if the
/// nominal is not an equilibrium of the model (residual above rounding), which would make A, B meaningless.
Linearization linearize_about_steady_spin(const model::TwoCraftModel& model, double time_s = 0.0);

/// Throws std::logic_error unless x is a relative equilibrium under u: all generalized accelerations q̈ are below
/// `relative_bar` times the natural acceleration scale of the steady spin (rates² × (1 + r0)).
void require_relative_equilibrium(const model::TwoCraftModel& model, const model::StateVector<double>& x,
                                  const model::InputVector<double>& u, double relative_bar = 1e-9);

/// Indices of the 18 paper states within the model's 22 (paper order: q̃ then q̃̇).
std::array<int, kPaperStates> paper_state_indices();
/// Names of the 18 paper states: "r", ..., "beta3", "r_dot", ..., "beta3_dot".
std::string paper_state_name(int index);

}  // namespace emff::linear
