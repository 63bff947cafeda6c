#pragma once
/// The paper's closed loop of Sec. V: the two-craft plant with u = u0 − K (x − x0(t)) (Eqs. 39-40, 54, 78), the
/// actuators' saturation after the law, and nothing else. Written once, templated on the scalar, so the integrator's
/// Jacobian is exact (AutoDiff) and the right-hand side allocates nothing. sim::PairPlant puts it behind the
/// closed-loop engine's interface.
#include <Eigen/Core>
#include <array>
#include <optional>

#include "emff/linear/linearize.hpp"
#include "emff/model/steady_spin.hpp"
#include "emff/model/two_craft_model.hpp"
#include "emff/sim/actuator_limits.hpp"

namespace emff::sim {

/// Feedback on the paper's 18 states. Angle deviations are plain differences of the (unwrapped) coordinates from
/// the nominal, Δφ = φ − φ̇0 t, Δα3 = α3 − φ̇0 t, …: the same chart the linearization used (docs/simulation.md).
class PairClosedLoop {
 public:
  using Gain = Eigen::Matrix<double, model::kNumInputs, linear::kPaperStates>;

  /// `near_field_coils`: the plant's loads from these coils' exact fields (model::TwoCraftModel::with_near_field);
  /// the trim and the gain stay the far field's, as designed. The limits of craft 0 are A's, of craft 1 B's.
  ///
  /// `design`: the parameters the law was designed for, whose steady spin is its reference x0(t) and u0; unset, the
  /// plant's own. A plant that differs from its design is a Monte Carlo sample of the nominal controller on dispersed
  /// spacecraft (docs/ensembles.md): the reference and the gain stay the nominal's, the dynamics are the sample's.
  PairClosedLoop(const model::TwoCraftModel& model, const Gain& gain, ActuatorLimits limits = {},
                 const std::optional<model::CoilGeometry>& near_field_coils = {},
                 const std::optional<model::TwoCraftParameters>& design = {});

  /// ẋ of the closed loop at time t (22 states), the coils' errors (the limits' coil_gain and coil_misalignment_rad)
  /// acting on the dipoles the law commands.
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
  /// The parameters the law was designed for (the plant's own unless the constructor was given others).
  [[nodiscard]] const model::TwoCraftParameters& design_parameters() const { return design_; }
  /// The plant's parameters are not the design's: the steady spin under u0 is in general no equilibrium of the plant.
  [[nodiscard]] bool plant_differs_from_design() const {
    return plant_differs_ || coil_errors_ || model_.has_coil_offsets();
  }
  [[nodiscard]] const Gain& gain() const { return gain_; }
  [[nodiscard]] const ActuatorLimits& limits() const { return limits_; }
  /// The clamp on each input (Eq. 52 order), resolved from the limits: unset where there is none.
  [[nodiscard]] const std::array<std::optional<double>, model::kNumInputs>& input_limits() const {
    return input_limits_;
  }

 private:
  model::TwoCraftModel model_;  // by value: a few doubles, and no dangling reference
  model::TwoCraftParameters design_;
  bool plant_differs_ = false;
  model::SteadySpin trim_;
  Gain gain_;
  ActuatorLimits limits_;
  std::array<std::optional<double>, model::kNumInputs> input_limits_;
  bool saturates_ = false;    // any input limit: the law's output is clamped
  bool coil_errors_ = false;  // the coils make g R μ, not the μ commanded (sim/coil_errors.hpp)
  std::array<Eigen::Matrix3d, 2> coil_maps_;
};

#define EMFF_PAIR_CLOSED_LOOP_EXTERN(S)                                                                           \
  extern template model::StateVector<S> PairClosedLoop::state_derivative<S>(double, const model::StateVector<S>&) \
      const;                                                                                                      \
  extern template model::InputVector<S> PairClosedLoop::input<S>(double, const model::StateVector<S>&) const;     \
  extern template Eigen::Matrix<S, linear::kPaperStates, 1> PairClosedLoop::deviation<S>(                         \
      double, const model::StateVector<S>&) const;
EMFF_PAIR_CLOSED_LOOP_EXTERN(double)
EMFF_PAIR_CLOSED_LOOP_EXTERN(model::AutoDiffState)
#undef EMFF_PAIR_CLOSED_LOOP_EXTERN

}  // namespace emff::sim
