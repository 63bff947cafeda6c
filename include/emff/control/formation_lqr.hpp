#pragma once
/// LQR for an N-craft steady spin (docs/n-craft-control.md §3): weights per craft and per degree of
/// freedom, named cost levels as in the paper's scenario, the Riccati solve on the reduced state of
/// linear::FormationLinearization, and the closed loop's spectrum with every mode accounted for.
#include <Eigen/Core>
#include <array>
#include <map>
#include <string>
#include <vector>

#include "emff/control/lqr.hpp"
#include "emff/linear/formation_linearization.hpp"

namespace emff::control {

/// One craft's weights (diagonal; each on the square of its quantity). The cost is
/// ∫ Σ_i [Σ_k w_k (quantity_k)²] + Δuᵀ R Δu dt on the deviations from the steady spin.
struct CraftLqrWeights {
  Eigen::Vector3d position_per_m2 = Eigen::Vector3d::Zero();     ///< δρ, G axes, relative to the centre of mass
  Eigen::Vector3d velocity_s2_per_m2 = Eigen::Vector3d::Zero();  ///< δρ̇ relative to G, G axes
  Eigen::Vector3d attitude_per_rad2 = Eigen::Vector3d::Zero();   ///< θ, the attitude error about body axes
  /// θ̇ to first order: the body rate relative to G, δω + θ × ω0 (the paper's Euler-angle rates, Δα̇).
  Eigen::Vector3d attitude_rate_s2_per_rad2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d dipole_per_A2m4 = Eigen::Vector3d::Ones();        ///< > 0, body axes
  Eigen::Vector3d motor_torque_per_N2m2 = Eigen::Vector3d::Ones();  ///< > 0, one per wheel motor
};

/// Which of a craft's six weight families (CraftLqrWeights's order: position, velocity, attitude, attitude rate,
/// dipole, motor torque) a scenario gave.
using CraftWeightsGiven = std::array<bool, 6>;

struct FormationLqrWeights {
  std::vector<CraftLqrWeights> craft;         ///< one per craft
  std::map<std::string, double> cost_levels;  ///< level name → factor on every input weight
  /// Per craft, the families the scenario gave; complete_weights (formation_default_weights.hpp) derives the others
  /// from the array and keeps this record of where each came from. Empty: every family is given.
  std::vector<CraftWeightsGiven> given;
};

struct FormationLqr {
  std::string cost_level;
  Eigen::MatrixXd Q;           ///< on the reduced state y (r × r)
  Eigen::MatrixXd R;           ///< on the inputs, with the level's factor
  LqrResult lqr;               ///< K on y: Δu = −K y; lqr.closed_loop_eigenvalues are those of the reduced loop
  Eigen::MatrixXd chart_gain;  ///< Δu = −K W z on every chart coordinate (inputs × chart.size())
  /// Eigenvalues of A − B K W on every chart coordinate: the reduced loop's (lqr.closed_loop_eigenvalues), then the
  /// centre of mass's six, which no gain moves, then a 0 for each dropped coordinate. The full loop is block
  /// triangular in the basis [Y, V, E_dropped], so these are exactly its eigenvalues; accounting_error checks it.
  Eigen::VectorXcd closed_loop_eigenvalues;
  Eigen::VectorXcd centre_of_mass_eigenvalues;  ///< of A_com: 0, 0, ±iΩ, ±iΩ
  int dropped_zero_eigenvalues = 0;
  /// Size of what should vanish when the full loop is written in the basis [Y, V, E_dropped] (the blocks above the
  /// diagonal, and the diagonal blocks minus A_r − B_r K, A_com and 0), scaled, relative to the whole: rounding level
  /// when the accounting holds. Eigenvalues of the full matrix computed directly are no sharper check: the COM's
  /// defective eigenvalues move by about √(ε‖A‖) under rounding.
  double accounting_error = 0.0;
};

/// Designs at one level. Throws std::invalid_argument for an unknown level, weights of the wrong count or sign, and
/// a reduced system that is not stabilizable (naming the modes no input reaches); what lqr throws otherwise.
FormationLqr design_formation_lqr(const linear::FormationLinearization& linearization,
                                  const model::RotatingFrameChart& chart, const FormationLqrWeights& weights,
                                  const std::string& cost_level);

}  // namespace emff::control
