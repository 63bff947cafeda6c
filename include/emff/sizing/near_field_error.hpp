#pragma once
/// Where the point-dipole idealization fails: the difference between the exact loads of two craft's coil
/// triads (physics/coil_triad.hpp) and the far-field dipole law (physics/dipole.hpp, paper Eqs. 21-26), against the
/// separation in coil radii, and the separations at which it reaches a given fraction.
#include <string>
#include <vector>

namespace emff::sizing {

/// How the two craft's coils face each other.
enum class CoilArrangement {
  kAxial,           ///< both dipoles along the line between the craft: the steady spin's trim (Eqs. 49-50)
  kEquatorial,      ///< both dipoles parallel, across the line (side by side)
  kWorstOfSampled,  ///< the largest error over 256 seeded random dipole directions and craft orientations
};
const char* to_string(CoilArrangement arrangement);  ///< "axial", "equatorial", "worst_of_256_orientations"

/// The far field's error at one separation.
struct FarFieldError {
  double separation_over_radius = 0.0;  ///< d / R
  /// |F_far − F_near| / |F_far|. For the sampled orientations, the largest over those whose far-field force is at
  /// least a quarter of its scale 3 μ0 |μA| |μB| / (4π d⁴) (near a null of the far field any error is a large
  /// fraction).
  double force_error = 0.0;
  /// |T_far − T_near| / |T_far|, likewise (scale μ0 |μA| |μB| / (4π d³)); 0 where both torques vanish (axial,
  /// equatorial: by symmetry)
  double torque_error = 0.0;
  double quadrature_error =
      0.0;  ///< |F(32 points) − F(64)| / |F_far|: a bound on the 64-point rule's error, far above it
};

/// The errors for coils of radius `radius_m` at each d/R (each > 2: the triads' spheres apart), exact loads by
/// 64-point trapezoidal quadrature (2e-7 of the load at d = 2.2 R, rounding from 4 R on) with its estimate from 32.
/// Throws std::invalid_argument otherwise.
std::vector<FarFieldError> far_field_errors(CoilArrangement arrangement,
                                            const std::vector<double>& separations_over_radius);

/// The largest d/R in [2.05, 1e4] at which the force error equals `fraction` (bisected to 1e-6 relative), found
/// scanning down from far away: beyond it the far field errs by less. Throws std::invalid_argument for a fraction
/// not in (0, 1) or one the error never reaches above 2.05 R.
double separation_for_far_field_error(CoilArrangement arrangement, double fraction);

}  // namespace emff::sizing
