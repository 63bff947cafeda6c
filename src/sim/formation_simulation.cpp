#include "emff/sim/formation_simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "emff/physics/dipole.hpp"
#include "emff/sim/output_grid.hpp"

namespace emff::sim {
namespace {

using Clock = std::chrono::steady_clock;
using model::kCraftInputs;
using model::kCraftStates;

using StateLayout = model::CraftStateLayout;
using model::CraftInputLayout;
constexpr int kPosition = StateLayout::kPosition, kVelocity = StateLayout::kVelocity,
              kQuaternion = StateLayout::kQuaternion, kBodyRate = StateLayout::kBodyRate,
              kWheelRate = StateLayout::kWheelRate;

Eigen::Vector3d segment3(const Eigen::VectorXd& x, int craft, int offset) {
  return x.segment<3>(StateLayout::start(craft) + offset);
}

Eigen::Matrix3d body_to_inertial(const Eigen::VectorXd& x, int craft) {
  return model::dcm_from_quaternion<double>(Eigen::Vector4d(x.segment<4>(StateLayout::start(craft) + kQuaternion)));
}

/// Body-frame gyrostat momentum J ω + I_w (ω + Ω); its norm is frame-independent.
Eigen::Vector3d spin_momentum(const model::FreeCraftParameters& p, const Eigen::VectorXd& x, int craft) {
  const Eigen::Vector3d w = segment3(x, craft, kBodyRate), wheel = segment3(x, craft, kWheelRate);
  Eigen::Vector3d h;
  for (int k = 0; k < 3; ++k) h(k) = p.inertia_kg_m2[k] * w(k) + p.wheel_axial_inertia_kg_m2[k] * (w(k) + wheel(k));
  return h;
}

/// The scales of the drift summary: for each conserved quantity, the sum of the magnitudes of the terms it adds up,
/// so that a total that happens to cancel to zero is not mistaken for a small quantity.
struct TermMagnitudes {
  double linear_momentum = 0, angular_momentum = 0, energy = 0;
};

TermMagnitudes term_magnitudes(const model::NCraftModel& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
  TermMagnitudes t;
  const int n = model.craft_count();
  for (int i = 0; i < n; ++i) {
    const auto& p = model.craft()[static_cast<std::size_t>(i)];
    const Eigen::Vector3d r = segment3(x, i, kPosition), v = segment3(x, i, kVelocity);
    const Eigen::Vector3d w = segment3(x, i, kBodyRate), wheel = segment3(x, i, kWheelRate);
    t.linear_momentum += p.mass_kg * v.norm();
    t.angular_momentum += p.mass_kg * r.cross(v).norm() + spin_momentum(p, x, i).norm();
    t.energy += 0.5 * p.mass_kg * v.squaredNorm();
    for (int k = 0; k < 3; ++k) {
      t.energy += 0.5 * p.inertia_kg_m2[k] * w(k) * w(k) +
                  0.5 * p.wheel_axial_inertia_kg_m2[k] * (w(k) + wheel(k)) * (w(k) + wheel(k));
    }
    const Eigen::Vector3d mu_i =
        body_to_inertial(x, i) * Eigen::Vector3d(u.segment<3>(CraftInputLayout::start(i) + CraftInputLayout::kDipole));
    for (int j = i + 1; j < n; ++j) {
      const Eigen::Vector3d mu_j =
          body_to_inertial(x, j) *
          Eigen::Vector3d(u.segment<3>(CraftInputLayout::start(j) + CraftInputLayout::kDipole));
      t.energy += std::abs(physics::interaction_energy(mu_i, mu_j, Eigen::Vector3d(r - segment3(x, j, kPosition))));
    }
  }
  return t;
}

ExpectedConservation expected_conservation(const model::NCraftModel& model, const Eigen::VectorXd& u) {
  ExpectedConservation e;
  for (int i = 0; i < model.craft_count(); ++i) {
    const auto& p = model.craft()[static_cast<std::size_t>(i)];
    for (int k = 0; k < 3; ++k) {
      if (u(CraftInputLayout::start(i) + CraftInputLayout::kMotorTorque + k) == 0.0) continue;
      e.energy = false;  // a motor does work on its wheel (or, as a torque source, on the body)
      if (!p.wheel_stores_momentum(k)) e.angular_momentum = false;  // nothing in the model takes the reaction
    }
  }
  return e;
}

ConservationDrift drift(const std::vector<double>& changes, const std::vector<double>& scales) {
  ConservationDrift d;
  for (double c : changes) d.max_change = std::max(d.max_change, c);
  for (double s : scales) d.scale = std::max(d.scale, s);
  d.relative = d.scale > 0 ? d.max_change / d.scale : std::numeric_limits<double>::quiet_NaN();
  return d;
}

Eigen::VectorXd per_state_tolerances(int craft_count, const ResolvedAbsoluteTolerances& a) {
  Eigen::VectorXd atol(kCraftStates * craft_count);
  for (int i = 0; i < craft_count; ++i) {
    const int o = StateLayout::start(i);
    atol.segment<3>(o + kPosition).setConstant(a.position_m);
    atol.segment<3>(o + kVelocity).setConstant(a.velocity_m_s);
    atol.segment<4>(o + kQuaternion).setConstant(a.quaternion);
    atol.segment<3>(o + kBodyRate).setConstant(a.body_rate_rad_s);
    atol.segment<3>(o + kWheelRate).setConstant(a.wheel_rate_rad_s);
  }
  return atol;
}

void validate(const model::NCraftModel& model, const Eigen::VectorXd& x0, const Eigen::VectorXd& u,
              const FormationSimulationOptions& o) {
  if (x0.size() != model.state_size() || u.size() != model.input_size()) {
    throw std::invalid_argument(fmt::format("simulate_formation: state size {} and input size {} (expected {} and {})",
                                            x0.size(), u.size(), model.state_size(), model.input_size()));
  }
  if (!x0.allFinite() || !u.allFinite()) throw std::invalid_argument("simulate_formation: non-finite state or input");
  if (!(std::isfinite(o.horizon_s) && o.horizon_s > 0) ||
      !(std::isfinite(o.output_interval_s) && o.output_interval_s > 0)) {
    throw std::invalid_argument("simulate_formation: horizon_s and output_interval_s must be finite and > 0");
  }
  if (!(o.integrator.relative_tolerance > 0 && o.integrator.relative_tolerance < 1)) {
    throw std::invalid_argument("simulate_formation: relative_tolerance must lie in (0, 1)");
  }
  if (o.integrator.max_steps < 1) throw std::invalid_argument("simulate_formation: max_steps must be >= 1");
  if (!(std::isfinite(o.close_approach_m) && o.close_approach_m >= 0)) {
    throw std::invalid_argument("simulate_formation: close_approach_m must be finite and >= 0");
  }
  for (int i = 0; i < model.craft_count(); ++i) {
    for (int j = i + 1; j < model.craft_count(); ++j) {
      const double d = (segment3(x0, i, kPosition) - segment3(x0, j, kPosition)).norm();
      if (!(d > o.close_approach_m)) {
        throw std::invalid_argument(fmt::format(
            "simulate_formation: craft {} and {} start {:g} m apart, not farther than close_approach_m = {:g} m", i + 1,
            j + 1, d, o.close_approach_m));
      }
    }
  }
}

}  // namespace

IntegratorOptions formation_integrator_defaults() {
  IntegratorOptions o;
  o.method = Method::kBdf;
  o.nonlinear_solver = NonlinearSolver::kDefault;  // Newton for BDF, fixed-point iteration for Adams
  o.jacobian = JacobianSource::kExact;  // NCraftModel::state_jacobian (AutoDiff); ignored by Adams' fixed point
  o.relative_tolerance = 1e-10;
  o.max_steps = 500'000;
  return o;
}

ResolvedAbsoluteTolerances formation_absolute_tolerances(const model::NCraftModel& model, const Eigen::VectorXd& x0,
                                                         const FormationSimulationOptions& options) {
  const int n = model.craft_count();
  double separation = 0, speed = 0, body_rate = 0, wheel_rate = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      separation = std::max(separation, (segment3(x0, i, kPosition) - segment3(x0, j, kPosition)).norm());
    }
    speed = std::max(speed, segment3(x0, i, kVelocity).norm());
    body_rate = std::max(body_rate, segment3(x0, i, kBodyRate).norm());
    wheel_rate = std::max(wheel_rate, segment3(x0, i, kWheelRate).norm());
  }
  const double rtol = options.integrator.relative_tolerance, horizon = options.horizon_s;
  const FormationAbsoluteTolerances& given = options.absolute_tolerances;
  const double body_rate_scale = std::max(body_rate, 2.0 * std::numbers::pi / horizon);
  ResolvedAbsoluteTolerances a;
  a.position_m = given.position_m.value_or(rtol * separation);
  a.velocity_m_s = given.velocity_m_s.value_or(rtol * std::max(speed, separation / horizon));
  a.quaternion = given.quaternion.value_or(rtol);
  a.body_rate_rad_s = given.body_rate_rad_s.value_or(rtol * body_rate_scale);
  a.wheel_rate_rad_s = given.wheel_rate_rad_s.value_or(rtol * std::max(wheel_rate, body_rate_scale));
  return a;
}

