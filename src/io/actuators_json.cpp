#include "emff/io/actuators_json.hpp"

#include <cmath>
#include <numbers>

#include "emff/model/two_craft_model.hpp"

namespace emff::io {

nlohmann::json actuators_to_json(const PairScenario& scenario, const model::SteadySpin& trim) {
  const sim::ActuatorLimits& limits = scenario.limits;
  auto number = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  nlohmann::json j = {
      {"trim_dipole_Am2", std::abs(trim.dipole_Am2)},
      {"dipole_limit_Am2", number(limits.dipole_Am2)},
      {"dipole_limit_origin",
       limits.dipole_limit_origin.empty() ? nlohmann::json(nullptr) : nlohmann::json(limits.dipole_limit_origin)},
      {"torque_limit_Nm", number(limits.torque_Nm)},
      {"trim_rw3_rate_rpm", trim.wheel_rate_rpm()},
      {"rw3_speed_limit_rpm", limits.wheel_speed_rad_s
                                  ? nlohmann::json(*limits.wheel_speed_rad_s * 60.0 / (2.0 * std::numbers::pi))
                                  : nlohmann::json(nullptr)},
      {"plant_force_model", scenario.force_model == model::ForceModel::kNearField ? "near_field" : "far_field"}};
  if (scenario.coil_design) {
    model::CoilGeometry coils;
    if (scenario.near_field_coils) coils = *scenario.near_field_coils;
    coils.radius_m = scenario.coil_design->radius_m;
    const model::TwoCraftModel far(scenario.parameters);
    const model::TwoCraftModel near = far.with_near_field(coils);
    const model::CoordinateVector<double> q0 = trim.state(0.0).head<model::kNumCoordinates>();
    const double near_force = near.electromagnetic_loads<double>(q0, trim.input()).force_on_A_spherical_N(0);
    const double far_force = far.electromagnetic_loads<double>(q0, trim.input()).force_on_A_spherical_N(0);
    j["coil_radius_m"] = coils.radius_m;
    j["separation_over_coil_radius"] = 2.0 * trim.radius_m / coils.radius_m;
    j["near_over_far_attraction_at_trim"] = near_force / far_force;
  }
  return j;
}

}  // namespace emff::io
