#include "emff/sim/pair_equilibrium.hpp"

#include <fmt/format.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "emff/linear/physical_scales.hpp"

namespace emff::sim {

namespace {

std::vector<std::string> paper_dof_names() {
  std::vector<std::string> names;
  for (int i = 0; i < linear::kPaperDofs; ++i) names.push_back(linear::paper_state_name(i));
  return names;
}

bool strictly_stable(linear::ModeClass c) {
  return c == linear::ModeClass::kStableReal || c == linear::ModeClass::kStableOscillatory;
}

}  // namespace

EquilibriumStability equilibrium_stability(const PairClosedLoop& loop, const Eigen::Vector2d& wheel_momenta_Nms) {
  // The design model's equilibria: with a near-field plant the steady spin under u0 is no equilibrium (the coils pull
  // 5 (R/d)² less than the dipoles), and the equilibria of the plant itself are not analysed (docs/near-field.md).
  const model::TwoCraftModel model = loop.model().far_field();
  const model::SteadySpin& trim = loop.trim();
  const model::StateVector<double> x =
      model::steady_spin_with_wheel_momenta(model.parameters(), trim, 0.0, wheel_momenta_Nms);
  const model::InputVector<double> u = trim.input();
  linear::require_relative_equilibrium(model, x, u);  // by construction; refuse rather than linearize elsewhere
  const linear::StateSpaceJacobians J = linear::jacobians(model, x, u);
  const auto index = linear::paper_state_indices();
  Eigen::MatrixXd A(linear::kPaperStates, linear::kPaperStates), B(linear::kPaperStates, model::kNumInputs);
  for (int i = 0; i < linear::kPaperStates; ++i) {
    for (int j = 0; j < linear::kPaperStates; ++j) A(i, j) = J.A(index[i], index[j]);
    B.row(i) = J.B.row(index[i]);
  }
  return closed_loop_stability(A - B * loop.gain(), trim, wheel_momenta_Nms);
}

EquilibriumStability end_state_stability(const PairClosedLoop& loop, double time_s,
                                         const model::StateVector<double>& x) {
  // The plant's own closed loop (its parameters, its force model, the clamps acting there), linearized by AutoDiff at
  // the state the run ended on and read on the paper's 18 states, as A − B K is above.
  const Eigen::Matrix<double, model::kNumStates, model::kNumStates> J = loop.jacobian(time_s, x);
  const auto index = linear::paper_state_indices();
  Eigen::MatrixXd closed(linear::kPaperStates, linear::kPaperStates);
  for (int i = 0; i < linear::kPaperStates; ++i) {
    for (int j = 0; j < linear::kPaperStates; ++j) closed(i, j) = J(index[i], index[j]);
  }
  return closed_loop_stability(closed, loop.trim(), loop.model().wheel_momenta_Nms(x));
}

EquilibriumStability closed_loop_stability(const Eigen::MatrixXd& closed, const model::SteadySpin& trim,
                                           const Eigen::Vector2d& wheel_momenta_Nms) {
  const linear::ModalAnalysis modes = linear::analyze_modes(
      closed, paper_dof_names(), linear::physical_scales(trim).state, kEquilibriumStabilityTolerance);
  EquilibriumStability out;
  out.wheel_momenta_Nms = wheel_momenta_Nms;  // Vector2d into VectorXd
  out.closed_loop_eigenvalues.resize(static_cast<Eigen::Index>(modes.modes.size()));
  out.max_real_part = -INFINITY;
  for (std::size_t k = 0; k < modes.modes.size(); ++k) {
    const linear::Mode& m = modes.modes[k];
    out.closed_loop_eigenvalues(static_cast<Eigen::Index>(k)) = m.eigenvalue;
    out.max_real_part = std::max(out.max_real_part, m.eigenvalue.real());
    if (!strictly_stable(m.classification)) out.unstable_modes.push_back(m);
  }
  out.stable = out.unstable_modes.empty();
  return out;
}

WheelMomentumPrediction predict_final_wheel_momenta(const PairClosedLoop& loop,
                                                    const linear::Linearization& linearization,
                                                    const InitialDeviation& deviation) {
  const model::TwoCraftModel& model = loop.model();
  const model::TwoCraftParameters& p = model.parameters();
  WheelMomentumPrediction out;
  if (!p.wheel_stores_momentum) return out;  // nothing stored: the loop ends on the nominal itself
  const model::SteadySpin& trim = loop.trim();
  const model::StateVector<double> x0 = initial_state(trim, deviation);
  const double m = p.craft_a.total_mass_kg(), r0 = trim.radius_m, spin = trim.spin_rate_rad_s;
  const double J3 = p.craft_a.body_inertia_kg_m2[2];  // J'3 = I3A when RW-3 stores momentum (derivation.md §3.2)
  // At the nominal spin the array holds 2 (m r0² + J'3) φ̇0 besides the wheels (Eq. 55 for two craft).
  out.total_Nms = model.total_angular_momentum<double>(x0)(2) - 2.0 * (m * r0 * r0 + J3) * spin;

  const Eigen::MatrixXd closed = linearization.A - linearization.B * loop.gain();
  const Eigen::VectorXd integral = -closed.partialPivLu().solve(deviation.paper_states());  // ∫₀^∞ Δx dt
  const Eigen::Vector2d h0 = model.wheel_momenta_Nms(x0);
  out.linear_Nms(0) = h0(0) - loop.gain().row(model::kTAm3).dot(integral);
  out.linear_Nms(1) = h0(1) - loop.gain().row(model::kTBm3).dot(integral);
  const double half_difference = 0.5 * (out.linear_Nms(0) - out.linear_Nms(1));
  out.each_Nms = Eigen::Vector2d(0.5 * out.total_Nms + half_difference, 0.5 * out.total_Nms - half_difference);
  return out;
}

}  // namespace emff::sim
