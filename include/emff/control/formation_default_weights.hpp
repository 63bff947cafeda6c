#pragma once
/// Weights a formation file need not give (docs/n-craft-control.md §3, "Weights from the array"): Bryson's rule,
/// each weight 1/(the largest acceptable value of its quantity)², with the largest values taken from the array
/// itself — its spacing, its spin, its trim dipoles, its craft's inertias and the actuators' limits.
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "emff/control/formation_lqr.hpp"
#include "emff/model/formation_trim.hpp"

namespace emff::control {

/// The wheel motor torque taken as a motor's largest when the scenario gives it no limit: the low-mass reaction
/// wheels the paper cites (Sec. V, 140 mN·m).
inline constexpr double kDefaultMotorTorque_Nm = 0.14;
/// The largest acceptable deviation of a position, as a fraction of the craft's distance to its nearest neighbour.
inline constexpr double kPositionFractionOfSpacing = 0.1;
/// The largest acceptable attitude error (rad).
inline constexpr double kLargestAttitudeError_rad = 0.1;

/// One craft's actuator limits as the rule reads them (unset: no limit).
struct CraftActuatorMaxima {
  std::array<std::optional<double>, 3> dipole_Am2;       ///< per coil (body axes)
  std::array<std::optional<double>, 3> motor_torque_Nm;  ///< per wheel motor
};

/// The largest acceptable values behind one craft's weights.
struct CraftBrysonMaxima {
  double position_m = 0.0;    ///< kPositionFractionOfSpacing × the distance to the nearest craft
  double velocity_m_s = 0.0;  ///< position_m × |Ω|: that deviation over the spin's time scale 1/|Ω|
  double attitude_rad = 0.0;  ///< kLargestAttitudeError_rad
  Eigen::Vector3d
      attitude_rate_rad_s;     ///< √(T_k θ / (2 J_k)): the motor at its largest turning J_k through θ from rest
  Eigen::Vector3d dipole_Am2;  ///< per coil: min(its limit, the craft's trim dipole |μ0,i|)
  Eigen::Vector3d motor_torque_Nm;  ///< per motor: its limit, or kDefaultMotorTorque_Nm
};

/// The largest values of every craft of the trimmed array. A craft whose trim dipole is below 1e-3 of the array's
/// largest (a centre craft the others' fields already balance) takes the array's largest as its own: its coils
/// still act, and the linearization holds while a coil's change stays below the dipoles it meets.
std::vector<CraftBrysonMaxima> array_bryson_maxima(const model::FormationTrim& trim,
                                                   const std::vector<model::FreeCraftParameters>& craft,
                                                   const std::vector<CraftActuatorMaxima>& limits);

/// 1/max² for every quantity.
CraftLqrWeights bryson_weights(const CraftBrysonMaxima& maxima);

/// `weights` with every family the scenario did not give (weights.given) replaced by Bryson's rule for this array.
FormationLqrWeights complete_weights(const FormationLqrWeights& weights, const model::FormationTrim& trim,
                                     const std::vector<model::FreeCraftParameters>& craft,
                                     const std::vector<CraftActuatorMaxima>& limits);

}  // namespace emff::control
