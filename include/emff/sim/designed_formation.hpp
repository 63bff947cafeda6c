#pragma once
/// A formation taken from its request to a closed loop in one call: the trim, its rotating-frame chart,
/// the linearization with the unreachable modes set apart, and the LQR at one cost level, owned together because the
/// chart and the design refer to one another (sim::FormationPlant puts them behind the closed-loop engine).
#include <memory>
#include <string>

#include "emff/control/formation_default_weights.hpp"
#include "emff/control/formation_lqr.hpp"
#include "emff/linear/formation_linearization.hpp"
#include "emff/model/formation_trim.hpp"
#include "emff/model/rotating_frame.hpp"
#include "emff/sim/actuator_limits.hpp"

namespace emff::sim {

struct DesignedFormation {
  model::NCraftModel model;
  model::FormationTrim trim;
  model::RotatingFrameChart chart;
  linear::FormationLinearization linearization;
  /// The weights designed with: the scenario's, and Bryson's rule for the families it did not give (`given`).
  control::FormationLqrWeights weights;
  control::FormationLqr design;
};

/// Each craft's coil and motor limits as the default weights read them.
std::vector<control::CraftActuatorMaxima> actuator_maxima(const ActuatorLimits& limits, std::size_t craft_count);

/// Trims, linearizes and designs; the weights the scenario did not give follow from the trimmed array and `limits`
/// (control::complete_weights). Throws what trim_formation, linearize_formation and design_formation_lqr throw.
std::unique_ptr<DesignedFormation> design_formation(const model::FormationTrimRequest& request,
                                                    const control::FormationLqrWeights& weights,
                                                    const std::string& cost_level, const ActuatorLimits& limits = {});

}  // namespace emff::sim
