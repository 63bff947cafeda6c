#pragma once
/// The map from the paper's coordinates (TwoCraftModel) to the N-spacecraft inertial model (NCraftModel), for
/// cross-validating the two formulations (issue 6; docs/n-craft-model.md).
#include <Eigen/Core>

#include "emff/model/n_craft_model.hpp"
#include "emff/model/parameters.hpp"
#include "emff/model/two_craft_model.hpp"

namespace emff::model {

/// The two identical craft of the paper as N-craft parameters: mass m_A + m_D, inertia J' = diag(I1A + I1D,
/// I2A + I2D, I3A), wheel axial inertias [0, 0, I3D]: RW-1 and RW-2 are pure torque sources, as in the paper. Requires wheel_stores_momentum (the paper's model).
std::vector<FreeCraftParameters> n_craft_parameters(const TwoCraftParameters& parameters);

/// Paper state x = [q; q̇] (22) → N-craft state (32): r_A = r e_r, r_B = −r_A, v from the spherical rates, q_BN from
/// the 3-2-1 DCM, ω = E(α) α̇, wheel rates [0, 0, δ̇3] (and ε̇3 for B).
Eigen::VectorXd to_n_craft_state(const StateVector<double>& x);

/// Paper inputs u (12) → N-craft inputs (12): [μA, T_Am, μB, T_Bm].
Eigen::VectorXd to_n_craft_input(const InputVector<double>& u);

}  // namespace emff::model
