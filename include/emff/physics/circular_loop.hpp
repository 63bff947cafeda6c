#pragma once
/// The exact magnetic field of a thin circular current loop (issue 16: near-field coils), in closed form with the
/// complete elliptic integrals K and E (Smythe, Static and Dynamic Electricity, §7.10; in the Cartesian form of
/// Simpson, Lane, Immer and Youngquist, NASA/TM-2013-217919). Far from the loop it tends to the field of the point
/// dipole m = I π a² ẑ that the paper's model uses (physics/dipole.hpp); the difference falls as (a/d)².
///
/// Frame: the loop lies in the x-y plane, centred at the origin, radius a; a positive current circulates
/// counter-clockwise seen from +z, so that its field at the centre is +μ0 I / (2a) ẑ. Double precision only: the
/// elliptic integrals have no AutoDiff overloads, and the controller is designed on the far-field model anyway.
#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "emff/physics/constants.hpp"

namespace emff::physics {

/// B (T) at `point_m` (loop frame) of a loop of radius `radius_m` carrying `current_A` (turns × current for a coil).
/// Throws std::domain_error on the wire itself (within 1e-12 of the radius), where the field of a thin loop is
/// infinite.
inline Eigen::Vector3d circular_loop_field(double radius_m, double current_A, const Eigen::Vector3d& point_m) {
  const double a = radius_m;
  const double x = point_m.x(), y = point_m.y(), z = point_m.z();
  const double rho2 = x * x + y * y, r2 = rho2 + z * z, rho = std::sqrt(rho2);
  const double mu0 = kVacuumPermeability_T_m_per_A;
  // Near the axis the radial formula below is a difference of two nearly equal terms divided by ρ², so it loses
  // (a/ρ)² of its digits. Within 1e-4 a of the axis the field is instead its expansion in ρ about the axis,
  // B_z = B0 − (ρ²/4) B0'' and B_ρ = −(ρ/2) B0', with B0(z) = μ0 I a² / (2 s³), s² = a² + z²: the terms left out are
  // 1e-8 of B_ρ and 1e-16 of B_z there, and the closed form's rounding is about as small on the other side.
  if (rho < 1e-4 * a) {
    const double s2 = a * a + z * z, s = std::sqrt(s2);
    const double b0 = mu0 * current_A * a * a / (2.0 * s2 * s);
    const double axial = b0 * (1.0 - 0.75 * rho2 * (4.0 * z * z - a * a) / (s2 * s2));
    const double radial_per_rho = 1.5 * b0 * z / s2;
    return {radial_per_rho * x, radial_per_rho * y, axial};
  }
  const double alpha2 = a * a + r2 - 2.0 * a * rho;  // squared distance to the nearest point of the wire
  const double beta2 = a * a + r2 + 2.0 * a * rho;   // ... to the farthest
  if (alpha2 <= 1e-24 * a * a) throw std::domain_error("emff::physics::circular_loop_field: the point is on the wire");
  const double beta = std::sqrt(beta2);
  const double k = std::sqrt(1.0 - alpha2 / beta2);  // the modulus (std::comp_ellint_* take k, not k²)
  const double big_k = std::comp_ellint_1(k), big_e = std::comp_ellint_2(k);
  const double c = mu0 * current_A / std::numbers::pi;
  const double axial = c / (2.0 * alpha2 * beta) * ((a * a - r2) * big_e + alpha2 * big_k);
  const double radial_per_rho = c * z / (2.0 * alpha2 * beta * rho2) * ((a * a + r2) * big_e - alpha2 * big_k);
  return {radial_per_rho * x, radial_per_rho * y, axial};
}

}  // namespace emff::physics
