#include "emff/sim/formation_plant.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "emff/model/autodiff.hpp"
#include "emff/model/craft_kinematics.hpp"
#include "emff/sim/coil_errors.hpp"

namespace emff::sim {
namespace {

using model::AutoDiffDirectional;
using model::CraftInputLayout;
using model::CraftStateLayout;

template <class S>
using Vector = Eigen::Matrix<S, Eigen::Dynamic, 1>;

constexpr int kAxesPerCraft = 12;                  // offset, velocity, attitude, rate: three components each
constexpr double kLargestAttitudeStart_rad = 3.0;  // the chart of attitude errors ends at π

struct Quantity {
  const char* stem;
  const char* suffix;
  const char* unit;
};
constexpr Quantity kQuantities[4] = {
    {"offset", "_m", "m"}, {"velocity", "_m_s", "m/s"}, {"attitude", "_rad", "rad"}, {"rate", "_rad_s", "rad/s"}};

/// "sc<k>.<rest>" of the chart with craft k's scenario name.
std::string with_craft_name(const std::string& generic, const std::vector<std::string>& names) {
  const std::size_t dot = generic.find('.');
  const int craft = std::stoi(generic.substr(2, dot - 2)) - 1;
  return names[static_cast<std::size_t>(craft)] + generic.substr(dot);
}

/// Every craft's nominal place (3 × N), in G axes at t = 0 (where G and the inertial frame coincide).
Eigen::Matrix3Xd nominal_places(const model::RotatingFrameChart& chart) {
  const Eigen::VectorXd x = chart.state<double>(Eigen::VectorXd::Zero(chart.size()), 0.0);
  Eigen::Matrix3Xd places(3, chart.model().craft_count());
  for (int i = 0; i < chart.model().craft_count(); ++i) {
    places.col(i) = x.segment<3>(CraftStateLayout::start(i) + CraftStateLayout::kPosition);
  }
  return places;
}

double closest_separation(const Eigen::Matrix3Xd& places) {
  double closest = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < places.cols(); ++i) {
    for (Eigen::Index j = 0; j < i; ++j) closest = std::min(closest, (places.col(i) - places.col(j)).norm());
  }
  return closest;
}

/// The chart deviation that expands the array about its centre of mass by 1 %: every craft's position offset is
/// 1/100 of its nominal place relative to the centre of mass; nothing else moves (its velocity relative to the
/// spinning frame stays 0, so it keeps the nominal spin rate at the larger radius).
Eigen::VectorXd one_percent_expansion(const model::RotatingFrameChart& chart) {
  const model::NCraftModel& model = chart.model();
  const Eigen::VectorXd x = chart.state<double>(Eigen::VectorXd::Zero(chart.size()), 0.0);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double mass = 0.0;
  for (int i = 0; i < model.craft_count(); ++i) {
    const double m = model.craft()[static_cast<std::size_t>(i)].mass_kg;
    centre += m * x.segment<3>(CraftStateLayout::start(i) + CraftStateLayout::kPosition);
    mass += m;
  }
  centre /= mass;
  // At t = 0 the spinning frame G coincides with the inertial one, so the nominal places are G components too.
  Eigen::VectorXd z = Eigen::VectorXd::Zero(chart.size());
  for (int i = 0; i < model.craft_count(); ++i) {
    z.segment<3>(chart.craft_offset(i)) =
        1.0 / 100.0 * (x.segment<3>(CraftStateLayout::start(i) + CraftStateLayout::kPosition) - centre);
  }
  return z;
}

/// Natural size of each of the 16N states, for absolute tolerances.
Eigen::VectorXd natural_state_scales(const model::RotatingFrameChart& chart) {
  const model::NCraftModel& model = chart.model();
  const double spin = std::abs(chart.spin_rate_rad_s()), reach = chart.nominal_reach_m();
  const Eigen::VectorXd nominal = chart.state<double>(Eigen::VectorXd::Zero(chart.size()), 0.0);
  double wheel = spin;
  for (int i = 0; i < model.craft_count(); ++i) {
    wheel = std::max(
        wheel, nominal.segment<3>(CraftStateLayout::start(i) + CraftStateLayout::kWheelRate).cwiseAbs().maxCoeff());
  }
  Eigen::VectorXd s(model.state_size());
  for (int i = 0; i < model.craft_count(); ++i) {
    using L = CraftStateLayout;
    const int o = L::start(i);
    s.segment<3>(o + L::kPosition).setConstant(reach);
    s.segment<3>(o + L::kVelocity).setConstant(reach * spin);
    s.segment<4>(o + L::kQuaternion).setConstant(1.0);
    s.segment<3>(o + L::kBodyRate).setConstant(spin);
    s.segment<3>(o + L::kWheelRate).setConstant(wheel);
  }
  return s;
}

/// Σ m_i |ρ_i × v_i| + Σ |J_i ω_i| + Σ |h_i| on the nominal: the angular momenta that move.
double momentum_scale(const model::RotatingFrameChart& chart) {
  const model::NCraftModel& model = chart.model();
  const Eigen::VectorXd x = chart.state<double>(Eigen::VectorXd::Zero(chart.size()), 0.0);
  double scale = 0.0;
  for (int i = 0; i < model.craft_count(); ++i) {
    const auto& p = model.craft()[static_cast<std::size_t>(i)];
    const auto k = model::craft_kinematics<double>(x, i);
    scale += p.mass_kg * k.position_N_m.cross(k.velocity_N_m_s).norm();
    for (int a = 0; a < 3; ++a) {
      scale += std::abs(p.inertia_kg_m2[static_cast<std::size_t>(a)] * k.body_rate_B_rad_s(a)) +
               std::abs(p.wheel_axial_inertia_kg_m2[static_cast<std::size_t>(a)] *
                        (k.body_rate_B_rad_s(a) + k.wheel_rate_rad_s(a)));
    }
  }
  return scale;
}

template <class S>
void clamp(S& value, const std::optional<double>& limit) {
  if (!limit) return;
  if (value > S(*limit)) value = S(*limit);
  if (value < S(-*limit)) value = S(-*limit);
}

}  // namespace

