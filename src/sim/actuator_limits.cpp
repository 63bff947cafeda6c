#include "emff/sim/actuator_limits.hpp"

#include <algorithm>

namespace emff::sim {
namespace {

std::optional<double> own_or_array(const std::vector<CraftActuatorLimits>& craft, int index, int axis,
                                   std::array<std::optional<double>, 3> CraftActuatorLimits::*member,
                                   const std::optional<double>& array_limit) {
  if (index >= 0 && static_cast<std::size_t>(index) < craft.size()) {
    const std::optional<double>& own = (craft[static_cast<std::size_t>(index)].*member)[static_cast<std::size_t>(axis)];
    if (own) return own;
  }
  return array_limit;
}

}  // namespace

std::optional<double> ActuatorLimits::dipole(int craft_index, int axis) const {
  return own_or_array(craft, craft_index, axis, &CraftActuatorLimits::dipole_Am2, dipole_Am2);
}
std::optional<double> ActuatorLimits::torque(int craft_index, int axis) const {
  return own_or_array(craft, craft_index, axis, &CraftActuatorLimits::torque_Nm, torque_Nm);
}
std::optional<double> ActuatorLimits::wheel_speed(int craft_index, int axis) const {
  return own_or_array(craft, craft_index, axis, &CraftActuatorLimits::wheel_speed_rad_s, wheel_speed_rad_s);
}

bool ActuatorLimits::any_coil_errors() const {
  for (const CraftActuatorLimits& c : craft) {
    if (c.has_coil_errors()) return true;
  }
  return false;
}

bool ActuatorLimits::any_coil_offsets() const {
  for (const CraftActuatorLimits& c : craft) {
    if (c.has_coil_offset()) return true;
  }
  return false;
}

bool ActuatorLimits::any() const {
  if (dipole_Am2 || torque_Nm || wheel_speed_rad_s) return true;
  return std::any_of(craft.begin(), craft.end(), [](const CraftActuatorLimits& c) {
    auto set = [](const std::array<std::optional<double>, 3>& a) {
      return std::any_of(a.begin(), a.end(), [](const std::optional<double>& v) { return v.has_value(); });
    };
    return set(c.dipole_Am2) || set(c.torque_Nm) || set(c.wheel_speed_rad_s);
  });
}

}  // namespace emff::sim
