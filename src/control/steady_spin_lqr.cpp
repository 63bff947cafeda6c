#include "emff/control/steady_spin_lqr.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "emff/linear/physical_scales.hpp"

namespace emff::control {

SteadySpinLqr design_steady_spin_lqr(const linear::Linearization& linearization, const LqrWeights& weights,
                                     const std::string& cost_level) {
  SteadySpinLqr design;
  design.cost_level = cost_level;
  std::tie(design.Q, design.R) = weights_at_level(weights, cost_level);
  if (design.Q.rows() != linear::kPaperStates || design.Q.cols() != linear::kPaperStates ||
      design.R.rows() != model::kNumInputs || design.R.cols() != model::kNumInputs) {
    throw std::invalid_argument(fmt::format("LQR weights must be 18×18 (Q) and 12×12 (R); got {}×{} and {}×{}",
                                            design.Q.rows(), design.Q.cols(), design.R.rows(), design.R.cols()));
  }
  const linear::PhysicalScales scales = linear::physical_scales(linearization.trim);
  CareOptions options;
  options.state_scale = scales.state;
  options.input_scale = scales.input;
  design.lqr = lqr(linearization.A, linearization.B, design.Q, design.R, options);
  return design;
}

}  // namespace emff::control
