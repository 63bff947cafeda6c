#pragma once
/// Maps between the paper's coordinates (TwoCraftModel) and the N-spacecraft inertial model (NCraftModel), for
/// cross-validating the two formulations (docs/n-craft-model.md §3).
#include <Eigen/Core>
#include <array>
#include <cmath>

#include "emff/model/craft_kinematics.hpp"
#include "emff/model/n_craft_model.hpp"
#include "emff/model/parameters.hpp"
#include "emff/model/rotating_frame.hpp"
#include "emff/model/two_craft_model.hpp"
#include "emff/physics/euler_kinematics.hpp"
#include "emff/physics/rotations.hpp"

namespace emff::model {

/// The two identical craft of the paper as N-craft parameters: mass m_A + m_D, inertia J' = diag(I1A + I1D,
/// I2A + I2D, I3A), wheel axial inertias [0, 0, I3D]: RW-1 and RW-2 are pure torque sources, as in the paper.
/// Requires wheel_stores_momentum (the paper's model).
std::vector<FreeCraftParameters> n_craft_parameters(const TwoCraftParameters& parameters);

/// Paper state x = [q; q̇] (22) → both craft's kinematics: r_A = r e_r with e_r the first column of
/// R3(φ) R2(−ψ) (Eq. 8), r_B = −r_A, v from the spherical rates, C_NB = R3 R2 R1 (Eqs. 6-7), ω = E(α) α̇ (Table 1),
/// wheel rates [0, 0, δ̇3] and [0, 0, ε̇3]. The wheel angles δ3, ε3 do not appear: the N-craft model has none.
template <class S>
std::array<CraftKinematics<S>, 2> paper_craft_kinematics(const StateVector<S>& x) {
  using std::cos;
  const S r = x(kR), phi = x(kPhi), psi = x(kPsi);
  const S r_dot = x(kNumCoordinates + kR), phi_dot = x(kNumCoordinates + kPhi), psi_dot = x(kNumCoordinates + kPsi);
  const physics::Matrix3<S> C_GS = physics::dcm_spherical<S>(phi, psi);
  const physics::Vector3<S> r_A = r * C_GS.col(0);
  const physics::Vector3<S> v_A = C_GS * physics::Vector3<S>(r_dot, r * phi_dot * cos(psi), r * psi_dot);
  const int first_angle[2] = {kAlpha1, kBeta1};
  const int wheel[2] = {kDelta3, kEpsilon3};
  std::array<CraftKinematics<S>, 2> out;
  for (int craft = 0; craft < 2; ++craft) {
    const S sign(craft == 0 ? 1.0 : -1.0);  // B at −r_A, moving with −v_A
    const physics::Vector3<S> angles = x.template segment<3>(first_angle[craft]);
    const physics::Vector3<S> rates = x.template segment<3>(kNumCoordinates + first_angle[craft]);
    CraftKinematics<S>& k = out[static_cast<std::size_t>(craft)];
    k.position_N_m = sign * r_A;
    k.velocity_N_m_s = sign * v_A;
    k.C_NB = physics::dcm_321<S>(angles);
    k.body_rate_B_rad_s = physics::body_rates_from_euler_rates<S>(angles, rates);
    k.wheel_rate_rad_s = physics::Vector3<S>(S(0), S(0), x(kNumCoordinates + wheel[craft]));
  }
  return out;
}

/// Paper state x (22) → N-craft state (32), through paper_craft_kinematics.
Eigen::VectorXd to_n_craft_state(const StateVector<double>& x);

/// Paper inputs u (12) → N-craft inputs (12): [μA, T_Am, μB, T_Bm].
Eigen::VectorXd to_n_craft_input(const InputVector<double>& u);

/// N-craft state (32) → paper state (22), the inverse of to_n_craft_state on its image. A's position gives r, φ, ψ
/// and their rates; each craft's DCM gives its 3-2-1 angles and its body rates their Euler rates (Table 1). Angles
/// are taken on the 2π branch nearest `reference` (e.g. the nominal at the same time, whose φ and α3 grow without
/// bound), and the wheel angles δ3, ε3, which the N-craft model does not carry, are copied from it. B's position is
/// not read: the paper's model places it at −r_A (check that with dependent_b_offset_m). Throws std::domain_error at
/// the coordinates' singularities: A on the spin axis (cos ψ = 0 or r = 0) or a craft at gimbal lock (cos α2 = 0).
StateVector<double> to_paper_state(const Eigen::VectorXd& n_craft_state, const StateVector<double>& reference);

/// The N-craft model's rotating-frame chart about the paper's steady spin (Eqs. 39-40, 54-57): nominal at t = 0
/// from the trim, spin φ̇0 about the inertial axis 3.
RotatingFrameChart paper_steady_spin_chart(const TwoCraftParameters& parameters);

/// |r_A + r_B| (m): how far the N-craft state is from the paper's dependent-B configuration.
double dependent_b_offset_m(const Eigen::VectorXd& n_craft_state);

}  // namespace emff::model
