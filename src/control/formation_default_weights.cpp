#include "emff/control/formation_default_weights.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace emff::control {

std::vector<CraftBrysonMaxima> array_bryson_maxima(const model::FormationTrim& trim,
                                                   const std::vector<model::FreeCraftParameters>& craft,
                                                   const std::vector<CraftActuatorMaxima>& limits) {
  const std::size_t n = craft.size();
  if (trim.positions_m.size() != n || trim.dipole_B_Am2.size() != n) {
    throw std::invalid_argument(
        fmt::format("default weights: a trim of {} craft for {} craft", trim.positions_m.size(), n));
  }
  double largest_dipole_Am2 = 0.0;
  for (const auto& mu : trim.dipole_B_Am2) largest_dipole_Am2 = std::max(largest_dipole_Am2, mu.norm());
  const double spin = std::abs(trim.spin_rate_rad_s);
  std::vector<CraftBrysonMaxima> out(n);
  for (std::size_t i = 0; i < n; ++i) {
    double nearest_m = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < n; ++j) {
      if (j != i) nearest_m = std::min(nearest_m, (trim.positions_m[i] - trim.positions_m[j]).norm());
    }
    CraftBrysonMaxima& m = out[i];
    m.position_m = kPositionFractionOfSpacing * nearest_m;
    m.velocity_m_s = m.position_m * spin;
    m.attitude_rad = kLargestAttitudeError_rad;
    const double own = trim.dipole_B_Am2[i].norm();
    const double dipole = own >= 1e-3 * largest_dipole_Am2 ? own : largest_dipole_Am2;
    const CraftActuatorMaxima none;
    const CraftActuatorMaxima& limit = i < limits.size() ? limits[i] : none;
    for (int k = 0; k < 3; ++k) {
      const auto coil = limit.dipole_Am2[static_cast<std::size_t>(k)];
      m.dipole_Am2(k) = coil ? std::min(*coil, dipole) : dipole;
      const auto motor = limit.motor_torque_Nm[static_cast<std::size_t>(k)];
      m.motor_torque_Nm(k) = motor ? *motor : kDefaultMotorTorque_Nm;
      const double J = craft[i].inertia_kg_m2[static_cast<std::size_t>(k)];
      m.attitude_rate_rad_s(k) = std::sqrt(m.motor_torque_Nm(k) * m.attitude_rad / (2.0 * J));
    }
  }
  return out;
}

CraftLqrWeights bryson_weights(const CraftBrysonMaxima& m) {
  auto inverse_square = [](double v) { return 1.0 / (v * v); };
  CraftLqrWeights w;
  w.position_per_m2.setConstant(inverse_square(m.position_m));
  w.velocity_s2_per_m2.setConstant(inverse_square(m.velocity_m_s));
  w.attitude_per_rad2.setConstant(inverse_square(m.attitude_rad));
  w.attitude_rate_s2_per_rad2 = m.attitude_rate_rad_s.array().square().inverse();
  w.dipole_per_A2m4 = m.dipole_Am2.array().square().inverse();
  w.motor_torque_per_N2m2 = m.motor_torque_Nm.array().square().inverse();
  return w;
}

FormationLqrWeights complete_weights(const FormationLqrWeights& weights, const model::FormationTrim& trim,
                                     const std::vector<model::FreeCraftParameters>& craft,
                                     const std::vector<CraftActuatorMaxima>& limits) {
  if (weights.given.empty()) return weights;
  if (weights.given.size() != weights.craft.size()) {
    throw std::invalid_argument(
        fmt::format("default weights: {} given-masks for {} craft", weights.given.size(), weights.craft.size()));
  }
  FormationLqrWeights out = weights;
  const std::vector<CraftBrysonMaxima> maxima = array_bryson_maxima(trim, craft, limits);
  for (std::size_t i = 0; i < out.craft.size(); ++i) {
    const CraftLqrWeights rule = bryson_weights(maxima[i]);
    const CraftWeightsGiven& given = weights.given[i];
    CraftLqrWeights& w = out.craft[i];
    if (!given[0]) w.position_per_m2 = rule.position_per_m2;
    if (!given[1]) w.velocity_s2_per_m2 = rule.velocity_s2_per_m2;
    if (!given[2]) w.attitude_per_rad2 = rule.attitude_per_rad2;
    if (!given[3]) w.attitude_rate_s2_per_rad2 = rule.attitude_rate_s2_per_rad2;
    if (!given[4]) w.dipole_per_A2m4 = rule.dipole_per_A2m4;
    if (!given[5]) w.motor_torque_per_N2m2 = rule.motor_torque_per_N2m2;
  }
  return out;  // `given` kept: it says which families came from the scenario
}

}  // namespace emff::control
