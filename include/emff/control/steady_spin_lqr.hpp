#pragma once
/// LQR design for the spinning array (Sec. IV.C-D): the Riccati solve on the 18-state linearization, scaled by
/// the physical magnitudes of states and inputs.
#include <string>

#include "emff/control/lqr.hpp"
#include "emff/control/lqr_weights.hpp"
#include "emff/linear/linearize.hpp"

namespace emff::control {

struct SteadySpinLqr {
  std::string cost_level;
  Eigen::MatrixXd Q, R;  ///< the weights used (R already multiplied by the level's factor)
  LqrResult lqr;         ///< K (12×18, u = u0 − K Δx), P, closed-loop eigenvalues, residual, condition
};

/// Designs the controller at one cost level; throws what lqr/solve_care throws (bad weights, unstabilizable,
/// residual above the 1e-10 bar) and std::invalid_argument for an unknown level or wrong sizes.
SteadySpinLqr design_steady_spin_lqr(const linear::Linearization& linearization, const LqrWeights& weights,
                                     const std::string& cost_level);

}  // namespace emff::control
