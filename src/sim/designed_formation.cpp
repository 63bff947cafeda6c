#include "emff/sim/designed_formation.hpp"

namespace emff::sim {

std::unique_ptr<DesignedFormation> design_formation(const model::FormationTrimRequest& request,
                                                    const control::FormationLqrWeights& weights,
                                                    const std::string& cost_level) {
  model::NCraftModel model(request.craft);
  model::FormationTrim trim = model::trim_formation(request);
  model::RotatingFrameChart chart = linear::formation_chart(model, trim);
  linear::FormationLinearization lin =
      linear::linearize_formation(chart, trim.input, linear::formation_input_scale(model, trim));
  control::FormationLqr design = control::design_formation_lqr(lin, chart, weights, cost_level);
  return std::make_unique<DesignedFormation>(
      DesignedFormation{std::move(model), std::move(trim), std::move(chart), std::move(lin), std::move(design)});
}

}  // namespace emff::sim
