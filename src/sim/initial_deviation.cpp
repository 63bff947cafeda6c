#include "emff/sim/initial_deviation.hpp"

#include <fmt/format.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "emff/linear/physical_scales.hpp"

namespace emff::sim {

namespace {

constexpr std::array<std::string_view, kInitialDeviations> kNames = {
    "r",          "phi",       "psi",       "alpha1",    "alpha2",     "alpha3",      "beta1",
    "beta2",      "beta3",     "r_dot",     "phi_dot",   "psi_dot",    "alpha1_dot",  "alpha2_dot",
    "alpha3_dot", "beta1_dot", "beta2_dot", "beta3_dot", "delta3_dot", "epsilon3_dot"};

}  // namespace

InitialDeviation InitialDeviation::radial(double offset_m) {
  InitialDeviation d;
  d.values(model::kR) = offset_m;
  return d;
}

const std::array<std::string_view, kInitialDeviations>& initial_deviation_names() { return kNames; }

std::string initial_deviation_name_list() {
  std::string out;
  for (const auto name : kNames) out += (out.empty() ? "" : ", ") + std::string(name);
  return out;
}

Eigen::Matrix<double, kInitialDeviations, 1> initial_deviation_bounds(double separation_fraction, double angle_rad,
                                                                      double rate_per_s, double r0) {
  Eigen::Matrix<double, kInitialDeviations, 1> bound;
  bound.head<linear::kPaperDofs>().setConstant(angle_rad);
  bound.segment<linear::kPaperDofs>(linear::kPaperDofs).setConstant(rate_per_s);
  bound(model::kR) = separation_fraction * r0;
  bound(linear::kPaperDofs + model::kR) = rate_per_s * r0;
  bound.tail<2>().setConstant(kMaxWheelRateDeviation_rad_s);
  return bound;
}

RadialRange radial_start_range(const DivergenceBounds& bounds, double r0) {
  return {-bounds.separation_fraction * r0, bounds.escape_fraction * r0};
}

std::optional<int> initial_deviation_index(std::string_view name) {
  for (int i = 0; i < kInitialDeviations; ++i) {
    if (kNames[static_cast<std::size_t>(i)] == name) return i;
  }
  return std::nullopt;
}

std::string_view initial_deviation_unit(int index) {
  if (index == model::kR) return "m";
  if (index == linear::kPaperDofs + model::kR) return "m/s";
  return index < linear::kPaperDofs ? "rad" : "rad/s";
}

model::StateVector<double> initial_state(const model::SteadySpin& trim, const InitialDeviation& deviation) {
  model::StateVector<double> x = trim.state(0.0);
  const auto index = linear::paper_state_indices();
  for (int i = 0; i < linear::kPaperStates; ++i) x(index[i]) += deviation.values(i);
  x(model::kNumCoordinates + model::kDelta3) += deviation.values(kWheelRateA);
  x(model::kNumCoordinates + model::kEpsilon3) += deviation.values(kWheelRateB);
  return x;
}

InitialDeviation deviation_of(const model::SteadySpin& trim, double time_s, const model::StateVector<double>& x) {
  const model::StateVector<double> nominal = trim.state(time_s);
  const auto index = linear::paper_state_indices();
  InitialDeviation d;
  for (int i = 0; i < linear::kPaperStates; ++i) d.values(i) = x(index[i]) - nominal(index[i]);
  d.values(kWheelRateA) = x(model::kNumCoordinates + model::kDelta3) - nominal(model::kNumCoordinates + model::kDelta3);
  d.values(kWheelRateB) =
      x(model::kNumCoordinates + model::kEpsilon3) - nominal(model::kNumCoordinates + model::kEpsilon3);
  return d;
}

Eigen::Matrix<double, kInitialDeviations, 1> initial_deviation_scales(const model::SteadySpin& trim) {
  Eigen::Matrix<double, kInitialDeviations, 1> scale;
  scale.head<linear::kPaperStates>() = linear::physical_scales(trim).state;
  scale.tail<2>().setConstant(std::max(std::abs(trim.wheel_rate_rad_s), std::abs(trim.spin_rate_rad_s)));
  return scale;
}

}  // namespace emff::sim