namespace {

/// The dipoles the coils make of the commanded ones (u in the craft input layout), in place.
template <class S>
void apply_coil_maps(const std::vector<Eigen::Matrix3d>& maps, Eigen::Matrix<S, Eigen::Dynamic, 1>& u) {
  for (std::size_t i = 0; i < maps.size(); ++i) {
    const Eigen::Index at = model::CraftInputLayout::start(static_cast<int>(i)) + model::CraftInputLayout::kDipole;
    const Eigen::Matrix<S, 3, 1> commanded = u.template segment<3>(at);
    u.template segment<3>(at) = maps[i].template cast<S>() * commanded;
  }
}

/// The model the plant integrates: the design's craft or the given ones, far field or these coils' exact fields.
model::NCraftModel plant_model_of(const DesignedFormation& design, const std::optional<model::CoilGeometry>& coils,
                                  const std::optional<std::vector<model::FreeCraftParameters>>& plant_craft,
                                  const ActuatorLimits& limits) {
  model::NCraftModel far = plant_craft ? model::NCraftModel(*plant_craft) : design.model;
  if (limits.any_coil_offsets()) far = far.with_coil_offsets(coil_offsets(limits, far.craft_count()));
  return coils ? far.with_near_field(*coils) : far;
}

}  // namespace

