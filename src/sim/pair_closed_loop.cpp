#include "emff/sim/pair_closed_loop.hpp"

#include <algorithm>

#include "emff/sim/coil_errors.hpp"

namespace emff::sim {

using model::AutoDiffState;

namespace {

/// The model the loop integrates: near field if asked, the coils at their offsets from the centres of mass.
model::TwoCraftModel plant_model(const model::TwoCraftModel& model, const ActuatorLimits& limits,
                                 const std::optional<model::CoilGeometry>& near_field_coils) {
  const model::TwoCraftModel loads = near_field_coils ? model.with_near_field(*near_field_coils) : model;
  if (!limits.any_coil_offsets()) return loads;
  const std::vector<Eigen::Vector3d> d = coil_offsets(limits, 2);
  return loads.with_coil_offsets(d[0], d[1]);
}

}  // namespace

PairClosedLoop::PairClosedLoop(const model::TwoCraftModel& model, const Gain& gain, ActuatorLimits limits,
                               const std::optional<model::CoilGeometry>& near_field_coils,
                               const std::optional<model::TwoCraftParameters>& design)
    : model_(plant_model(model, limits, near_field_coils)),
      design_(design.value_or(model.parameters())),
      plant_differs_(!(design_ == model.parameters())),
      trim_(model::steady_spin(design_)),
      gain_(gain),
      limits_(std::move(limits)) {
  // u = [μA1 μA2 μA3 μB1 μB2 μB3 TAm1 TAm2 TAm3 TBm1 TBm2 TBm3] (Eq. 52): craft A is 0, B is 1.
  for (int i = 0; i < 6; ++i) input_limits_[static_cast<std::size_t>(i)] = limits_.dipole(i / 3, i % 3);
  for (int i = 6; i < model::kNumInputs; ++i) {
    input_limits_[static_cast<std::size_t>(i)] = limits_.torque((i - 6) / 3, (i - 6) % 3);
  }
  saturates_ = std::any_of(input_limits_.begin(), input_limits_.end(), [](const auto& l) { return l.has_value(); });
  const std::vector<Eigen::Matrix3d> maps = coil_maps(limits_, 2);
  coil_maps_ = {maps[0], maps[1]};
  coil_errors_ = limits_.any_coil_errors();
}

template <class S>
Eigen::Matrix<S, linear::kPaperStates, 1> PairClosedLoop::deviation(double time_s,
                                                                    const model::StateVector<S>& x) const {
  const model::StateVector<double> nominal = trim_.state(time_s);
  Eigen::Matrix<S, linear::kPaperStates, 1> dx;
  for (int i = 0; i < linear::kPaperDofs; ++i) {
    dx(i) = x(i) - nominal(i);
    dx(linear::kPaperDofs + i) = x(model::kNumCoordinates + i) - nominal(model::kNumCoordinates + i);
  }
  return dx;
}

model::InputVector<double> PairClosedLoop::demand(double time_s, const model::StateVector<double>& x) const {
  return trim_.input() - gain_ * deviation(time_s, x);
}

template <class S>
model::InputVector<S> PairClosedLoop::input(double time_s, const model::StateVector<S>& x) const {
  const Eigen::Matrix<S, linear::kPaperStates, 1> dx = deviation(time_s, x);
  model::InputVector<S> u = trim_.input().template cast<S>() - gain_.template cast<S>() * dx;
  // Saturation (a clamp; its derivative is 0 where it acts, which is what an exact Jacobian of a clamp is).
  if (!saturates_) return u;
  for (int i = 0; i < model::kNumInputs; ++i) {
    const std::optional<double>& limit = input_limits_[static_cast<std::size_t>(i)];
    if (!limit) continue;
    if (u(i) > S(*limit)) u(i) = S(*limit);
    if (u(i) < S(-*limit)) u(i) = S(-*limit);
  }
  return u;
}

template <class S>
model::StateVector<S> PairClosedLoop::state_derivative(double time_s, const model::StateVector<S>& x) const {
  model::InputVector<S> u = input(time_s, x);
  if (coil_errors_) {
    for (int craft = 0; craft < 2; ++craft) {
      const Eigen::Matrix<S, 3, 1> commanded = u.template segment<3>(3 * craft);
      u.template segment<3>(3 * craft) = coil_maps_[static_cast<std::size_t>(craft)].template cast<S>() * commanded;
    }
  }
  return model_.state_derivative(x, u);
}

Eigen::Matrix<double, model::kNumStates, model::kNumStates> PairClosedLoop::jacobian(
    double time_s, const model::StateVector<double>& x) const {
  model::StateVector<AutoDiffState> x_ad;
  for (int i = 0; i < model::kNumStates; ++i) x_ad(i) = AutoDiffState(x(i), model::kNumStates, i);
  const model::StateVector<AutoDiffState> xdot = state_derivative(time_s, x_ad);
  Eigen::Matrix<double, model::kNumStates, model::kNumStates> J;
  for (int i = 0; i < model::kNumStates; ++i) J.row(i) = xdot(i).derivatives().transpose();
  return J;
}

#define EMFF_PAIR_CLOSED_LOOP_INSTANTIATE(S)                                                                      \
  template model::StateVector<S> PairClosedLoop::state_derivative<S>(double, const model::StateVector<S>&) const; \
  template model::InputVector<S> PairClosedLoop::input<S>(double, const model::StateVector<S>&) const;            \
  template Eigen::Matrix<S, linear::kPaperStates, 1> PairClosedLoop::deviation<S>(double,                         \
                                                                                  const model::StateVector<S>&) const;
EMFF_PAIR_CLOSED_LOOP_INSTANTIATE(double)
EMFF_PAIR_CLOSED_LOOP_INSTANTIATE(AutoDiffState)

}  // namespace emff::sim
