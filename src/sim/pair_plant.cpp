#include "emff/sim/pair_plant.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "emff/linear/physical_scales.hpp"
#include "emff/sim/initial_deviation.hpp"
#include "emff/sim/pair_equilibrium.hpp"

namespace emff::sim {
namespace {

model::StateVector<double> fixed_state(Eigen::Ref<const Eigen::VectorXd> x) { return model::StateVector<double>(x); }

InitialDeviation as_deviation(const Eigen::VectorXd& start) {
  if (start.size() != kInitialDeviations) {
    throw std::invalid_argument(
        fmt::format("the pair's start has {} coordinates, not {}", kInitialDeviations, start.size()));
  }
  InitialDeviation d;
  d.values = start;
  return d;
}

}  // namespace

Eigen::VectorXd pair_state_scales(const model::SteadySpin& trim) {
  const linear::PhysicalScales scales = linear::physical_scales(trim);
  Eigen::VectorXd scale(model::kNumStates);
  const auto index = linear::paper_state_indices();
  for (int i = 0; i < linear::kPaperStates; ++i) scale(index[i]) = scales.state(i);
  const double wheel_rate = std::max(std::abs(trim.wheel_rate_rad_s), std::abs(trim.spin_rate_rad_s));
  scale(model::kDelta3) = scale(model::kEpsilon3) = 1.0;
  scale(model::kNumCoordinates + model::kDelta3) = scale(model::kNumCoordinates + model::kEpsilon3) = wheel_rate;
  return scale;
}

OdeSystem pair_closed_loop_system(const PairClosedLoop& loop) {
  OdeSystem system;
  system.size = model::kNumStates;
  system.rhs = [&loop](double t, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> xdot) {
    xdot = loop.state_derivative<double>(t, model::StateVector<double>(x));
  };
  system.jacobian = [&loop](double t, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> J) {
    J = loop.jacobian(t, model::StateVector<double>(x));
  };
  return system;
}

PairPlant::PairPlant(const model::TwoCraftModel& model, linear::Linearization linearization,
                     const PairClosedLoop::Gain& gain, ActuatorLimits limits,
                     const std::optional<model::CoilGeometry>& near_field_coils,
                     const std::optional<model::TwoCraftParameters>& plant_parameters)
    : loop_(plant_parameters ? model::TwoCraftModel(*plant_parameters) : model, gain, limits, near_field_coils,
            model.parameters()),
      linearization_(std::move(linearization)) {
  if (plant_parameters && plant_parameters->wheel_stores_momentum != model.parameters().wheel_stores_momentum) {
    throw std::invalid_argument(
        "pair plant: its RW-3 must store momentum as the design's does (the design's states depend on it)");
  }
  description_.kind = "pair";
  description_.force_model = near_field_coils ? model::ForceModel::kNearField : model::ForceModel::kFarField;
  description_.coils = near_field_coils;
  description_.limits = std::move(limits);
  craft_names_ = {"A", "B"};
  for (int i = 0; i < model::kNumInputs; ++i) {
    InputChannel c;
    c.name = model::input_name(i);
    c.kind = i < 6 ? ActuatorKind::kDipole : ActuatorKind::kMotorTorque;
    c.craft = (i % 6) / 3;
    c.axis = i % 3;
    c.limit = loop_.input_limits()[static_cast<std::size_t>(i)];
    inputs_.push_back(c);
  }
  const bool stores = model.parameters().wheel_stores_momentum;
  for (int craft = 0; craft < 2; ++craft) {
    WheelChannel w;
    w.name = craft_names_[static_cast<std::size_t>(craft)];
    w.label = "RW-3 " + w.name;
    w.craft = craft;
    w.axis = 2;
    if (stores) w.speed_limit_rad_s = description_.limits.wheel_speed(craft, 2);
    wheels_.push_back(w);
  }
  for (int i = 0; i < linear::kPaperStates; ++i) {
    deviation_names_.push_back(linear::paper_state_name(i));
    deviation_units_.emplace_back(initial_deviation_unit(i));
  }
  for (int i = 0; i < kInitialDeviations; ++i) {
    const std::string name(initial_deviation_names()[static_cast<std::size_t>(i)]);
    start_names_.push_back(name);
    start_axes_.push_back({name, std::string(initial_deviation_unit(i)), {}});
  }
  start_axes_.push_back({kExpansionAxis, "%", {static_cast<int>(model::kR)}});
  const model::SteadySpin& trim = loop_.trim();
  deviation_scale_ = linear::physical_scales(trim).state;
  start_scale_ = initial_deviation_scales(trim);
  gain_ = gain;
  linear_closed_loop_ = linearization_.A - linearization_.B * gain;
  nominal_input_ = trim.input();
}

std::string PairPlant::start_axis_summary() const { return initial_deviation_name_list() + ", " + kExpansionAxis; }

Eigen::VectorXd PairPlant::start(const NamedValues& values) const {
  Eigen::VectorXd start = Eigen::VectorXd::Zero(kInitialDeviations);
  const std::vector<int> axes = start_axis_indices(*this, values);
  for (std::size_t k = 0; k < axes.size(); ++k) {
    // The 20 initial deviations are axes 0-19, in their own order; the expansion is the last.
    if (axes[k] < kInitialDeviations) {
      start(axes[k]) += values[k].second;
    } else {
      start += expansion(values[k].second);
    }
  }
  return start;
}

Eigen::VectorXd PairPlant::expansion(double percent) const {
  Eigen::VectorXd start = Eigen::VectorXd::Zero(kInitialDeviations);
  start(model::kR) = percent / 100.0 * trim().radius_m;
  return start;
}

Eigen::VectorXd PairPlant::perturbation(const Perturbation& perturbation) const {
  validate(perturbation);
  Eigen::VectorXd d = Eigen::VectorXd::Zero(kInitialDeviations);
  if (perturbation.size == 0.0) return d;
  const Eigen::VectorXd u = seeded_unit_draws(perturbation.seed, kInitialDeviations);
  for (int i = 0; i < kInitialDeviations; ++i) d(i) = perturbation.size * start_scale_(i) * u(i);
  return d;
}

Eigen::VectorXd PairPlant::initial_state(const Eigen::VectorXd& start) const {
  const InitialDeviation d = as_deviation(start);
  for (const int i : {kWheelRateA, kWheelRateB}) {
    if (!(std::abs(d.values(i)) < kMaxWheelRateDeviation_rad_s)) {
      throw std::invalid_argument(fmt::format(
          "the start's {} = {:g} rad/s is at or beyond its bound ±{:g} rad/s (faster than any reaction wheel)",
          initial_deviation_names()[static_cast<std::size_t>(i)], d.values(i), kMaxWheelRateDeviation_rad_s));
    }
  }
  return sim::initial_state(trim(), d);
}

Eigen::VectorXd PairPlant::start_deviation(const Eigen::VectorXd& start) const {
  return as_deviation(start).paper_states();
}

Eigen::VectorXd PairPlant::state_scales() const { return pair_state_scales(trim()); }

OdeSystem PairPlant::system() const { return pair_closed_loop_system(loop_); }

void PairPlant::deviation(double time_s, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> z) const {
  z = loop_.deviation<double>(time_s, fixed_state(x));
}

void PairPlant::demand_of_deviation(Eigen::Ref<const Eigen::VectorXd> z, Eigen::Ref<Eigen::VectorXd> u) const {
  // PairClosedLoop's own expression on fixed sizes: the same operations, so the same bits as the integrated loop.
  const Eigen::Matrix<double, linear::kPaperStates, 1> dx = z;
  const model::InputVector<double> demand = loop_.trim().input() - loop_.gain() * dx;
  u = demand;
}

void PairPlant::wheel_momenta(Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> h) const {
  h = loop_.model().wheel_momenta_Nms(fixed_state(x));
}

void PairPlant::wheel_speeds(Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> speeds) const {
  speeds(0) = x(model::kNumCoordinates + model::kDelta3);
  speeds(1) = x(model::kNumCoordinates + model::kEpsilon3);
}

double PairPlant::scaled_deviation(Eigen::Ref<const Eigen::VectorXd> z) const {
  double largest = 0.0;
  for (int i = 0; i < linear::kPaperStates; ++i) largest = std::max(largest, std::abs(z(i)) / deviation_scale_(i));
  return largest;
}

namespace {

BoundKind pair_bound_kind(int i) {
  if (i == model::kR) return BoundKind::kSeparation;
  return i < linear::kPaperDofs ? BoundKind::kAttitude : BoundKind::kRate;
}

}  // namespace

std::vector<DivergenceBound> PairPlant::divergence_bounds(const DivergenceBounds& settings) const {
  const double r0 = trim().radius_m;
  const auto limit =
      initial_deviation_bounds(settings.separation_fraction, settings.angle_rad, settings.rate_per_s, r0);
  std::vector<DivergenceBound> bounds = deviation_limits({});
  for (int i = 0; i < linear::kPaperStates; ++i) bounds[static_cast<std::size_t>(i)].limit = limit(i);
  // r itself (Δr + r0, half the distance between the craft): a collision below (1 − separation_fraction) r0, an
  // escape beyond (1 + escape_fraction) r0.
  DivergenceBound& r = bounds[model::kR];
  r.offset = {r0};
  r.lower = (1.0 - settings.separation_fraction) * r0;
  r.limit = (1.0 + settings.escape_fraction) * r0;
  return bounds;
}

std::vector<DivergenceBound> PairPlant::deviation_limits(const DeviationLimits& settings) const {
  const auto limit =
      initial_deviation_bounds(settings.separation_fraction, settings.angle_rad, settings.rate_per_s, trim().radius_m);
  std::vector<DivergenceBound> bounds;
  for (int i = 0; i < linear::kPaperStates; ++i) {
    DivergenceBound b;
    b.name = deviation_names_[static_cast<std::size_t>(i)];
    b.kind = pair_bound_kind(i);
    b.entries = {i};
    b.limit = limit(i);
    b.unit = deviation_units_[static_cast<std::size_t>(i)];
    bounds.push_back(b);
  }
  return bounds;
}

Eigen::Vector3d PairPlant::angular_momentum(Eigen::Ref<const Eigen::VectorXd> x) const {
  return loop_.model().total_angular_momentum<double>(fixed_state(x));
}

Eigen::Vector3d PairPlant::external_torque(Eigen::Ref<const Eigen::VectorXd> x,
                                           Eigen::Ref<const Eigen::VectorXd> u) const {
  return loop_.model().external_torque_Nm(fixed_state(x), model::InputVector<double>(u));
}

double PairPlant::angular_momentum_scale() const {
  const double r0 = trim().radius_m;
  return 2.0 * loop_.model().parameters().craft_a.total_mass_kg() * r0 * r0 * std::abs(trim().spin_rate_rad_s);
}

EquilibriumStability PairPlant::final_equilibrium(double time_s, Eigen::Ref<const Eigen::VectorXd> x) const {
  if (loop_.plant_differs_from_design()) return end_state_stability(loop_, time_s, fixed_state(x));
  // Every steady spin with other wheel momenta is an equilibrium at every time.
  return equilibrium_stability(loop_, loop_.model().wheel_momenta_Nms(fixed_state(x)));
}

std::optional<EquilibriumPrediction> PairPlant::predicted_equilibrium(const Eigen::VectorXd& start) const {
  // The prediction moves the design's steady spin to the wheel momenta conservation allows; a plant that differs from
  // its design ends at an offset equilibrium that prediction does not know.
  if (loop_.plant_differs_from_design()) return std::nullopt;
  const WheelMomentumPrediction h = predict_final_wheel_momenta(loop_, linearization_, as_deviation(start));
  EquilibriumPrediction p;
  p.wheel_momenta_Nms = h.each_Nms;
  p.total_Nms = h.total_Nms;
  p.linear_wheel_momenta_Nms = h.linear_Nms;
  p.equilibrium = equilibrium_stability(loop_, h.each_Nms);
  return p;
}

}  // namespace emff::sim
