#pragma once
/// Linearization of the N-craft model about a steady spin, in the rotating frame's deviation coordinates
/// (model::RotatingFrameChart), and the tangent map that carries the paper's 22 states into them
/// (docs/n-craft-model.md §4). Both by one forward AutoDiff pass each: no finite differences.
#include <Eigen/Core>

#include "emff/model/rotating_frame.hpp"
#include "emff/model/two_craft_model.hpp"

namespace emff::linear {

/// ż ≈ A z + B Δu about z = 0, u = u0.
struct RotatingFrameLinearization {
  Eigen::MatrixXd A;  ///< chart.size() × chart.size()
  Eigen::MatrixXd B;  ///< chart.size() × model.input_size()
  /// max_i |g_i(0, u0)| / (|Ω| natural_scales_i): how far the nominal is from a relative equilibrium.
  double equilibrium_residual = 0.0;
};

/// Throws std::logic_error if (nominal, u0) is not a relative equilibrium of the chart (residual above
/// `relative_bar`), which would make A and B meaningless.
RotatingFrameLinearization linearize_in_rotating_frame(const model::RotatingFrameChart& chart,
                                                       const Eigen::VectorXd& nominal_input,
                                                       double relative_bar = 1e-9);

/// T = ∂z/∂x (chart.size() × 22) at the paper state x at time t: the chart's deviation of the two craft placed by
/// model::paper_craft_kinematics. Its columns for the wheel angles δ3, ε3 are zero (the N-craft model has none).
Eigen::MatrixXd paper_to_rotating_frame_tangent(const model::RotatingFrameChart& chart,
                                                const model::StateVector<double>& x, double time_s);

}  // namespace emff::linear
