#include "emff/control/formation_lqr.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>

namespace emff::control {

namespace {

/// Q on the chart coordinates: Σ w sᵀs over the weighted quantities s (rows of z, or of A z for θ̇).
Eigen::MatrixXd chart_state_weight(const linear::FormationLinearization& lin, const model::RotatingFrameChart& chart,
                                   const FormationLqrWeights& weights) {
  const int n = chart.size();
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < chart.model().craft_count(); ++i) {
    const CraftLqrWeights& w = weights.craft[static_cast<std::size_t>(i)];
    const int o = chart.craft_offset(i);
    for (int k = 0; k < 3; ++k) {
      Q(o + k, o + k) += w.position_per_m2(k);
      Q(o + 3 + k, o + 3 + k) += w.velocity_s2_per_m2(k);
      Q(o + 6 + k, o + 6 + k) += w.attitude_per_rad2(k);
      const Eigen::RowVectorXd rate = lin.full.A.row(o + 6 + k);  // θ̇_k to first order
      Q += w.attitude_rate_s2_per_rad2(k) * rate.transpose() * rate;
    }
  }
  return Q;
}

void check_weights(const FormationLqrWeights& weights, int craft) {
  if (static_cast<int>(weights.craft.size()) != craft) {
    throw std::invalid_argument(
        fmt::format("formation LQR: weights for {} craft, the formation has {}", weights.craft.size(), craft));
  }
  for (std::size_t i = 0; i < weights.craft.size(); ++i) {
    const CraftLqrWeights& w = weights.craft[i];
    const bool states_ok = (w.position_per_m2.array() >= 0).all() && (w.velocity_s2_per_m2.array() >= 0).all() &&
                           (w.attitude_per_rad2.array() >= 0).all() && (w.attitude_rate_s2_per_rad2.array() >= 0).all();
    const bool inputs_ok = (w.dipole_per_A2m4.array() > 0).all() && (w.motor_torque_per_N2m2.array() > 0).all();
    if (!states_ok || !inputs_ok) {
      throw std::invalid_argument(fmt::format(
          "formation LQR: spacecraft {} has a negative state weight or an input weight that is not > 0", i + 1));
    }
  }
}

}  // namespace

FormationLqr design_formation_lqr(const linear::FormationLinearization& lin, const model::RotatingFrameChart& chart,
                                  const FormationLqrWeights& weights, const std::string& cost_level) {
  const int craft = chart.model().craft_count();
  check_weights(weights, craft);
  const auto level = weights.cost_levels.find(cost_level);
  if (level == weights.cost_levels.end()) {
    std::string known;
    for (const auto& [name, factor] : weights.cost_levels) known += (known.empty() ? "" : ", ") + name;
    throw std::invalid_argument(fmt::format("unknown cost level \"{}\"; known levels: {}", cost_level, known));
  }
  if (!lin.controllability.stabilizable) {
    std::string modes;
    for (const auto& l : lin.controllability.uncontrollable_eigenvalues) {
      modes += fmt::format("{}{:.4g}{:+.4g}i", modes.empty() ? "" : ", ", l.real(), l.imag());
    }
    throw std::invalid_argument(fmt::format(
        "formation LQR: relative to the centre of mass the array is not stabilizable: no input reaches the modes at "
        "{} 1/s (scaled PBH). A conserved angular momentum with no torque-source wheel on its axis, or a craft "
        "whose trim dipole is zero, leaves modes like these",
        modes));
  }
  FormationLqr out;
  out.cost_level = cost_level;
  const Eigen::MatrixXd Q_chart = chart_state_weight(lin, chart, weights);
  out.Q = lin.reconstruction.transpose() * Q_chart * lin.reconstruction;
  out.Q = 0.5 * (out.Q + out.Q.transpose());
  Eigen::VectorXd input_weight(chart.model().input_size());
  for (int i = 0; i < craft; ++i) {
    const CraftLqrWeights& w = weights.craft[static_cast<std::size_t>(i)];
    input_weight.segment<3>(model::CraftInputLayout::start(i) + model::CraftInputLayout::kDipole) = w.dipole_per_A2m4;
    input_weight.segment<3>(model::CraftInputLayout::start(i) + model::CraftInputLayout::kMotorTorque) =
        w.motor_torque_per_N2m2;
  }
  out.R = (level->second * input_weight).asDiagonal();
  CareOptions options;
  options.state_scale = lin.reduced_scale;
  options.input_scale = lin.input_scale;
  out.lqr = lqr(lin.A, lin.B, out.Q, out.R, options);
  out.chart_gain = out.lqr.K * lin.readout;

  // In the basis T = [Y, V, E_dropped] the full closed loop A − B K W is block lower triangular, with diagonal blocks
  // A_r − B_r K, A_com and 0 (docs/n-craft-control.md §3): its spectrum is the union of theirs. The blocks above the
  // diagonal are computed, not assumed; accounting_error is their size.
  const Eigen::MatrixXd closed = lin.full.A - lin.full.B * out.chart_gain;
  const int n = chart.size(), r = static_cast<int>(lin.A.rows()), d = static_cast<int>(lin.dropped.size());
  const Eigen::VectorXd& D = lin.chart_scale;
  Eigen::MatrixXd T(n, n);
  T.leftCols(r) = lin.reconstruction * lin.reduced_scale.asDiagonal();
  Eigen::VectorXd com_scale = D.segment<6>(chart.craft_offset(0));
  T.middleCols(r, 6) = lin.centre_of_mass_basis * com_scale.asDiagonal();
  for (int k = 0; k < d; ++k)
    T.col(r + 6 + k) = D(lin.dropped[static_cast<std::size_t>(k)]) *
                       Eigen::VectorXd::Unit(n, lin.dropped[static_cast<std::size_t>(k)]);
  const Eigen::MatrixXd blocks = T.partialPivLu().solve(closed * T);
  const double size = std::max(blocks.norm(), std::numeric_limits<double>::min());
  const double above = blocks.topRightCorner(r, n - r).norm() + blocks.block(r, r + 6, 6, d).norm();
  const double diagonal =
      (blocks.topLeftCorner(r, r) -
       lin.reduced_scale.cwiseInverse().asDiagonal() * (lin.A - lin.B * out.lqr.K) * lin.reduced_scale.asDiagonal())
          .norm() +
      (blocks.block(r, r, 6, 6) - com_scale.cwiseInverse().asDiagonal() * lin.centre_of_mass_A * com_scale.asDiagonal())
          .norm() +
      blocks.bottomRightCorner(d, d).norm();
  out.accounting_error = (above + diagonal) / size;
  // A_com's eigenvalues in closed form (a numerical eigensolver moves its Jordan blocks by √ε): the axial drift 0, 0
  // and the in-plane drift ±iΩ twice, (d/dt + iΩ)² w = 0 for w = x + iy.
  const double spin = chart.spin_rate_rad_s();
  out.centre_of_mass_eigenvalues.resize(6);
  out.centre_of_mass_eigenvalues << 0.0, 0.0, std::complex<double>(0, spin), std::complex<double>(0, spin),
      std::complex<double>(0, -spin), std::complex<double>(0, -spin);
  out.dropped_zero_eigenvalues = d;
  out.closed_loop_eigenvalues.resize(n);
  out.closed_loop_eigenvalues << out.lqr.closed_loop_eigenvalues, out.centre_of_mass_eigenvalues,
      Eigen::VectorXcd::Zero(d);
  return out;
}

}  // namespace emff::control
