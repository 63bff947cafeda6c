#pragma once
/// 3-2-1 Euler-angle kinematics (paper Table 1): body angular velocity from Euler rates, and back.
///
/// Angles are [a1 a2 a3] (roll, pitch, yaw about body axes 1, 2, 3; rad). The inverse map is singular at
/// a2 = ±π/2 (gimbal lock); callers that can reach it must watch |a2| (the simulator's divergence bounds do).
#include <cmath>

#include "emff/physics/rotations.hpp"

namespace emff::physics {

/// The matrix E(a) of Table 1, ω = E(a) ȧ: columns multiply ȧ1, ȧ2, ȧ3.
template <class Scalar>
Matrix3<Scalar> euler_rate_matrix(const Vector3<Scalar>& angles_rad) {
  using std::cos;
  using std::sin;
  const Scalar s1 = sin(angles_rad(0)), c1 = cos(angles_rad(0));
  const Scalar s2 = sin(angles_rad(1)), c2 = cos(angles_rad(1));
  Matrix3<Scalar> E;
  E << Scalar(1), Scalar(0), -s2, Scalar(0), c1, s1 * c2, Scalar(0), -s1, c1 * c2;
  return E;
}

/// Body rates ω_A (rad/s, body components) from Euler angles and rates, Table 1:
/// ω1 = ȧ1 − ȧ3 sin a2, ω2 = ȧ3 sin a1 cos a2 + ȧ2 cos a1, ω3 = ȧ3 cos a1 cos a2 − ȧ2 sin a1.
template <class Scalar>
Vector3<Scalar> body_rates_from_euler_rates(const Vector3<Scalar>& angles_rad,
                                            const Vector3<Scalar>& euler_rates_rad_s) {
  using std::cos;
  using std::sin;
  const Scalar s1 = sin(angles_rad(0)), c1 = cos(angles_rad(0));
  const Scalar s2 = sin(angles_rad(1)), c2 = cos(angles_rad(1));
  const Vector3<Scalar>& d = euler_rates_rad_s;
  return Vector3<Scalar>(d(0) - d(2) * s2, d(2) * s1 * c2 + d(1) * c1, d(2) * c1 * c2 - d(1) * s1);
}

/// Euler rates (rad/s) from body rates: the inverse of Table 1,
/// ȧ1 = ω1 + (ω2 sin a1 + ω3 cos a1) tan a2, ȧ2 = ω2 cos a1 − ω3 sin a1, ȧ3 = (ω2 sin a1 + ω3 cos a1)/cos a2.
template <class Scalar>
Vector3<Scalar> euler_rates_from_body_rates(const Vector3<Scalar>& angles_rad,
                                            const Vector3<Scalar>& body_rates_rad_s) {
  using std::cos;
  using std::sin;
  const Scalar s1 = sin(angles_rad(0)), c1 = cos(angles_rad(0));
  const Scalar s2 = sin(angles_rad(1)), c2 = cos(angles_rad(1));
  const Vector3<Scalar>& w = body_rates_rad_s;
  const Scalar yaw_part = (w(1) * s1 + w(2) * c1) / c2;
  return Vector3<Scalar>(w(0) + yaw_part * s2, w(1) * c1 - w(2) * s1, yaw_part);
}

/// The velocity-product part of the body angular acceleration, Ė(a) ȧ, so that ω̇ = E(a) ä + Ė(a) ȧ.
/// Obtained by differentiating Table 1 in time with ä = 0.
template <class Scalar>
Vector3<Scalar> body_rate_velocity_terms(const Vector3<Scalar>& angles_rad, const Vector3<Scalar>& euler_rates_rad_s) {
  using std::cos;
  using std::sin;
  const Scalar s1 = sin(angles_rad(0)), c1 = cos(angles_rad(0));
  const Scalar s2 = sin(angles_rad(1)), c2 = cos(angles_rad(1));
  const Vector3<Scalar>& d = euler_rates_rad_s;
  return Vector3<Scalar>(-d(2) * d(1) * c2, d(2) * (d(0) * c1 * c2 - d(1) * s1 * s2) - d(1) * d(0) * s1,
                         -d(2) * (d(0) * s1 * c2 + d(1) * c1 * s2) - d(1) * d(0) * c1);
}

}  // namespace emff::physics
