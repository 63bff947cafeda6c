#include "emff/sim/designed_formation.hpp"

namespace emff::sim {

std::vector<control::CraftActuatorMaxima> actuator_maxima(const ActuatorLimits& limits, std::size_t craft_count) {
  std::vector<control::CraftActuatorMaxima> out(craft_count);
  for (std::size_t i = 0; i < craft_count; ++i) {
    for (int k = 0; k < 3; ++k) {
      out[i].dipole_Am2[static_cast<std::size_t>(k)] = limits.dipole(static_cast<int>(i), k);
      out[i].motor_torque_Nm[static_cast<std::size_t>(k)] = limits.torque(static_cast<int>(i), k);
    }
  }
  return out;
}

std::unique_ptr<DesignedFormation> design_formation(const model::FormationTrimRequest& request,
                                                    const control::FormationLqrWeights& weights,
                                                    const std::string& cost_level, const ActuatorLimits& limits) {
  model::NCraftModel model(request.craft);
  model::FormationTrim trim = model::trim_formation(request);
  model::RotatingFrameChart chart = linear::formation_chart(model, trim);
  linear::FormationLinearization lin =
      linear::linearize_formation(chart, trim.input, linear::formation_input_scale(model, trim));
  control::FormationLqrWeights complete =
      control::complete_weights(weights, trim, request.craft, actuator_maxima(limits, request.craft.size()));
  control::FormationLqr design = control::design_formation_lqr(lin, chart, complete, cost_level);
  return std::make_unique<DesignedFormation>(DesignedFormation{std::move(model), std::move(trim), std::move(chart),
                                                               std::move(lin), std::move(complete), std::move(design)});
}

}  // namespace emff::sim
