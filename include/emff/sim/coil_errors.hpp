#pragma once
/// The coils as built, beside the law that commands them: each craft's triad makes the dipole g R(φ) μ for a
/// commanded μ (body components), with g its coil_gain (a calibration error of the dipole per ampere) and R(φ) the
/// rotation by its coil_misalignment_rad φ (the triad turned from the body axes). The design and the law know neither
/// (docs/ensembles.md, "Dispersions a real spacecraft has"); both plants apply it to the dipoles they integrate.
#include <Eigen/Core>
#include <vector>

#include "emff/sim/actuator_limits.hpp"

namespace emff::sim {

/// g R(φ) of one craft (the identity without errors).
Eigen::Matrix3d coil_map(const CraftActuatorLimits& craft);

/// coil_map of each of `craft_count` craft (the identity for a craft the limits do not list).
std::vector<Eigen::Matrix3d> coil_maps(const ActuatorLimits& limits, int craft_count);

/// Each of `craft_count` craft's coil_offset_m (zero for a craft the limits do not list).
std::vector<Eigen::Vector3d> coil_offsets(const ActuatorLimits& limits, int craft_count);

}  // namespace emff::sim
