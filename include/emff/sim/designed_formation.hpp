#pragma once
/// A formation taken from its request to a closed loop in one call: the trim, its rotating-frame chart,
/// the linearization with the unreachable modes set apart, and the LQR at one cost level, owned together because the
/// chart and the design refer to one another (sim::FormationPlant puts them behind the closed-loop engine).
#include <memory>
#include <string>

#include "emff/control/formation_lqr.hpp"
#include "emff/linear/formation_linearization.hpp"
#include "emff/model/formation_trim.hpp"
#include "emff/model/rotating_frame.hpp"

namespace emff::sim {

struct DesignedFormation {
  model::NCraftModel model;
  model::FormationTrim trim;
  model::RotatingFrameChart chart;
  linear::FormationLinearization linearization;
  control::FormationLqr design;
};

/// Throws what trim_formation, linearize_formation and design_formation_lqr throw.
std::unique_ptr<DesignedFormation> design_formation(const model::FormationTrimRequest& request,
                                                    const control::FormationLqrWeights& weights,
                                                    const std::string& cost_level);

}  // namespace emff::sim