FormationPlant::FormationPlant(std::shared_ptr<const DesignedFormation> design, std::vector<std::string> craft_names,
                               ActuatorLimits limits, const std::optional<model::CoilGeometry>& near_field_coils,
                               const std::optional<std::vector<model::FreeCraftParameters>>& plant_craft)
    : design_(std::move(design)),
      plant_model_(plant_model_of(*design_, near_field_coils, plant_craft, limits)),
      craft_names_(std::move(craft_names)) {
  const model::RotatingFrameChart& chart = design_->chart;
  const model::NCraftModel& model = design_->model;
  const int craft = model.craft_count();
  if (static_cast<int>(craft_names_.size()) != craft) {
    throw std::invalid_argument(
        fmt::format("formation plant: {} craft names for {} craft", craft_names_.size(), craft));
  }
  const bool craft_differ = plant_craft && *plant_craft != model.craft();
  if (craft_differ) {
    if (static_cast<int>(plant_craft->size()) != craft) {
      throw std::invalid_argument(
          fmt::format("formation plant: {} plant craft for a design of {}", plant_craft->size(), craft));
    }
    for (int i = 0; i < craft; ++i) {
      for (int a = 0; a < 3; ++a) {
        if ((*plant_craft)[static_cast<std::size_t>(i)].wheel_stores_momentum(a) !=
            model.craft()[static_cast<std::size_t>(i)].wheel_stores_momentum(a)) {
          throw std::invalid_argument(fmt::format(
              "formation plant: {}'s wheel {} must store momentum where the design's does (the design's chart "
              "depends on it)",
              craft_names_[static_cast<std::size_t>(i)], a + 1));
        }
      }
    }
  }
  if (craft_differ || limits.any_coil_offsets()) {
    // The plant's own far-field dynamics in the design's chart: its craft, its coils' offsets.
    plant_chart_ = std::make_shared<const model::RotatingFrameChart>(
        linear::formation_chart(plant_model_.far_field(), design_->trim));
  }
  description_.kind = "formation";
  description_.force_model = near_field_coils ? model::ForceModel::kNearField : model::ForceModel::kFarField;
  description_.coils = near_field_coils;
  description_.limits = std::move(limits);
  const ActuatorLimits& l = description_.limits;
  coil_errors_ = l.any_coil_errors();
  coil_maps_ = coil_maps(l, craft);
  for (int i = 0; i < craft; ++i) {
    const std::string& name = craft_names_[static_cast<std::size_t>(i)];
    const auto& p = model.craft()[static_cast<std::size_t>(i)];
    for (int a = 0; a < 3; ++a) {
      inputs_.push_back({fmt::format("{}.mu_{}_Am2", name, a + 1), ActuatorKind::kDipole, i, a, l.dipole(i, a)});
    }
    for (int a = 0; a < 3; ++a) {
      inputs_.push_back({fmt::format("{}.motor_{}_Nm", name, a + 1), ActuatorKind::kMotorTorque, i, a, l.torque(i, a)});
    }
    for (int a = 0; a < 3; ++a) {
      if (!p.wheel_stores_momentum(a)) continue;
      wheels_.push_back({fmt::format("{}.wheel_{}", name, a + 1), fmt::format("{} wheel {}", name, a + 1), i, a,
                         l.wheel_speed(i, a)});
    }
  }
  for (int j = 0; j < chart.size(); ++j)
    deviation_names_.push_back(with_craft_name(chart.coordinate_name(j), craft_names_));
  // Units by the coordinate's place within its craft: δρ, δρ̇, θ (the Cayley vector), δω, then wheel rates.
  deviation_units_.resize(static_cast<std::size_t>(chart.size()));
  for (int i = 0; i < craft; ++i) {
    const int end = i + 1 < craft ? chart.craft_offset(i + 1) : chart.size();
    for (int j = chart.craft_offset(i); j < end; ++j) {
      const int local = j - chart.craft_offset(i);
      deviation_units_[static_cast<std::size_t>(j)] = local < 3 ? "m" : local < 6 ? "m/s" : local < 9 ? "" : "rad/s";
    }
  }
  for (const std::string& generic : design_->linearization.reduced_names) {
    reduced_names_.push_back(with_craft_name(generic, craft_names_));
  }
  // Start axes: the expansion first (replacing every craft's offsets), then each craft's.
  start_axes_.push_back({kExpansionAxis, "%", {}});
  for (int i = 0; i < craft; ++i) {
    const std::string& name = craft_names_[static_cast<std::size_t>(i)];
    for (int q = 0; q < 4; ++q) {
      for (int c = 0; c < 3; ++c) {
        const Quantity& quantity = kQuantities[q];
        if (q == 0) start_axes_.front().replaces.push_back(static_cast<int>(start_axes_.size()));
        start_axes_.push_back(
            {fmt::format("{}.{}_{}{}", name, quantity.stem, "xyz"[c], quantity.suffix), quantity.unit, {}});
      }
    }
    for (int a = 0; a < 3; ++a) {
      if (!model.craft()[static_cast<std::size_t>(i)].wheel_stores_momentum(a)) continue;
      start_axes_.push_back({fmt::format("{}.wheel_rate_{}_rad_s", name, a + 1), "rad/s", {}});
    }
  }
  state_scale_ = natural_state_scales(chart);
  expansion_per_percent_ = one_percent_expansion(chart);
  nominal_places_m_ = nominal_places(chart);
  closest_separation_m_ = closest_separation(nominal_places_m_);
  angular_momentum_scale_ = momentum_scale(chart);
  linear_closed_loop_ = design_->linearization.full.A - design_->linearization.full.B * design_->design.chart_gain;
}

