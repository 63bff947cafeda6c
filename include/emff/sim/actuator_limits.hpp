#pragma once
/// The actuators' hardware limits a plant applies (docs/near-field.md, "Limits"): each coil's dipole and each wheel
/// motor's torque are clamped after the feedback law (saturation), each momentum wheel's speed relative to its body
/// is checked. One limit for the whole array, and per craft and per coil or wheel where a craft's own differ.
#include <array>
#include <optional>
#include <string>
#include <vector>

namespace emff::sim {

/// One craft's own limits, body axis by body axis; an unset entry takes the array's.
struct CraftActuatorLimits {
  std::array<std::optional<double>, 3> dipole_Am2;         ///< |μ| of the coil on each body axis
  std::array<std::optional<double>, 3> torque_Nm;          ///< |T_m| of the wheel motor on each body axis
  std::array<std::optional<double>, 3> wheel_speed_rad_s;  ///< |Ω| of each momentum wheel relative to its body
  /// The coils as built (sim/coil_errors.hpp): the dipole the triad makes is coil_gain · R(coil_misalignment_rad)
  /// times the one commanded, R the rotation by that rotation vector (body components). The law knows neither.
  double coil_gain = 1.0;
  std::array<double, 3> coil_misalignment_rad = {0.0, 0.0, 0.0};
  [[nodiscard]] bool has_coil_errors() const {
    return coil_gain != 1.0 || coil_misalignment_rad != std::array<double, 3>{0.0, 0.0, 0.0};
  }
  /// The coils' centre from the craft's centre of mass (body components, m): the model's loads act there.
  std::array<double, 3> coil_offset_m = {0.0, 0.0, 0.0};
  [[nodiscard]] bool has_coil_offset() const { return coil_offset_m != std::array<double, 3>{0.0, 0.0, 0.0}; }
  bool operator==(const CraftActuatorLimits&) const = default;
};

struct ActuatorLimits {
  std::optional<double> dipole_Am2;  ///< |μ| of every coil: saturates the command (off by default, as in the paper)
  std::optional<double> torque_Nm;   ///< |T_m| of every wheel motor: saturates the command
  /// |Ω| of every momentum wheel relative to its body (rad/s). A trim beyond it is refused at load; a run reports
  /// when and for how long it is exceeded. The plant does not cut the motor there (a real wheel's drive would): it is
  /// a check.
  std::optional<double> wheel_speed_rad_s;
  /// Where the array's dipole limit comes from: "[simulation] dipole_limit_Am2", or the coil design's formula (Eqs.
  /// 19, 82).
  std::string dipole_limit_origin;
  /// Per craft, by index (may be shorter than the array): limits that replace the array's for that craft.
  std::vector<CraftActuatorLimits> craft;

  /// The limit that applies to craft `craft`'s coil, motor or wheel on body axis `axis` (0, 1, 2).
  [[nodiscard]] std::optional<double> dipole(int craft, int axis) const;
  [[nodiscard]] std::optional<double> torque(int craft, int axis) const;
  [[nodiscard]] std::optional<double> wheel_speed(int craft, int axis) const;
  /// True when any limit is set anywhere.
  [[nodiscard]] bool any() const;
  /// Any craft's coils make another dipole than the one commanded.
  [[nodiscard]] bool any_coil_errors() const;
  /// Any craft's coils are off its centre of mass.
  [[nodiscard]] bool any_coil_offsets() const;
  bool operator==(const ActuatorLimits&) const = default;
};

}  // namespace emff::sim
