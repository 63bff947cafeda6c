#pragma once
/// The nonlinear closed loop of Sec. V: the two-craft plant with u = u0 − K (x − x0(t)) (Eqs. 39-40, 54, 78),
/// optional actuator saturation, and the deviation bounds that define divergence. Written once, templated on the
/// scalar, so the integrator's Jacobian is exact (AutoDiff) and the right-hand side allocates nothing.
#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>

#include "emff/linear/linearize.hpp"
#include "emff/model/steady_spin.hpp"
#include "emff/model/two_craft_model.hpp"

namespace emff::sim {

/// Actuator limits applied as saturation after the feedback law (off by default, as in the paper).
struct ActuatorLimits {
  std::optional<double> dipole_Am2;  ///< |μ| per coil: saturates the command
  std::optional<double> torque_Nm;   ///< |T_m| per wheel motor: saturates the command
  /// |δ̇3| of RW-3 relative to its body (rad/s). A trim beyond it is refused at load; a run reports when and for how
  /// long it is exceeded. The plant does not cut the motor there (a real wheel's drive would): it is a check.
  std::optional<double> wheel_speed_rad_s;
  /// Where the dipole limit comes from: "[simulation] dipole_limit_Am2", or the coil design's formula (Eq. 19, 82).
  std::string dipole_limit_origin;
};

/// Deviation bounds: leaving any of them counts as divergence (CVODE root functions watch them).
struct DivergenceBounds {
  /// |Δr| / r0: outward the craft escape, inward they collide (r → 0; the far-field model fails first).
  double radius_fraction = 0.9;
  double angle_rad = 1.0;  ///< |Δψ|, |Δα_i|, |Δβ_i|, |Δφ| (α2, β2 = ±π/2 is gimbal lock)
  /// |Δψ̇|, |Δα̇_i|, |Δβ̇_i|, |Δφ̇| in rad/s and |Δṙ| / r0 in 1/s: a runaway whose rates blow up in finite time
  /// while the angles are still small (the dipole feedback's bilinear yaw torque, docs/simulation.md) crosses this.
  double rate_per_s = 1.0;
};

/// Feedback on the paper's 18 states. Angle deviations are plain differences of the (unwrapped) coordinates from
/// the nominal, Δφ = φ − φ̇0 t, Δα3 = α3 − φ̇0 t, …: the same chart the linearization used (docs/simulation.md).
class ClosedLoop {
 public:
  using Gain = Eigen::Matrix<double, model::kNumInputs, linear::kPaperStates>;

  /// `near_field_coils`: the plant's loads from these coils' exact fields (model::TwoCraftModel::with_near_field);
  /// the trim and the gain stay the far field's, as designed.
  ClosedLoop(const model::TwoCraftModel& model, const Gain& gain, ActuatorLimits limits = {},
             const std::optional<model::CoilGeometry>& near_field_coils = {});

  /// ẋ of the closed loop at time t (22 states).
  template <class S>
  model::StateVector<S> state_derivative(double time_s, const model::StateVector<S>& x) const;

  /// The actuator signals u(t, x) actually applied (after saturation).
  template <class S>
  model::InputVector<S> input(double time_s, const model::StateVector<S>& x) const;

  /// The feedback law's demand u0 − K Δx before any saturation (what the summary compares with the limits).
  [[nodiscard]] model::InputVector<double> demand(double time_s, const model::StateVector<double>& x) const;

  /// Δx on the paper's 18 states: x − x0(t) in the linearization's chart.
  template <class S>
  Eigen::Matrix<S, linear::kPaperStates, 1> deviation(double time_s, const model::StateVector<S>& x) const;

  /// Exact Jacobian ∂ẋ/∂x (22×22) by AutoDiff of state_derivative.
  Eigen::Matrix<double, model::kNumStates, model::kNumStates> jacobian(double time_s,
                                                                       const model::StateVector<double>& x) const;

  [[nodiscard]] const model::SteadySpin& trim() const { return trim_; }
  [[nodiscard]] const model::TwoCraftModel& model() const { return model_; }
  [[nodiscard]] const Gain& gain() const { return gain_; }
  [[nodiscard]] const ActuatorLimits& limits() const { return limits_; }

 private:
  model::TwoCraftModel model_;  // by value: a few doubles, and no dangling reference
  model::SteadySpin trim_;
  Gain gain_;
  ActuatorLimits limits_;
};

#define EMFF_CLOSED_LOOP_EXTERN(S)                                                                                   \
  extern template model::StateVector<S> ClosedLoop::state_derivative<S>(double, const model::StateVector<S>&) const; \
  extern template model::InputVector<S> ClosedLoop::input<S>(double, const model::StateVector<S>&) const;            \
  extern template Eigen::Matrix<S, linear::kPaperStates, 1> ClosedLoop::deviation<S>(                                \
      double, const model::StateVector<S>&) const;
EMFF_CLOSED_LOOP_EXTERN(double)
EMFF_CLOSED_LOOP_EXTERN(model::AutoDiffState)
#undef EMFF_CLOSED_LOOP_EXTERN

}  // namespace emff::sim