std::string FormationPlant::start_axis_summary() const {
  return fmt::format(
      "{}, or <craft>.offset_{{x,y,z}}_m, .velocity_{{x,y,z}}_m_s, .attitude_{{x,y,z}}_rad, .rate_{{x,y,z}}_rad_s or "
      ".wheel_rate_<k>_rad_s (a momentum wheel's) with <craft> one of {} (e.g. {}.offset_x_m)",
      kExpansionAxis, fmt::join(craft_names_, ", "), craft_names_.front());
}

Eigen::VectorXd FormationPlant::start(const NamedValues& values) const {
  const model::RotatingFrameChart& chart = design_->chart;
  const model::NCraftModel& model = design_->model;
  Eigen::VectorXd z = Eigen::VectorXd::Zero(chart.size());
  std::vector<Eigen::Vector3d> rotation(static_cast<std::size_t>(model.craft_count()), Eigen::Vector3d::Zero());
  const std::vector<int> axes = start_axis_indices(*this, values);
  for (std::size_t k = 0; k < axes.size(); ++k) {
    const int axis = axes[k];
    const double value = values[k].second;
    if (axis == 0) {  // the expansion
      z += value * expansion_per_percent_;
      continue;
    }
    // The axis's craft and place: the axes of craft i follow the expansion, twelve and then its wheels'.
    int first = 1;
    for (int i = 0; i < model.craft_count(); ++i) {
      const auto& p = model.craft()[static_cast<std::size_t>(i)];
      int wheels = 0;
      for (int a = 0; a < 3; ++a) wheels += p.wheel_stores_momentum(a) ? 1 : 0;
      const int local = axis - first;
      if (local >= kAxesPerCraft + wheels) {
        first += kAxesPerCraft + wheels;
        continue;
      }
      const int o = chart.craft_offset(i);
      if (local >= kAxesPerCraft) {
        z(o + kAxesPerCraft + (local - kAxesPerCraft)) += value;  // the chart's wheel rates follow δω, in axis order
      } else if (local / 3 == 2) {
        rotation[static_cast<std::size_t>(i)](local % 3) += value;
      } else {
        const int place[4] = {0, 3, 6, 9};  // δρ, δρ̇, θ, δω within the craft's chart coordinates
        z(o + place[local / 3] + local % 3) += value;
      }
      break;
    }
  }
  // The attitude error's rotation vector φ is the chart's 2 tan(|φ|/2) φ/|φ|.
  for (int i = 0; i < model.craft_count(); ++i) {
    const Eigen::Vector3d& phi = rotation[static_cast<std::size_t>(i)];
    const double angle = phi.norm();
    if (!(angle < kLargestAttitudeStart_rad)) {
      throw std::invalid_argument(fmt::format(
          "the start turns {} by {:g} rad; a rotation vector must be shorter than {:g} rad (the chart of attitude "
          "errors ends at π)",
          craft_names_[static_cast<std::size_t>(i)], angle, kLargestAttitudeStart_rad));
    }
    if (angle > 0) z.segment<3>(chart.craft_offset(i) + 6) = 2.0 * std::tan(0.5 * angle) / angle * phi;
  }
  return z;
}

Eigen::VectorXd FormationPlant::expansion(double percent) const { return percent * expansion_per_percent_; }

Eigen::VectorXd FormationPlant::perturbation(const Perturbation& perturbation) const {
  validate(perturbation);
  const linear::FormationLinearization& lin = design_->linearization;
  if (perturbation.size == 0.0) return Eigen::VectorXd::Zero(design_->chart.size());
  // Every reduced coordinate (y, relative to the centre of mass): no mode stays unexcited by a symmetric start.
  const Eigen::VectorXd u = seeded_unit_draws(perturbation.seed, lin.reduced_scale.size());
  Eigen::VectorXd y(lin.reduced_scale.size());
  for (Eigen::Index k = 0; k < y.size(); ++k) y(k) = perturbation.size * lin.reduced_scale(k) * u(k);
  return lin.reconstruction * y;
}

Eigen::VectorXd FormationPlant::initial_state(const Eigen::VectorXd& start) const {
  if (start.size() != design_->chart.size()) {
    throw std::invalid_argument(
        fmt::format("the formation's start has {} chart coordinates, not {}", design_->chart.size(), start.size()));
  }
  return design_->chart.state<double>(start, 0.0);
}

