#include "emff/linear/linearize.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace emff::linear {

using model::AutoDiffStateInput;
using model::kNumCoordinates;
using model::kNumInputs;
using model::kNumStates;

namespace {

using Derivatives = AutoDiffStateInput::DerType;

AutoDiffStateInput seeded(double value, int direction) {
  return AutoDiffStateInput(value, kNumStates + kNumInputs, direction);
}
AutoDiffStateInput constant(double value) { return AutoDiffStateInput(value, Derivatives::Zero()); }

}  // namespace

std::array<int, kPaperStates> paper_state_indices() {
  std::array<int, kPaperStates> index{};
  for (int i = 0; i < kPaperDofs; ++i) {
    index[i] = i;                                 // r … β3
    index[kPaperDofs + i] = kNumCoordinates + i;  // ṙ … β̇3
  }
  return index;
}

std::string paper_state_name(int index) {
  if (index < kPaperDofs) return model::coordinate_name(index);
  return std::string(model::coordinate_name(index - kPaperDofs)) + "_dot";
}

StateSpaceJacobians jacobians(const model::TwoCraftModel& model, const model::StateVector<double>& x,
                              const model::InputVector<double>& u) {
  model::StateVector<AutoDiffStateInput> x_ad;
  model::InputVector<AutoDiffStateInput> u_ad;
  for (int i = 0; i < kNumStates; ++i) x_ad(i) = seeded(x(i), i);
  for (int j = 0; j < kNumInputs; ++j) u_ad(j) = seeded(u(j), kNumStates + j);
  const model::StateVector<AutoDiffStateInput> xdot = model.state_derivative(x_ad, u_ad);
  StateSpaceJacobians J;
  for (int i = 0; i < kNumStates; ++i) {
    J.A.row(i) = xdot(i).derivatives().head<kNumStates>().transpose();
    J.B.row(i) = xdot(i).derivatives().tail<kNumInputs>().transpose();
  }
  return J;
}

ResidualJacobians residual_jacobians(const model::TwoCraftModel& model, const model::CoordinateVector<double>& q,
                                     const model::CoordinateVector<double>& qdot,
                                     const model::CoordinateVector<double>& qddot,
                                     const model::InputVector<double>& u) {
  ResidualJacobians J;
  // Pass 1: directions are (q, q̇, u); q̈ held constant.
  {
    model::CoordinateVector<AutoDiffStateInput> q_ad, qdot_ad, qddot_ad;
    model::InputVector<AutoDiffStateInput> u_ad;
    for (int i = 0; i < kNumCoordinates; ++i) {
      q_ad(i) = seeded(q(i), i);
      qdot_ad(i) = seeded(qdot(i), kNumCoordinates + i);
      qddot_ad(i) = constant(qddot(i));
    }
    for (int j = 0; j < kNumInputs; ++j) u_ad(j) = seeded(u(j), kNumStates + j);
    const auto res = model.residual(q_ad, qdot_ad, qddot_ad, u_ad);
    for (int i = 0; i < kNumCoordinates; ++i) {
      const Derivatives& d = res(i).derivatives();
      J.K.row(i) = d.head<kNumCoordinates>().transpose();
      J.C.row(i) = d.segment<kNumCoordinates>(kNumCoordinates).transpose();
      J.F.row(i) = -d.tail<kNumInputs>().transpose();
    }
  }
  // Pass 2: directions are q̈ (the residual is affine in q̈, so this is M(q) exactly).
  {
    model::CoordinateVector<AutoDiffStateInput> q_ad, qdot_ad, qddot_ad;
    model::InputVector<AutoDiffStateInput> u_ad;
    for (int i = 0; i < kNumCoordinates; ++i) {
      q_ad(i) = constant(q(i));
      qdot_ad(i) = constant(qdot(i));
      qddot_ad(i) = seeded(qddot(i), i);
    }
    for (int j = 0; j < kNumInputs; ++j) u_ad(j) = constant(u(j));
    const auto res = model.residual(q_ad, qdot_ad, qddot_ad, u_ad);
    for (int i = 0; i < kNumCoordinates; ++i) J.M.row(i) = res(i).derivatives().head<kNumCoordinates>().transpose();
  }
  return J;
}