std::vector<double> formation_output_times(double horizon_s, double output_interval_s) {
  if (!(std::isfinite(horizon_s) && horizon_s > 0 && std::isfinite(output_interval_s) && output_interval_s > 0)) {
    throw std::invalid_argument("formation_output_times: horizon_s and output_interval_s must be finite and > 0");
  }
  require_output_count(std::ceil(horizon_s / output_interval_s) + 1,
                       fmt::format("horizon_s {:g} s, output_interval_s {:g} s", horizon_s, output_interval_s));
  std::vector<double> times;
  // The tolerance keeps a horizon that is a multiple of the interval from producing a sliver of a last step.
  for (long k = 0;; ++k) {
    const double t = static_cast<double>(k) * output_interval_s;
    if (t >= horizon_s * (1.0 - 1e-12)) break;
    times.push_back(t);
  }
  times.push_back(horizon_s);
  return times;
}

FormationSimulationResult simulate_formation(const model::NCraftModel& model, const Eigen::VectorXd& x0,
                                             const Eigen::VectorXd& u, const FormationSimulationOptions& options) {
  validate(model, x0, u, options);
  FormationSimulationResult result;
  result.options = options;
  result.expected = expected_conservation(model, u);
  result.absolute_tolerances = formation_absolute_tolerances(model, x0, options);

  OdeSystem system;
  system.size = model.state_size();
  // Allocation-free evaluations on workspaces sized once here (the integrator calls them from this thread only).
  model::NCraftWorkspace<double> workspace(model);
  model::NCraftJacobianWorkspace jacobian_workspace(model);
  system.rhs = [&model, &u, &workspace](double, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> xdot) {
    model.state_derivative<double>(x, u, xdot, workspace);
  };
  system.jacobian = [&model, &u, &jacobian_workspace](double, Eigen::Ref<const Eigen::VectorXd> x,
                                                      Eigen::Ref<Eigen::MatrixXd> jacobian) {
    model.state_jacobian(x, u, jacobian, jacobian_workspace);
  };
  // One root function per pair: |r_i − r_j|² − d², positive while they are farther apart than d.
  std::vector<std::pair<int, int>> pairs;
  if (options.close_approach_m > 0) {
    for (int i = 0; i < model.craft_count(); ++i) {
      for (int j = i + 1; j < model.craft_count(); ++j) pairs.emplace_back(i, j);
    }
  }
  system.root_count = static_cast<int>(pairs.size());
  if (!pairs.empty()) {
    const double d2 = options.close_approach_m * options.close_approach_m;
    system.roots = [&pairs, d2](double, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> g) {
      for (std::size_t k = 0; k < pairs.size(); ++k) {
        const auto [i, j] = pairs[k];
        g(static_cast<Eigen::Index>(k)) =
            (x.segment<3>(StateLayout::start(i) + kPosition) - x.segment<3>(StateLayout::start(j) + kPosition))
                .squaredNorm() -
            d2;
      }
    };
  }
  IntegratorOptions integrator = options.integrator;
  integrator.absolute_tolerance = per_state_tolerances(model.craft_count(), result.absolute_tolerances);
  integrator.root_action = RootAction::kStop;

  const auto start = Clock::now();
  const IntegrationResult run =
      integrate(system, x0, formation_output_times(options.horizon_s, options.output_interval_s), integrator);
  result.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  result.statistics = run.statistics;
  result.times_s = run.times;
  result.states = run.states;
  result.final_time_s = run.final_time;
  if (run.status == IntegrationStatus::kRootFound && !run.root_events.empty()) {
    const RootEvent& event = run.root_events.front();
    CloseApproach c;
    c.time_s = event.time;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      if (event.directions[k] != 0) {
        c.craft_a = pairs[k].first;
        c.craft_b = pairs[k].second;
        break;
      }
    }
    result.close_approach = c;
  }
  result.solver_failed = run.status == IntegrationStatus::kFailed;
  result.solver_flag = run.flag_name;
  // The integrator's advice names its own fields; say instead which scenario key or option sets them.
  if (run.flag_name == "CV_TOO_MUCH_WORK") {
    result.solver_message = fmt::format(
        "{} More than {} solver steps between two outputs: if the run is merely long, raise [simulation] "
        "max_steps_per_output (or --max-steps).",
        run.diagnosis, options.integrator.max_steps);
  } else if (run.flag_name == "WALL_TIME_LIMIT") {
    result.solver_message = run.diagnosis + " If the run is merely long, raise the wall-time limit (--max-wall-time).";
  } else {
    result.solver_message = run.message;
  }

  const int n = model.craft_count();
  const auto k = static_cast<Eigen::Index>(run.times.size());
  result.linear_momentum_Ns.resize(3, k);
  result.angular_momentum_kg_m2_s.resize(3, k);
  result.energy_J.resize(k);
  result.quaternion_norms.resize(n, k);
  std::vector<double> dP, dH, dE, scale_P, scale_H, scale_E;
  for (Eigen::Index j = 0; j < k; ++j) {
    const Eigen::VectorXd x = run.states.col(j);
    result.linear_momentum_Ns.col(j) = model.linear_momentum<double>(x);
    result.angular_momentum_kg_m2_s.col(j) = model.angular_momentum<double>(x);
    result.energy_J(j) = model.energy<double>(x, u);
    for (int i = 0; i < n; ++i) {
      result.quaternion_norms(i, j) = x.segment<4>(StateLayout::start(i) + kQuaternion).norm();
      result.max_quaternion_norm_error =
          std::max(result.max_quaternion_norm_error, std::abs(result.quaternion_norms(i, j) - 1.0));
    }
    dP.push_back((result.linear_momentum_Ns.col(j) - result.linear_momentum_Ns.col(0)).norm());
    dH.push_back((result.angular_momentum_kg_m2_s.col(j) - result.angular_momentum_kg_m2_s.col(0)).norm());
    dE.push_back(std::abs(result.energy_J(j) - result.energy_J(0)));
    const TermMagnitudes t = term_magnitudes(model, x, u);
    scale_P.push_back(t.linear_momentum);
    scale_H.push_back(t.angular_momentum);
    scale_E.push_back(t.energy);
  }
  result.linear_momentum_drift = drift(dP, scale_P);
  result.angular_momentum_drift = drift(dH, scale_H);
  result.energy_drift = drift(dE, scale_E);
  return result;
}

}  // namespace emff::sim