template <class S>
Eigen::Matrix<S, Eigen::Dynamic, 1> FormationPlant::law(const Eigen::Matrix<S, Eigen::Dynamic, 1>& z) const {
  Vector<S> u = design_->trim.input.cast<S>() - design_->design.chart_gain.cast<S>() * z;
  // Saturation (a clamp; its derivative is 0 where it acts, which is what an exact Jacobian of a clamp is).
  for (std::size_t i = 0; i < inputs_.size(); ++i) clamp(u(static_cast<Eigen::Index>(i)), inputs_[i].limit);
  return u;
}

template <class S>
void FormationPlant::closed_loop_derivative(double time_s, const Eigen::Matrix<S, Eigen::Dynamic, 1>& x,
                                            Eigen::Matrix<S, Eigen::Dynamic, 1>& xdot) const {
  const int craft = plant_model_.craft_count();
  std::vector<model::CraftKinematics<S>> kinematics;
  kinematics.reserve(static_cast<std::size_t>(craft));
  for (int i = 0; i < craft; ++i) kinematics.push_back(model::craft_kinematics<S>(x, i));
  const Vector<S> z = design_->chart.deviation<S>(kinematics, time_s);
  if (!coil_errors_) {
    plant_model_.state_derivative<S>(x, law<S>(z), xdot);
    return;
  }
  Vector<S> u = law<S>(z);
  apply_coil_maps(coil_maps_, u);
  plant_model_.state_derivative<S>(x, u, xdot);
}

