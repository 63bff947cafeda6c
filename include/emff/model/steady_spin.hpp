#pragma once
/// The steady-spin trim of the paper (Sec. III.B.1-3): nominal trajectory (Eqs. 39-40), nominal dipoles
/// (Eqs. 49-50, 54) and RW-3 rates from zero total angular momentum (Eqs. 55-57).
#include "emff/model/parameters.hpp"
#include "emff/model/two_craft_model.hpp"

namespace emff::model {

/// Trim values of the steady spin, all in SI units.
struct SteadySpin {
  double radius_m;                ///< r0
  double spin_rate_rad_s;         ///< φ̇0
  double dipole_Am2;              ///< μA1,0 = μB1,0 (Eq. 49); the other coils are unpowered (Eq. 50)
  double wheel_rate_rad_s;        ///< δ̇3,0 = ε̇3,0 relative to the body (Eqs. 56-57); 0 when RW-3 stores nothing
  double centripetal_force_N;     ///< m r0 φ̇0², the attraction each craft needs (Eq. 48)
  double em_torque_stiffness_Nm;  ///< |c0| = m r0² φ̇0²/3 (Eq. 63): dipole torque per radian of misalignment

  /// Nominal state x0(t) = [q0(t); q̇0(t)] (Eqs. 39-40): φ = α3 = β3 = φ̇0 t, δ3 = ε3 = δ̇3,0 t.
  [[nodiscard]] StateVector<double> state(double time_s) const;
  /// Nominal input u0 (Eq. 54).
  [[nodiscard]] InputVector<double> input() const;
  /// Wheel rate in revolutions per minute.
  [[nodiscard]] double wheel_rate_rpm() const;
};

/// Computes the trim for validated parameters (throws std::invalid_argument otherwise).
SteadySpin steady_spin(const TwoCraftParameters& parameters);

/// The steady spin with other RW-3 momenta: the spacecraft on the nominal trajectory x0(t), each wheel at
/// h = I3D (φ̇0 + δ̇3) = wheel_momenta_Nms (A, B). Every such state is an equilibrium under u0 (ω ∥ H, so the gyroscopic
/// torques vanish): the closed loop can end on any of them, because K feeds back no wheel state. Throws
/// std::invalid_argument for non-finite momenta, or non-zero ones when the wheels store none.
StateVector<double> steady_spin_with_wheel_momenta(const TwoCraftParameters& parameters, const SteadySpin& trim,
                                                   double time_s, const Eigen::Vector2d& wheel_momenta_Nms);

}  // namespace emff::model
