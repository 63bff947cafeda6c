#pragma once
/// Far-field magnetic dipole model (paper Eqs. 21-26), for two dipoles at arbitrary positions and orientations.
///
/// All vectors are in one common frame (normally global). Dipoles in A·m², positions in m, fields in T,
/// forces in N, torques in N·m. The far-field model is exact for point dipoles; for real coils it holds
/// when the separation is several coil radii (the paper: 15 m apart, 0.75 m coils).
#include <cmath>

#include "emff/physics/constants.hpp"
#include "emff/physics/rotations.hpp"

namespace emff::physics {

/// Field of dipole `dipole_Am2` at offset `offset_m` from it (Eq. 23): μ0/(4π ξ³) [3(μ·ê)ê − μ].
template <class Scalar>
Vector3<Scalar> dipole_field(const Vector3<Scalar>& dipole_Am2, const Vector3<Scalar>& offset_m) {
  using std::sqrt;
  const Scalar distance = sqrt(offset_m.squaredNorm());
  const Vector3<Scalar> unit = offset_m / distance;
  const Scalar scale =
      Scalar(kVacuumPermeability_T_m_per_A / (4.0 * std::numbers::pi)) / (distance * distance * distance);
  return scale * (Scalar(3) * dipole_Am2.dot(unit) * unit - dipole_Am2);
}

/// Force on dipole A from dipole B (Eqs. 21, 25); `offset_AB_m` = r_A − r_B (from B to A).
/// F = 3μ0/(4π d⁴) [(μA·μB) n + (μA·n) μB + (μB·n) μA − 5 (μA·n)(μB·n) n], n = offset/d.
/// With d = 2r this is Eq. 25's 3μ0/(64π r⁴) prefactor.
template <class Scalar>
Vector3<Scalar> far_field_force(const Vector3<Scalar>& dipole_A_Am2, const Vector3<Scalar>& dipole_B_Am2,
                                const Vector3<Scalar>& offset_AB_m) {
  using std::sqrt;
  const Scalar distance = sqrt(offset_AB_m.squaredNorm());
  const Vector3<Scalar> n = offset_AB_m / distance;
  const Scalar a_n = dipole_A_Am2.dot(n), b_n = dipole_B_Am2.dot(n);
  const Scalar d2 = distance * distance;
  const Scalar scale = Scalar(3.0 * kVacuumPermeability_T_m_per_A / (4.0 * std::numbers::pi)) / (d2 * d2);
  return scale *
         (dipole_A_Am2.dot(dipole_B_Am2) * n + a_n * dipole_B_Am2 + b_n * dipole_A_Am2 - Scalar(5) * a_n * b_n * n);
}

/// Torque on dipole A from dipole B (Eqs. 22, 26): μA × B_B(r_A); `offset_AB_m` = r_A − r_B.
template <class Scalar>
Vector3<Scalar> far_field_torque(const Vector3<Scalar>& dipole_A_Am2, const Vector3<Scalar>& dipole_B_Am2,
                                 const Vector3<Scalar>& offset_AB_m) {
  return dipole_A_Am2.cross(dipole_field(dipole_B_Am2, offset_AB_m));
}

/// Interaction energy of dipole A in the field of B, U = −μA·B_B(r_A) (J); F_AB = −∇_{r_A} U.
template <class Scalar>
Scalar interaction_energy(const Vector3<Scalar>& dipole_A_Am2, const Vector3<Scalar>& dipole_B_Am2,
                          const Vector3<Scalar>& offset_AB_m) {
  return -dipole_A_Am2.dot(dipole_field(dipole_B_Am2, offset_AB_m));
}

}  // namespace emff::physics