OdeSystem FormationPlant::system() const {
  const int n = state_size();
  OdeSystem system;
  system.size = n;
  system.rhs = [this](double t, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> xdot) {
    try {
      Eigen::VectorXd out;
      closed_loop_derivative<double>(t, Eigen::VectorXd(x), out);
      xdot = out;
    } catch (const std::domain_error&) {  // an attitude error of π: outside the chart; CVODE retries a smaller step
      xdot.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  };
  system.jacobian = [this, n](double t, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> jacobian) {
    try {
      Vector<AutoDiffDirectional> x_ad(n), out;
      for (int i = 0; i < n; ++i) x_ad(i) = AutoDiffDirectional(x(i), Eigen::Matrix<double, 1, 1>(0.0));
      for (int k = 0; k < n; ++k) {
        x_ad(k).derivatives()(0) = 1.0;
        closed_loop_derivative<AutoDiffDirectional>(t, x_ad, out);
        for (int i = 0; i < n; ++i) jacobian(i, k) = out(i).derivatives()(0);
        x_ad(k).derivatives()(0) = 0.0;
      }
    } catch (const std::domain_error&) {
      jacobian.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  };
  return system;
}

void FormationPlant::deviation(double time_s, Eigen::Ref<const Eigen::VectorXd> x,
                               Eigen::Ref<Eigen::VectorXd> z) const {
  try {
    z = design_->chart.deviation(Eigen::VectorXd(x), time_s);
  } catch (const std::domain_error&) {  // beyond the chart (an attitude error of π)
    z.setConstant(std::numeric_limits<double>::quiet_NaN());
  }
}

void FormationPlant::wheel_momenta(Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> h) const {
  for (std::size_t k = 0; k < wheels_.size(); ++k) {
    const WheelChannel& w = wheels_[k];
    const int o = CraftStateLayout::start(w.craft);
    const double inertia = plant_model_.craft()[static_cast<std::size_t>(w.craft)]
                               .wheel_axial_inertia_kg_m2[static_cast<std::size_t>(w.axis)];
    h(static_cast<Eigen::Index>(k)) =
        inertia * (x(o + CraftStateLayout::kBodyRate + w.axis) + x(o + CraftStateLayout::kWheelRate + w.axis));
  }
}

void FormationPlant::wheel_speeds(Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> speeds) const {
  for (std::size_t k = 0; k < wheels_.size(); ++k) {
    const WheelChannel& w = wheels_[k];
    speeds(static_cast<Eigen::Index>(k)) = x(CraftStateLayout::start(w.craft) + CraftStateLayout::kWheelRate + w.axis);
  }
}

double FormationPlant::scaled_deviation(Eigen::Ref<const Eigen::VectorXd> z) const {
  if (!z.allFinite()) return std::numeric_limits<double>::quiet_NaN();
  const linear::FormationLinearization& lin = design_->linearization;
  return (lin.readout * z).cwiseQuotient(lin.reduced_scale).cwiseAbs().maxCoeff();
}

std::vector<DivergenceBound> FormationPlant::divergence_bounds(const DivergenceBounds& settings) const {
  DeviationLimits as_limits;
  as_limits.angle_rad = settings.angle_rad;
  as_limits.rate_per_s = settings.rate_per_s;
  std::vector<DivergenceBound> bounds;
  // Every two craft: their distance (the nominal one plus the position offsets, which rotate with G) must stay above
  // (1 − separation_fraction) and below (1 + escape_fraction) of the nominal.
  for (int i = 0; i < design_->model.craft_count(); ++i) {
    for (int j = i + 1; j < design_->model.craft_count(); ++j) {
      const int oi = design_->chart.craft_offset(i), oj = design_->chart.craft_offset(j);
      const Eigen::Vector3d nominal = nominal_places_m_.col(i) - nominal_places_m_.col(j);
      DivergenceBound b;
      // (Strings built and moved in whole: GCC 12 warns falsely of overlapping copies, -Wrestrict, when a literal is
      // assigned or appended here and the function is inlined.)
      b.name =
          fmt::format("{}-{}", craft_names_[static_cast<std::size_t>(i)], craft_names_[static_cast<std::size_t>(j)]);
      b.kind = BoundKind::kSeparation;
      b.entries = {oi, oi + 1, oi + 2};
      b.subtracted = {oj, oj + 1, oj + 2};
      b.offset = {nominal(0), nominal(1), nominal(2)};
      b.lower = (1.0 - settings.separation_fraction) * nominal.norm();
      b.limit = (1.0 + settings.escape_fraction) * nominal.norm();
      b.unit = std::string("m");
      bounds.push_back(b);
    }
  }
  for (DivergenceBound& b : deviation_limits(as_limits)) {
    if (b.kind != BoundKind::kSeparation) bounds.push_back(std::move(b));
  }
  return bounds;
}

std::vector<DivergenceBound> FormationPlant::deviation_limits(const DeviationLimits& settings) const {
  const double d = closest_separation_m_;
  std::vector<DivergenceBound> bounds;
  auto add = [&bounds](std::string name, BoundKind kind, int first, double limit, std::string unit) {
    DivergenceBound b;
    b.name = std::move(name);
    b.kind = kind;
    b.entries = {first, first + 1, first + 2};
    b.limit = limit;
    b.unit = std::move(unit);
    bounds.push_back(std::move(b));
  };
  for (int i = 0; i < design_->model.craft_count(); ++i) {
    const std::string& name = craft_names_[static_cast<std::size_t>(i)];
    const int o = design_->chart.craft_offset(i);
    add(name + ".position", BoundKind::kSeparation, o, settings.separation_fraction * 0.5 * d, "m");
    // The chart's θ is 2 tan(angle/2) along the rotation axis.
    add(name + ".attitude", BoundKind::kAttitude, o + 6, 2.0 * std::tan(0.5 * settings.angle_rad), "");
    add(name + ".body_rate", BoundKind::kRate, o + 9, settings.rate_per_s, "rad/s");
    add(name + ".velocity", BoundKind::kRate, o + 3, settings.rate_per_s * d, "m/s");
  }
  return bounds;
}

void FormationPlant::bound_view(Eigen::Ref<const Eigen::VectorXd> z, Eigen::Ref<Eigen::VectorXd> view) const {
  const linear::FormationLinearization& lin = design_->linearization;
  view = z - lin.centre_of_mass_basis * (lin.centre_of_mass_readout * z);
}

Eigen::Vector3d FormationPlant::angular_momentum(Eigen::Ref<const Eigen::VectorXd> x) const {
  return plant_model_.angular_momentum<double>(Eigen::VectorXd(x));
}

Eigen::Vector3d FormationPlant::external_torque(Eigen::Ref<const Eigen::VectorXd> x,
                                                Eigen::Ref<const Eigen::VectorXd> u) const {
  // The motor torques of the torque-source wheels (axial inertia 0) act on their bodies, and their reaction on
  // nothing the model has (docs/n-craft-model.md §1): −Σ C_NB T_m over those wheels.
  Eigen::Vector3d external = Eigen::Vector3d::Zero();
  for (int i = 0; i < plant_model_.craft_count(); ++i) {
    const auto& p = plant_model_.craft()[static_cast<std::size_t>(i)];
    bool any = false;
    for (int k = 0; k < 3; ++k) any = any || !p.wheel_stores_momentum(k);
    if (!any) continue;
    const Eigen::Matrix3d C_NB = model::dcm_from_quaternion<double>(
        Eigen::Vector4d(x.segment<4>(CraftStateLayout::start(i) + CraftStateLayout::kQuaternion)));
    for (int k = 0; k < 3; ++k) {
      if (p.wheel_stores_momentum(k)) continue;
      external -= C_NB.col(k) * u(CraftInputLayout::start(i) + CraftInputLayout::kMotorTorque + k);
    }
  }
  return external;
}

std::optional<ClosedLoopPlant::LinearMomentum> FormationPlant::linear_momentum(
    Eigen::Ref<const Eigen::VectorXd> x) const {
  LinearMomentum p;
  const Eigen::VectorXd state(x);
  p.momentum_Ns = plant_model_.linear_momentum<double>(state);
  for (int i = 0; i < plant_model_.craft_count(); ++i) {
    p.scale_Ns += plant_model_.craft()[static_cast<std::size_t>(i)].mass_kg *
                  state.segment<3>(CraftStateLayout::start(i) + CraftStateLayout::kVelocity).norm();
  }
  return p;
}

EquilibriumStability FormationPlant::final_equilibrium(double time_s, Eigen::Ref<const Eigen::VectorXd> x) const {
  const model::RotatingFrameChart& chart = design_->chart;
  const linear::FormationLinearization& lin = design_->linearization;
  EquilibriumStability out;
  out.wheel_momenta_Nms.resize(static_cast<Eigen::Index>(wheels_.size()));
  wheel_momenta(x, out.wheel_momenta_Nms);
  Eigen::VectorXd z(chart.size());
  deviation(time_s, x, z);
  // The loop in chart coordinates, ż = g(z, u0 − K z) (the design model's, as the pair's final equilibrium is the far
  // field's), linearized at z by AutoDiff and reduced (W J Y): the equilibrium the run ends on, whose wheel rates
  // may differ from the trim's. A plant whose craft are not the design's is linearized in a chart of its own far-field
  // model: the chart's coordinates do not depend on the craft's parameters, its dynamics g do.
  const model::RotatingFrameChart& dynamics = plant_chart_ ? *plant_chart_ : chart;
  const int n = chart.size();
  Eigen::MatrixXd J(n, n);
  for (int k = 0; k < n; ++k) {
    Vector<AutoDiffDirectional> z_ad(n);
    for (int i = 0; i < n; ++i) z_ad(i) = AutoDiffDirectional(z(i), Eigen::Matrix<double, 1, 1>(i == k ? 1.0 : 0.0));
    Vector<AutoDiffDirectional> u =
        design_->trim.input.cast<AutoDiffDirectional>() - design_->design.chart_gain.cast<AutoDiffDirectional>() * z_ad;
    if (coil_errors_) apply_coil_maps(coil_maps_, u);
    const Vector<AutoDiffDirectional> zdot = dynamics.deviation_derivative<AutoDiffDirectional>(z_ad, u, 0.0);
    for (int i = 0; i < n; ++i) J(i, k) = zdot(i).derivatives()(0);
  }
  const Eigen::MatrixXd reduced = lin.readout * J * lin.reconstruction;
  const linear::ModalAnalysis modes =
      linear::analyze_state_modes(reduced, reduced_names_, lin.reduced_scale, kEquilibriumStabilityTolerance);
  out.closed_loop_eigenvalues.resize(static_cast<Eigen::Index>(modes.modes.size()));
  out.max_real_part = -std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < modes.modes.size(); ++k) {
    const linear::Mode& m = modes.modes[k];
    out.closed_loop_eigenvalues(static_cast<Eigen::Index>(k)) = m.eigenvalue;
    out.max_real_part = std::max(out.max_real_part, m.eigenvalue.real());
    if (m.classification != linear::ModeClass::kStableReal &&
        m.classification != linear::ModeClass::kStableOscillatory) {
      out.unstable_modes.push_back(m);
    }
  }
  out.stable = out.unstable_modes.empty();
  return out;
}

template void FormationPlant::closed_loop_derivative<double>(double, const Eigen::VectorXd&, Eigen::VectorXd&) const;
template void FormationPlant::closed_loop_derivative<AutoDiffDirectional>(double, const Vector<AutoDiffDirectional>&,
                                                                          Vector<AutoDiffDirectional>&) const;

}  // namespace emff::sim
