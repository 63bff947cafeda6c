#include "emff/linear/rotating_frame_linearization.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "emff/model/autodiff.hpp"
#include "emff/model/two_craft_mapping.hpp"

namespace emff::linear {

using model::AutoDiffDirectional;

namespace {

using DirectionalVector = Eigen::Matrix<AutoDiffDirectional, Eigen::Dynamic, 1>;

/// `values` with derivative 1 in entry `direction` and 0 elsewhere (direction outside the vector: all 0).
DirectionalVector seeded(const Eigen::VectorXd& values, Eigen::Index direction) {
  DirectionalVector out(values.size());
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    out(i) = AutoDiffDirectional(values(i), Eigen::Matrix<double, 1, 1>(i == direction ? 1.0 : 0.0));
  }
  return out;
}

Eigen::VectorXd derivatives_of(const DirectionalVector& v) {
  Eigen::VectorXd out(v.size());
  for (Eigen::Index i = 0; i < v.size(); ++i) out(i) = v(i).derivatives()(0);
  return out;
}

}  // namespace

RotatingFrameLinearization linearize_in_rotating_frame(const model::RotatingFrameChart& chart,
                                                       const Eigen::VectorXd& nominal_input, double relative_bar) {
  const int n = chart.size();
  const int m = chart.model().input_size();
  if (nominal_input.size() != m) {
    throw std::invalid_argument(
        fmt::format("linearize_in_rotating_frame: {} inputs given, the model has {}", nominal_input.size(), m));
  }
  // One forward pass per column: direction k < n moves z_k, direction n + j moves u_j.
  const Eigen::VectorXd z0 = Eigen::VectorXd::Zero(n);
  RotatingFrameLinearization out;
  out.A.resize(n, n);
  out.B.resize(n, m);
  for (int k = 0; k < n + m; ++k) {
    const DirectionalVector zdot =
        chart.deviation_derivative<AutoDiffDirectional>(seeded(z0, k), seeded(nominal_input, k - n), 0.0);
    (k < n ? out.A.col(k) : out.B.col(k - n)) = derivatives_of(zdot);
  }
  const Eigen::VectorXd residual = chart.deviation_derivative<double>(z0, nominal_input, 0.0);
  // Natural size of each rate of change on the nominal: |Ω| times the coordinate's own scale.
  const Eigen::VectorXd scale = std::abs(chart.spin_rate_rad_s()) * chart.natural_scales(chart.nominal_reach_m());
  out.equilibrium_residual = residual.cwiseAbs().cwiseQuotient(scale).maxCoeff();
  if (!(out.equilibrium_residual <= relative_bar)) {
    throw std::domain_error(fmt::format(
        "linearize_in_rotating_frame: the nominal is not a relative equilibrium (scaled residual {:.3g} > {:.3g})",
        out.equilibrium_residual, relative_bar));
  }
  return out;
}

Eigen::MatrixXd paper_to_rotating_frame_tangent(const model::RotatingFrameChart& chart,
                                                const model::StateVector<double>& x, double time_s) {
  if (chart.model().craft_count() != 2) {
    throw std::invalid_argument("paper_to_rotating_frame_tangent needs a two-craft chart");
  }
  Eigen::MatrixXd T(chart.size(), model::kNumStates);
  for (int k = 0; k < model::kNumStates; ++k) {
    const model::StateVector<AutoDiffDirectional> x_ad = seeded(x, k);
    const auto both = model::paper_craft_kinematics<AutoDiffDirectional>(x_ad);
    T.col(k) = derivatives_of(chart.deviation<AutoDiffDirectional>({both[0], both[1]}, time_s));
  }
  return T;
}

}  // namespace emff::linear