void require_relative_equilibrium(const model::TwoCraftModel& model, const model::StateVector<double>& x,
                                  const model::InputVector<double>& u, double relative_bar) {
  // Drake's rule: refuse to linearize about a point that is not on a solution (here: constant rates, q̈ = 0).
  const model::StateVector<double> xdot = model.state_derivative(x, u);
  // The spacecraft rates set the scale; the wheels' (300 rad/s) would make the bar toothless.
  const double rate_scale = x.segment<kPaperDofs>(kNumCoordinates).cwiseAbs().maxCoeff();
  const double acceleration_bar = relative_bar * rate_scale * rate_scale * (1.0 + std::abs(x(model::kR)));
  const double worst = xdot.tail<kNumCoordinates>().cwiseAbs().maxCoeff();
  if (!(worst <= acceleration_bar)) {
    throw std::domain_error(
        fmt::format("not a relative equilibrium: largest generalized acceleration {:.3e} exceeds "
                    "{:.3e}; linearizing here would be meaningless",
                    worst, acceleration_bar));
  }
}

Linearization linearize_about_steady_spin(const model::TwoCraftModel& model, double time_s) {
  Linearization lin;
  lin.time_s = time_s;
  lin.trim = model::steady_spin(model.parameters());
  const model::StateVector<double> x0 = lin.trim.state(time_s);
  const model::InputVector<double> u0 = lin.trim.input();

  require_relative_equilibrium(model, x0, u0);

  lin.full = jacobians(model, x0, u0);
  const auto index = paper_state_indices();
  for (int i = 0; i < kPaperStates; ++i) {
    for (int j = 0; j < kPaperStates; ++j) lin.A(i, j) = lin.full.A(index[i], index[j]);
    lin.B.row(i) = lin.full.B.row(index[i]);
  }
  const int wheel_states[4] = {model::kDelta3, model::kEpsilon3, kNumCoordinates + model::kDelta3,
                               kNumCoordinates + model::kEpsilon3};
  for (int i = 0; i < kPaperStates; ++i) {
    for (int w : wheel_states) {
      lin.wheel_to_spacecraft_coupling = std::max(lin.wheel_to_spacecraft_coupling, std::abs(lin.full.A(index[i], w)));
    }
  }

  const ResidualJacobians rj = residual_jacobians(model, x0.head<kNumCoordinates>(), x0.tail<kNumCoordinates>(),
                                                  model::CoordinateVector<double>::Zero(), u0);
  lin.second_order.M = rj.M.topLeftCorner<kPaperDofs, kPaperDofs>();
  lin.second_order.C = rj.C.topLeftCorner<kPaperDofs, kPaperDofs>();
  lin.second_order.K = rj.K.topLeftCorner<kPaperDofs, kPaperDofs>();
  lin.second_order.F = rj.F.topRows<kPaperDofs>();

  // Eq. 70: multiply the wheel-acceleration rows of A, B by I3D and move the position terms to the left.
  const double I3D = model.parameters().craft_a.wheel_inertia_kg_m2[2];
  const int wheel_rows[2] = {kNumCoordinates + model::kDelta3, kNumCoordinates + model::kEpsilon3};
  const int position_columns[3] = {model::kPhi, model::kAlpha3, model::kBeta3};
  const int input_columns[4] = {model::kMuA2, model::kMuB2, model::kTAm3, model::kTBm3};
  lin.wheels.inertia = Eigen::Matrix2d::Identity() * I3D;
  for (int w = 0; w < 2; ++w) {
    for (int c = 0; c < 3; ++c) lin.wheels.stiffness(w, c) = -I3D * lin.full.A(wheel_rows[w], position_columns[c]);
    for (int c = 0; c < 4; ++c) lin.wheels.input(w, c) = I3D * lin.full.B(wheel_rows[w], input_columns[c]);
    for (int j = 0; j < kPaperStates; ++j) lin.wheels.state_coupling(w, j) = I3D * lin.full.A(wheel_rows[w], index[j]);
    lin.wheels.input_coupling.row(w) = I3D * lin.full.B.row(wheel_rows[w]);
  }
  return lin;
}

}  // namespace emff::linear
