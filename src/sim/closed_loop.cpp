#include "emff/sim/closed_loop.hpp"

#include <algorithm>

namespace emff::sim {

using model::AutoDiffState;

ClosedLoop::ClosedLoop(const model::TwoCraftModel& model, const Gain& gain, ActuatorLimits limits,
                       const std::optional<model::CoilGeometry>& near_field_coils)
    : model_(near_field_coils ? model.with_near_field(*near_field_coils) : model),
      trim_(model::steady_spin(model.parameters())),
      gain_(gain),
      limits_(limits) {}

template <class S>
Eigen::Matrix<S, linear::kPaperStates, 1> ClosedLoop::deviation(double time_s, const model::StateVector<S>& x) const {
  const model::StateVector<double> nominal = trim_.state(time_s);
  Eigen::Matrix<S, linear::kPaperStates, 1> dx;
  for (int i = 0; i < linear::kPaperDofs; ++i) {
    dx(i) = x(i) - nominal(i);
    dx(linear::kPaperDofs + i) = x(model::kNumCoordinates + i) - nominal(model::kNumCoordinates + i);
  }
  return dx;
}

model::InputVector<double> ClosedLoop::demand(double time_s, const model::StateVector<double>& x) const {
  return trim_.input() - gain_ * deviation(time_s, x);
}

template <class S>
model::InputVector<S> ClosedLoop::input(double time_s, const model::StateVector<S>& x) const {
  const Eigen::Matrix<S, linear::kPaperStates, 1> dx = deviation(time_s, x);
  model::InputVector<S> u = trim_.input().template cast<S>() - gain_.template cast<S>() * dx;
  // Saturation (a clamp; its derivative is 0 where it acts, which is what an exact Jacobian of a clamp is).
  auto clamp = [](S& value, double limit) {
    if (value > S(limit)) value = S(limit);
    if (value < S(-limit)) value = S(-limit);
  };
  if (limits_.dipole_Am2) {
    for (int i = 0; i < 6; ++i) clamp(u(i), *limits_.dipole_Am2);
  }
  if (limits_.torque_Nm) {
    for (int i = 6; i < model::kNumInputs; ++i) clamp(u(i), *limits_.torque_Nm);
  }
  return u;
}

template <class S>
model::StateVector<S> ClosedLoop::state_derivative(double time_s, const model::StateVector<S>& x) const {
  return model_.state_derivative(x, input(time_s, x));
}

Eigen::Matrix<double, model::kNumStates, model::kNumStates> ClosedLoop::jacobian(
    double time_s, const model::StateVector<double>& x) const {
  model::StateVector<AutoDiffState> x_ad;
  for (int i = 0; i < model::kNumStates; ++i) x_ad(i) = AutoDiffState(x(i), model::kNumStates, i);
  const model::StateVector<AutoDiffState> xdot = state_derivative(time_s, x_ad);
  Eigen::Matrix<double, model::kNumStates, model::kNumStates> J;
  for (int i = 0; i < model::kNumStates; ++i) J.row(i) = xdot(i).derivatives().transpose();
  return J;
}

#define EMFF_CLOSED_LOOP_INSTANTIATE(S)                                                                             \
  template model::StateVector<S> ClosedLoop::state_derivative<S>(double, const model::StateVector<S>&) const;       \
  template model::InputVector<S> ClosedLoop::input<S>(double, const model::StateVector<S>&) const;                  \
  template Eigen::Matrix<S, linear::kPaperStates, 1> ClosedLoop::deviation<S>(double, const model::StateVector<S>&) \
      const;
EMFF_CLOSED_LOOP_INSTANTIATE(double)
EMFF_CLOSED_LOOP_INSTANTIATE(AutoDiffState)

}  // namespace emff::sim
