#pragma once
/// The linearization of an N-craft steady spin in the rotating frame, with the modes that the craft's own actuators
/// cannot reach set apart (docs/n-craft-control.md §2).
///
/// Chart coordinates z (model::RotatingFrameChart) split three ways:
/// - **Coordinates nothing depends on**: a column of A that is zero (in scaled units, to rounding). On a spin about a
///   principal axis the rate of a momentum wheel on that axis is one (∂(ω × h e_k)/∂h = ω × e_k = 0): it only
///   integrates its motor torque, as the paper's RW-3 rates do (Eq. 70). They are dropped from the design, which
///   neither weights nor reads them; each keeps an eigenvalue 0.
/// - **The centre of mass**: internal forces cannot move it. Displacing every craft by c (ċ) is an invariant
///   subspace on which ċ̇ = −2Ω×ċ − Ω×(Ω×c) (a free particle seen from G), and its readout c = Σ m_i δρ_i / M obeys
///   L A = A_com L, L B = 0: six uncontrollable modes, 0, 0 (axial drift) and ±iΩ twice (in-plane drift).
/// - **The reduced state** y: every kept coordinate except the last craft's translation, measured relative to the
///   centre of mass (W = S (I − V L)); z = Y y + V c with Y the COM-free reconstruction. ker L is invariant, so
///   ẏ = A_r y + B_r Δu exactly, with A_r = W A Y and B_r = W B, and spec(A) = spec(A_r) ∪ spec(A_com) ∪ {0 per
///   dropped coordinate}.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "emff/linear/controllability.hpp"
#include "emff/linear/rotating_frame_linearization.hpp"
#include "emff/model/formation_trim.hpp"
#include "emff/model/rotating_frame.hpp"

namespace emff::linear {

struct FormationLinearization {
  RotatingFrameLinearization full;  ///< A, B on all chart coordinates (chart.size(), model inputs)
  Eigen::VectorXd chart_scale;      ///< natural size of each chart coordinate (RotatingFrameChart::natural_scales)
  Eigen::VectorXd input_scale;      ///< the trim's largest dipole for coils, m L² Ω²/3 for motor torques
  std::vector<int> kept;            ///< chart coordinates kept, ascending
  std::vector<int> dropped;         ///< chart coordinates nothing depends on
  std::vector<std::string> reduced_names;  ///< y's names: the chart's (translations are relative to the centre of mass)
  Eigen::MatrixXd centre_of_mass_basis;    ///< V, chart.size() × 6: every craft displaced (moving) together
  Eigen::MatrixXd centre_of_mass_readout;  ///< L, 6 × chart.size(): c = Σ m_i δρ_i / M, ċ likewise
  Eigen::MatrixXd centre_of_mass_A;        ///< A_com (6 × 6), the free particle in G
  Eigen::MatrixXd reconstruction;          ///< Y, chart.size() × r: the COM-free z of a reduced state
  Eigen::MatrixXd readout;        ///< W, r × chart.size(): y = W z (zero on dropped coordinates, blind to the COM)
  Eigen::MatrixXd A, B;           ///< reduced: ẏ = A y + B Δu (r × r, r × inputs)
  Eigen::VectorXd reduced_scale;  ///< natural size of each y
  double centre_of_mass_residual = 0.0;  ///< ‖A V − V A_com‖ + ‖L A − A_com L‖ + ‖L B‖, scaled, relative to ‖Â‖
  double invariance_residual = 0.0;       ///< ‖A Y − Y A_r‖ scaled, relative to ‖Â‖: ker L is invariant
  double dropped_coupling = 0.0;          ///< largest scaled column of a dropped coordinate, relative to ‖Â‖
  ControllabilityReport controllability;  ///< scaled PBH and Kalman rank of (A_r, B_r)
};

/// Natural size of each input on the steady spin, for scaling: the trim's largest dipole for every coil (1 A·m² if
/// all are zero), and m L² Ω²/3 for every motor torque (the paper's dipole-torque stiffness c0 of Eq. 63, with the
/// largest mass and the array's reach L).
Eigen::VectorXd formation_input_scale(const model::NCraftModel& model, const model::FormationTrim& trim);

/// The chart of a trimmed formation: its nominal state at t = 0 and its spin.
model::RotatingFrameChart formation_chart(const model::NCraftModel& model, const model::FormationTrim& trim);

/// Linearizes about the chart's nominal with inputs u0 and sets the uncontrollable parts apart. `input_scale` has one
/// entry per model input (> 0). Throws what linearize_in_rotating_frame throws (not a relative equilibrium) and
/// std::logic_error if the centre-of-mass structure does not hold to 1e-9 (a model error, never the user's).
FormationLinearization linearize_formation(const model::RotatingFrameChart& chart, const Eigen::VectorXd& nominal_input,
                                           const Eigen::VectorXd& input_scale);

}  // namespace emff::linear
