#include "emff/sim/final_equilibrium.hpp"

#include <fmt/format.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "emff/linear/physical_scales.hpp"

namespace emff::sim {

namespace {

/// Re λ below −this × the spectral radius counts as strictly stable: far above the rounding of an 18×18
/// eigenvalue problem (~1e-15), far below the designs' slowest poles (−6.4e-3 1/s against a radius of 9.1 1/s for the
/// reasonable design at Table 2: 7e-4 of it).
constexpr double kStabilityTolerance = 1e-9;

std::vector<std::string> paper_dof_names() {
  std::vector<std::string> names;
  for (int i = 0; i < linear::kPaperDofs; ++i) names.push_back(linear::paper_state_name(i));
  return names;
}

bool strictly_stable(linear::ModeClass c) {
  return c == linear::ModeClass::kStableReal || c == linear::ModeClass::kStableOscillatory;
}

}  // namespace

std::string unstable_dofs(const EquilibriumStability& e) {
  std::vector<std::string> names;
  for (const auto& mode : e.unstable_modes) {
    for (const auto& p : mode.dominant) {
      if (std::find(names.begin(), names.end(), p.dof) == names.end()) names.push_back(p.dof);
    }
  }
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : " ") + n;
  return out;
}

EquilibriumStability equilibrium_stability(const ClosedLoop& loop, const Eigen::Vector2d& wheel_momenta_Nms) {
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
  const Eigen::MatrixXd closed = A - B * loop.gain();
  const linear::ModalAnalysis modes =
      linear::analyze_modes(closed, paper_dof_names(), linear::physical_scales(trim).state, kStabilityTolerance);
  EquilibriumStability out;
  out.wheel_momenta_Nms = wheel_momenta_Nms;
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

WheelMomentumPrediction predict_final_wheel_momenta(const ClosedLoop& loop, const linear::Linearization& linearization,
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

StableOffsetPrediction predict_stable_offsets(const ClosedLoop& loop, const linear::Linearization& linearization,
                                              double low_percent, double high_percent, double precision_percent) {
  if (!(low_percent < high_percent) || !(low_percent > -100.0) || !std::isfinite(high_percent) ||
      !(precision_percent > 0.0)) {
    throw std::invalid_argument(
        fmt::format("predict_stable_offsets: need -100 < low < high and precision > 0 (got "
                    "low {}, high {}, precision {})",
                    low_percent, high_percent, precision_percent));
  }
  const double r0 = loop.trim().radius_m;
  auto equilibrium = [&](double percent) {
    const WheelMomentumPrediction h =
        predict_final_wheel_momenta(loop, linearization, InitialDeviation::radial(percent / 100.0 * r0));
    return equilibrium_stability(loop, h.each_Nms);
  };
  StableOffsetPrediction out;
  out.low_percent = low_percent;
  out.high_percent = high_percent;
  out.precision_percent = precision_percent;
  // A 0.5 % grid (the wheel momentum is a quadratic in the offset, smooth), then bisection of every change.
  const int cells = std::max(1, static_cast<int>(std::ceil((high_percent - low_percent) / 0.5)));
  std::vector<double> grid;
  std::vector<bool> stable;
  for (int i = 0; i <= cells; ++i) {
    grid.push_back(low_percent + (high_percent - low_percent) * i / cells);
    stable.push_back(equilibrium(grid.back()).stable);
  }
  double interval_start = grid.front();  // meaningful while stable[i] holds
  for (int i = 0; i < cells; ++i) {
    if (stable[i] == stable[i + 1]) continue;
    double lo = grid[i], hi = grid[i + 1];
    while (hi - lo > precision_percent) {
      const double mid = 0.5 * (lo + hi);
      (equilibrium(mid).stable == stable[i] ? lo : hi) = mid;
    }
    const double at = 0.5 * (lo + hi);
    out.transitions_percent.push_back(at);
    if (stable[i]) {
      out.stable.push_back({interval_start, at});
    } else {
      interval_start = at;
    }
  }
  if (stable.back()) out.stable.push_back({interval_start, grid.back()});
  // The smallest outward offset that is not stable: the start of the outward range itself, or the end of the stable
  // interval that holds it.
  const double from = std::max(0.0, low_percent);
  if (from <= high_percent) {
    if (!equilibrium(from).stable) {
      out.first_unstable_outward_percent = from;
    } else {
      for (const auto& interval : out.stable) {
        if (interval.from_percent <= from && from <= interval.to_percent) {
          if (interval.to_percent < high_percent) out.first_unstable_outward_percent = interval.to_percent;
          break;
        }
      }
    }
  }
  if (out.first_unstable_outward_percent) {
    out.at_first_unstable = equilibrium(*out.first_unstable_outward_percent + 0.5 * precision_percent);
  }
  return out;
}

}  // namespace emff::sim
