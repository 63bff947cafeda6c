#include "emff/linear/formation_linearization.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>

namespace emff::linear {

namespace {

constexpr int kTranslation = 6;  // δρ (3) and δρ̇ (3) open each craft's chart coordinates
constexpr double kDroppedColumnBar = 1e-13;
constexpr double kStructureBar = 1e-9;

/// c̈ = −2Ω×ċ − Ω×(Ω×c): a free particle seen from the frame spinning at Ω about axis 3.
Eigen::MatrixXd free_particle_in_rotating_frame(double spin) {
  Eigen::Matrix3d W;
  W << 0, -spin, 0, spin, 0, 0, 0, 0, 0;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6, 6);
  A.topRightCorner<3, 3>().setIdentity();
  A.bottomLeftCorner<3, 3>() = -W * W;
  A.bottomRightCorner<3, 3>() = -2.0 * W;
  return A;
}

/// ‖M‖₂ of the rows of M kept (`row_kept`), the others zeroed.
double kept_rows_norm(Eigen::MatrixXd M, const std::vector<bool>& row_kept) {
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    if (!row_kept[static_cast<std::size_t>(i)]) M.row(i).setZero();
  }
  return M.norm();
}

}  // namespace

Eigen::VectorXd formation_input_scale(const model::NCraftModel& model, const model::FormationTrim& trim) {
  double dipole = 0, mass = 0, reach = 1.0;
  for (const auto& mu : trim.dipole_G_Am2) dipole = std::max(dipole, mu.norm());
  for (const auto& c : model.craft()) mass = std::max(mass, c.mass_kg);
  for (const auto& p : trim.positions_m) reach = std::max(reach, p.norm());
  const double torque = mass * reach * reach * trim.spin_rate_rad_s * trim.spin_rate_rad_s / 3.0;
  Eigen::VectorXd scale(model.input_size());
  for (int i = 0; i < model.craft_count(); ++i) {
    scale.segment<3>(model::CraftInputLayout::start(i) + model::CraftInputLayout::kDipole)
        .setConstant(dipole > 0 ? dipole : 1.0);
    scale.segment<3>(model::CraftInputLayout::start(i) + model::CraftInputLayout::kMotorTorque).setConstant(torque);
  }
  return scale;
}

model::RotatingFrameChart formation_chart(const model::NCraftModel& model, const model::FormationTrim& trim) {
  return model::RotatingFrameChart(model, trim.state, trim.spin_rate_rad_s);
}

