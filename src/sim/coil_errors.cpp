#include "emff/sim/coil_errors.hpp"

#include <Eigen/Geometry>

namespace emff::sim {

Eigen::Matrix3d coil_map(const CraftActuatorLimits& craft) {
  const Eigen::Vector3d phi(craft.coil_misalignment_rad[0], craft.coil_misalignment_rad[1],
                            craft.coil_misalignment_rad[2]);
  const double angle = phi.norm();
  const Eigen::Matrix3d rotation =
      angle > 0 ? Eigen::AngleAxisd(angle, phi / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  return craft.coil_gain * rotation;
}

std::vector<Eigen::Matrix3d> coil_maps(const ActuatorLimits& limits, int craft_count) {
  std::vector<Eigen::Matrix3d> maps(static_cast<std::size_t>(craft_count), Eigen::Matrix3d::Identity());
  for (int i = 0; i < craft_count && i < static_cast<int>(limits.craft.size()); ++i) {
    maps[static_cast<std::size_t>(i)] = coil_map(limits.craft[static_cast<std::size_t>(i)]);
  }
  return maps;
}

std::vector<Eigen::Vector3d> coil_offsets(const ActuatorLimits& limits, int craft_count) {
  std::vector<Eigen::Vector3d> offsets(static_cast<std::size_t>(craft_count), Eigen::Vector3d::Zero());
  for (int i = 0; i < craft_count && i < static_cast<int>(limits.craft.size()); ++i) {
    const auto& d = limits.craft[static_cast<std::size_t>(i)].coil_offset_m;
    offsets[static_cast<std::size_t>(i)] = Eigen::Vector3d(d[0], d[1], d[2]);
  }
  return offsets;
}

}  // namespace emff::sim