FormationLinearization linearize_formation(const model::RotatingFrameChart& chart, const Eigen::VectorXd& nominal_input,
                                           const Eigen::VectorXd& input_scale) {
  const model::NCraftModel& model = chart.model();
  const int n = chart.size(), m = model.input_size(), craft = model.craft_count();
  if (input_scale.size() != m || !(input_scale.array() > 0).all() || !input_scale.allFinite()) {
    throw std::invalid_argument(fmt::format("linearize_formation: input_scale needs {} finite entries > 0", m));
  }
  FormationLinearization out;
  out.full = linearize_in_rotating_frame(chart, nominal_input);
  out.chart_scale = chart.natural_scales(chart.nominal_reach_m());
  out.input_scale = input_scale;
  const Eigen::VectorXd& D = out.chart_scale;
  const Eigen::MatrixXd A_hat = D.cwiseInverse().asDiagonal() * out.full.A * D.asDiagonal();
  const Eigen::MatrixXd B_hat = D.cwiseInverse().asDiagonal() * out.full.B * input_scale.asDiagonal();
  const double a_norm = std::max(A_hat.norm(), std::numeric_limits<double>::min());

  // Wheel-rate coordinates that nothing depends on.
  std::vector<bool> kept(static_cast<std::size_t>(n), true);
  for (int i = 0; i < craft; ++i) {
    const int first_wheel = chart.craft_offset(i) + 12;
    const int end = i + 1 < craft ? chart.craft_offset(i + 1) : n;
    for (int j = first_wheel; j < end; ++j) {
      const double column = A_hat.col(j).norm();
      if (column <= kDroppedColumnBar * a_norm) {
        kept[static_cast<std::size_t>(j)] = false;
        out.dropped.push_back(j);
      }
    }
  }
  for (int j = 0; j < n; ++j) {
    if (kept[static_cast<std::size_t>(j)]) out.kept.push_back(j);
  }
  for (int j : out.dropped) out.dropped_coupling = std::max(out.dropped_coupling, A_hat.col(j).norm() / a_norm);

  // The centre of mass: V (all craft displaced or moving together) and L (the mass-weighted mean).
  double total_mass = 0;
  for (const auto& c : model.craft()) total_mass += c.mass_kg;
  out.centre_of_mass_basis = Eigen::MatrixXd::Zero(n, 6);
  out.centre_of_mass_readout = Eigen::MatrixXd::Zero(6, n);
  for (int i = 0; i < craft; ++i) {
    const int o = chart.craft_offset(i);
    out.centre_of_mass_basis.block(o, 0, kTranslation, 6).setIdentity();
    out.centre_of_mass_readout.block(0, o, 6, kTranslation) =
        (model.craft()[static_cast<std::size_t>(i)].mass_kg / total_mass) * Eigen::MatrixXd::Identity(6, 6);
  }
  out.centre_of_mass_A = free_particle_in_rotating_frame(chart.spin_rate_rad_s());

  // Scaled versions of V, L and A_com (the COM coordinates scaled like a craft's translation).
  Eigen::VectorXd com_scale(6);
  com_scale << D.segment<6>(chart.craft_offset(0));
  const Eigen::MatrixXd V_hat = D.cwiseInverse().asDiagonal() * out.centre_of_mass_basis * com_scale.asDiagonal();
  const Eigen::MatrixXd L_hat = com_scale.cwiseInverse().asDiagonal() * out.centre_of_mass_readout * D.asDiagonal();
  const Eigen::MatrixXd A_com_hat =
      com_scale.cwiseInverse().asDiagonal() * out.centre_of_mass_A * com_scale.asDiagonal();
  out.centre_of_mass_residual = (kept_rows_norm(A_hat * V_hat - V_hat * A_com_hat, kept) +
                                 (L_hat * A_hat - A_com_hat * L_hat).norm() + (L_hat * B_hat).norm()) /
                                a_norm;

  // y: the kept coordinates but the last craft's translation, relative to the centre of mass.
  const int last = chart.craft_offset(craft - 1);
  std::vector<int> selected;
  for (int j : out.kept) {
    if (j < last || j >= last + kTranslation) selected.push_back(j);
  }
  const int r = static_cast<int>(selected.size());
  Eigen::MatrixXd select = Eigen::MatrixXd::Zero(r, n);
  for (int k = 0; k < r; ++k) select(k, selected[static_cast<std::size_t>(k)]) = 1.0;
  out.readout = select * (Eigen::MatrixXd::Identity(n, n) - out.centre_of_mass_basis * out.centre_of_mass_readout);
  // Y: each selected coordinate as itself; the last craft's translation from L z = 0.
  out.reconstruction = select.transpose();
  const double last_mass = model.craft().back().mass_kg;
  for (int i = 0; i + 1 < craft; ++i) {
    const int o = chart.craft_offset(i);
    for (int k = 0; k < r; ++k) {
      const int j = selected[static_cast<std::size_t>(k)];
      if (j >= o && j < o + kTranslation) {
        out.reconstruction(last + (j - o), k) = -model.craft()[static_cast<std::size_t>(i)].mass_kg / last_mass;
      }
    }
  }
  out.A = out.readout * out.full.A * out.reconstruction;
  out.B = out.readout * out.full.B;
  out.reduced_scale.resize(r);
  for (int k = 0; k < r; ++k) {
    const int j = selected[static_cast<std::size_t>(k)];
    out.reduced_scale(k) = D(j);
    out.reduced_names.push_back(chart.coordinate_name(j));
  }
  const Eigen::MatrixXd Y_hat = D.cwiseInverse().asDiagonal() * out.reconstruction * out.reduced_scale.asDiagonal();
  const Eigen::MatrixXd A_r_hat =
      out.reduced_scale.cwiseInverse().asDiagonal() * out.A * out.reduced_scale.asDiagonal();
  out.invariance_residual = kept_rows_norm(A_hat * Y_hat - Y_hat * A_r_hat, kept) / a_norm;
  if (!(out.centre_of_mass_residual <= kStructureBar && out.invariance_residual <= kStructureBar &&
        out.dropped_coupling <= kStructureBar)) {
    throw std::logic_error(fmt::format(
        "linearize_formation: the centre-of-mass structure does not hold (COM residual {:.3g}, invariance {:.3g}, "
        "dropped coupling {:.3g}; bar {:.0e})",
        out.centre_of_mass_residual, out.invariance_residual, out.dropped_coupling, kStructureBar));
  }
  out.controllability = analyze_controllability(out.A, out.B, out.reduced_scale, input_scale);
  return out;
}

}  // namespace emff::linear
