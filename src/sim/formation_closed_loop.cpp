#include "emff/sim/formation_closed_loop.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

#include "emff/model/autodiff.hpp"
#include "emff/model/craft_kinematics.hpp"
#include "emff/sim/formation_simulation.hpp"

namespace emff::sim {

namespace {

using model::AutoDiffDirectional;
using model::CraftStateLayout;
constexpr int kImpulseStates = 3;   // ∫ of the external torque, appended to the 16N states
constexpr int kBoundsPerCraft = 4;  // position, attitude, body rate, velocity

template <class S>
using Vector = Eigen::Matrix<S, Eigen::Dynamic, 1>;

/// The closed loop's derivative, in any scalar: the model's ẋ under u = u0 − K z(x, t), and the external torque
/// −Σ C_NB T_m of the torque-source wheels.
template <class S>
void closed_loop_derivative(const FormationLoop& loop, double t, const Vector<S>& x, Vector<S>& out) {
  const model::NCraftModel& model = loop.chart.model();
  const int craft = model.craft_count();
  std::vector<model::CraftKinematics<S>> kinematics;
  kinematics.reserve(static_cast<std::size_t>(craft));
  for (int i = 0; i < craft; ++i) kinematics.push_back(model::craft_kinematics<S>(x, i));
  const Vector<S> z = loop.chart.deviation<S>(kinematics, t);
  const Vector<S> u = loop.nominal_input.cast<S>() - loop.design.chart_gain.cast<S>() * z;
  Vector<S> xdot;
  model.state_derivative<S>(x, u, xdot);
  out.resize(model.state_size() + kImpulseStates);
  out.head(model.state_size()) = xdot;
  physics::Vector3<S> external = physics::Vector3<S>::Zero();
  for (int i = 0; i < craft; ++i) {
    for (int k = 0; k < 3; ++k) {
      if (model.craft()[static_cast<std::size_t>(i)].wheel_stores_momentum(k)) continue;
      const S torque = u(model::CraftInputLayout::start(i) + model::CraftInputLayout::kMotorTorque + k);
      external -= kinematics[static_cast<std::size_t>(i)].C_NB.col(k) * torque;
    }
  }
  out.tail(kImpulseStates) = external;
}

/// Natural size of each of the 16N + 3 states, for absolute tolerances.
Eigen::VectorXd state_scales(const FormationLoop& loop, const FormationMomentumBudget& budget) {
  const model::NCraftModel& model = loop.chart.model();
  const double spin = std::abs(loop.chart.spin_rate_rad_s()), reach = loop.chart.nominal_reach_m();
  const Eigen::VectorXd nominal = loop.chart.state<double>(Eigen::VectorXd::Zero(loop.chart.size()), 0.0);
  double wheel = spin;
  for (int i = 0; i < model.craft_count(); ++i) {
    wheel = std::max(
        wheel, nominal.segment<3>(CraftStateLayout::start(i) + CraftStateLayout::kWheelRate).cwiseAbs().maxCoeff());
  }
  Eigen::VectorXd s(model.state_size() + kImpulseStates);
  for (int i = 0; i < model.craft_count(); ++i) {
    using L = CraftStateLayout;
    const int o = L::start(i);
    s.segment<3>(o + L::kPosition).setConstant(reach);
    s.segment<3>(o + L::kVelocity).setConstant(reach * spin);
    s.segment<4>(o + L::kQuaternion).setConstant(1.0);
    s.segment<3>(o + L::kBodyRate).setConstant(spin);
    s.segment<3>(o + L::kWheelRate).setConstant(wheel);
  }
  s.tail(kImpulseStates).setConstant(std::max(budget.scale_Nms, 1e-300));
  return s;
}

/// The closest nominal separation of two craft.
double closest_separation(const model::RotatingFrameChart& chart) {
  const Eigen::VectorXd x = chart.state<double>(Eigen::VectorXd::Zero(chart.size()), 0.0);
  double closest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < chart.model().craft_count(); ++i) {
    for (int j = 0; j < i; ++j) {
      closest = std::min(closest,
                         (x.segment<3>(CraftStateLayout::start(i)) - x.segment<3>(CraftStateLayout::start(j))).norm());
    }
  }
  return closest;
}

struct Bounds {
  double position_m, cayley, rate_rad_s, velocity_m_s;
};

Bounds divergence_bounds(const FormationLoop& loop, const FormationClosedLoopOptions& o) {
  const double d = closest_separation(loop.chart);
  // The chart's θ is 2 tan(angle/2) along the rotation axis.
  return {o.divergence_separation_fraction * 0.5 * d, 2.0 * std::tan(0.5 * o.divergence_angle_rad),
          o.divergence_rate_per_s, o.divergence_rate_per_s * d};
}

/// z with the centre of mass's part removed: z − V L z.
Eigen::VectorXd relative_to_centre_of_mass(const linear::FormationLinearization& lin, const Eigen::VectorXd& z) {
  return z - lin.centre_of_mass_basis * (lin.centre_of_mass_readout * z);
}

/// Margins to each bound (> 0 inside), kBoundsPerCraft per craft.
void bound_margins(const FormationLoop& loop, const Bounds& b, const Eigen::VectorXd& z,
                   Eigen::Ref<Eigen::VectorXd> g) {
  const Eigen::VectorXd relative = relative_to_centre_of_mass(loop.linearization, z);
  for (int i = 0; i < loop.chart.model().craft_count(); ++i) {
    const int o = loop.chart.craft_offset(i);
    g(kBoundsPerCraft * i + 0) = b.position_m * b.position_m - relative.segment<3>(o).squaredNorm();
    g(kBoundsPerCraft * i + 1) = b.cayley * b.cayley - relative.segment<3>(o + 6).squaredNorm();
    g(kBoundsPerCraft * i + 2) = b.rate_rad_s * b.rate_rad_s - relative.segment<3>(o + 9).squaredNorm();
    g(kBoundsPerCraft * i + 3) = b.velocity_m_s * b.velocity_m_s - relative.segment<3>(o + 3).squaredNorm();
  }
}

std::string bound_name(int index) {
  static const char* const kKinds[kBoundsPerCraft] = {"position", "attitude", "body_rate", "velocity"};
  return fmt::format("sc{}.{}", index / kBoundsPerCraft + 1, kKinds[index % kBoundsPerCraft]);
}

/// max_k |y_k| / scale_k of the reduced deviation y = W z.
double scaled_reduced_deviation(const linear::FormationLinearization& lin, const Eigen::VectorXd& z) {
  return (lin.readout * z).cwiseQuotient(lin.reduced_scale).cwiseAbs().maxCoeff();
}

/// The closed loop in chart coordinates, ż = g(z, u0 − K z), linearized at z by AutoDiff and reduced (W J Y).
Eigen::MatrixXd reduced_loop_jacobian_at(const FormationLoop& loop, const Eigen::VectorXd& z) {
  const int n = loop.chart.size();
  Eigen::MatrixXd J(n, n);
  for (int k = 0; k < n; ++k) {
    Vector<AutoDiffDirectional> z_ad(n);
    for (int i = 0; i < n; ++i) z_ad(i) = AutoDiffDirectional(z(i), Eigen::Matrix<double, 1, 1>(i == k ? 1.0 : 0.0));
    const Vector<AutoDiffDirectional> u =
        loop.nominal_input.cast<AutoDiffDirectional>() - loop.design.chart_gain.cast<AutoDiffDirectional>() * z_ad;
    const Vector<AutoDiffDirectional> zdot = loop.chart.deviation_derivative<AutoDiffDirectional>(z_ad, u, 0.0);
    for (int i = 0; i < n; ++i) J(i, k) = zdot(i).derivatives()(0);
  }
  return loop.linearization.readout * J * loop.linearization.reconstruction;
}

FormationMomentumBudget momentum_scales(const FormationLoop& loop) {
  FormationMomentumBudget b;
  const model::NCraftModel& model = loop.chart.model();
  const Eigen::VectorXd x = loop.chart.state<double>(Eigen::VectorXd::Zero(loop.chart.size()), 0.0);
  for (int i = 0; i < model.craft_count(); ++i) {
    const auto& p = model.craft()[static_cast<std::size_t>(i)];
    const auto k = model::craft_kinematics<double>(x, i);
    b.scale_Nms += p.mass_kg * k.position_N_m.cross(k.velocity_N_m_s).norm();
    for (int a = 0; a < 3; ++a) {
      b.scale_Nms += std::abs(p.inertia_kg_m2[static_cast<std::size_t>(a)] * k.body_rate_B_rad_s(a)) +
                     std::abs(p.wheel_axial_inertia_kg_m2[static_cast<std::size_t>(a)] *
                              (k.body_rate_B_rad_s(a) + k.wheel_rate_rad_s(a)));
    }
  }
  return b;
}

void check_options(const FormationLoop& loop, const FormationClosedLoopOptions& o) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("formation closed loop: " + what); };
  if (o.initial_deviation.size() != 0 && o.initial_deviation.size() != loop.chart.size()) {
    bad(fmt::format("the initial deviation has {} entries, the chart {}", o.initial_deviation.size(),
                    loop.chart.size()));
  }
  if (!o.initial_deviation.allFinite()) bad("the initial deviation is not finite");
  if (!(o.perturbation_size >= 0 && o.perturbation_size <= 1e-2)) bad("perturbation_size must be in [0, 1e-2]");
  if (!(o.horizon_s > 0 && std::isfinite(o.horizon_s))) bad("horizon_s must be finite and > 0");
  if (!(o.output_interval_s > 0 && o.output_interval_s <= o.horizon_s))
    bad("output_interval_s must be in (0, horizon_s]");
  if (!(o.divergence_separation_fraction > 0 && o.divergence_separation_fraction <= 1)) {
    bad("divergence_separation_fraction must be in (0, 1]");
  }
  if (!(o.divergence_angle_rad > 0 && o.divergence_angle_rad < 3.0)) bad("divergence_angle_rad must be in (0, 3)");
  if (!(o.divergence_rate_per_s > 0 && std::isfinite(o.divergence_rate_per_s)))
    bad("divergence_rate_per_s must be > 0");
  if (!(o.convergence_fraction > 0 && o.convergence_fraction < 1)) bad("convergence_fraction must be in (0, 1)");
}

}  // namespace

FormationBoundReach formation_bound_reach(const FormationLoop& loop, const FormationClosedLoopOptions& options,
                                          const Eigen::VectorXd& z) {
  check_options(loop, options);
  if (z.size() != loop.chart.size() || !z.allFinite()) {
    throw std::invalid_argument(
        fmt::format("formation bound reach: need {} finite chart coordinates, got {}", loop.chart.size(), z.size()));
  }
  const Bounds b = divergence_bounds(loop, options);
  const Eigen::VectorXd relative = relative_to_centre_of_mass(loop.linearization, z);
  FormationBoundReach reach{std::numeric_limits<double>::infinity(), {}};
  for (int i = 0; i < loop.chart.model().craft_count(); ++i) {
    const int o = loop.chart.craft_offset(i);
    // The same four norms bound_margins tests, each linear in s.
    const double sizes[kBoundsPerCraft] = {relative.segment<3>(o).norm(), relative.segment<3>(o + 6).norm(),
                                           relative.segment<3>(o + 9).norm(), relative.segment<3>(o + 3).norm()};
    const double limits[kBoundsPerCraft] = {b.position_m, b.cayley, b.rate_rad_s, b.velocity_m_s};
    for (int k = 0; k < kBoundsPerCraft; ++k) {
      if (sizes[k] > 0 && limits[k] / sizes[k] < reach.factor) {
        reach = {limits[k] / sizes[k], bound_name(kBoundsPerCraft * i + k)};
      }
    }
  }
  return reach;
}

Eigen::VectorXd formation_expansion(const model::RotatingFrameChart& chart, double percent) {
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
        percent / 100.0 * (x.segment<3>(CraftStateLayout::start(i) + CraftStateLayout::kPosition) - centre);
  }
  return z;
}

OdeSystem formation_closed_loop_system(const FormationLoop& loop) {
  const int n = loop.chart.model().state_size() + kImpulseStates;
  OdeSystem system;
  system.size = n;
  system.rhs = [&loop, n](double t, Eigen::Ref<const Eigen::VectorXd> x_aug, Eigen::Ref<Eigen::VectorXd> xdot) {
    try {
      const Eigen::VectorXd x = x_aug.head(n - kImpulseStates);
      Eigen::VectorXd out;
      closed_loop_derivative<double>(loop, t, x, out);
      xdot = out;
    } catch (const std::domain_error&) {  // an attitude error of π: outside the chart; CVODE retries a smaller step
      xdot.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  };
  system.jacobian = [&loop, n](double t, Eigen::Ref<const Eigen::VectorXd> x_aug,
                               Eigen::Ref<Eigen::MatrixXd> jacobian) {
    const int states = n - kImpulseStates;
    try {
      for (int k = 0; k < states; ++k) {
        Vector<AutoDiffDirectional> x(states);
        for (int i = 0; i < states; ++i) {
          x(i) = AutoDiffDirectional(x_aug(i), Eigen::Matrix<double, 1, 1>(i == k ? 1.0 : 0.0));
        }
        Vector<AutoDiffDirectional> out;
        closed_loop_derivative<AutoDiffDirectional>(loop, t, x, out);
        for (int i = 0; i < n; ++i) jacobian(i, k) = out(i).derivatives()(0);
      }
    } catch (const std::domain_error&) {
      jacobian.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
  };
  return system;
}

FormationClosedLoopResult simulate_formation_closed_loop(const FormationLoop& loop,
                                                         const FormationClosedLoopOptions& options) {
  check_options(loop, options);
  const model::RotatingFrameChart& chart = loop.chart;
  const linear::FormationLinearization& lin = loop.linearization;
  const model::NCraftModel& model = chart.model();
  const int n = chart.size(), states = model.state_size(), craft = model.craft_count();
  FormationClosedLoopResult out;
  out.options = options;

  // The start: the requested deviation plus the seeded perturbation of every reduced coordinate.
  out.initial_deviation = options.initial_deviation.size() ? options.initial_deviation : Eigen::VectorXd::Zero(n);
  if (options.perturbation_size > 0) {
    std::mt19937_64 engine(options.perturbation_seed);
    Eigen::VectorXd y(lin.reduced_scale.size());
    for (Eigen::Index k = 0; k < y.size(); ++k) {
      const double unit = static_cast<double>(engine() >> 11) * 0x1.0p-53;  // portable, as seeded_perturbation
      y(k) = options.perturbation_size * lin.reduced_scale(k) * (2.0 * unit - 1.0);
    }
    out.initial_deviation += lin.reconstruction * y;
  }
  const Bounds bounds = divergence_bounds(loop, options);
  {
    Eigen::VectorXd g(kBoundsPerCraft * craft);
    bound_margins(loop, bounds, out.initial_deviation, g);
    for (Eigen::Index k = 0; k < g.size(); ++k) {
      if (!(g(k) > 0)) {
        throw std::invalid_argument(fmt::format(
            "formation closed loop: the start is outside the divergence bound on {}", bound_name(static_cast<int>(k))));
      }
    }
  }
  const Eigen::VectorXd x0 = chart.state<double>(out.initial_deviation, 0.0);
  Eigen::VectorXd x0_aug(states + kImpulseStates);
  x0_aug << x0, Eigen::Vector3d::Zero();

  out.momentum = momentum_scales(loop);
  OdeSystem system = formation_closed_loop_system(loop);
  system.root_count = kBoundsPerCraft * craft;
  system.roots = [&loop, &bounds, states](double t, Eigen::Ref<const Eigen::VectorXd> x_aug,
                                          Eigen::Ref<Eigen::VectorXd> g) {
    try {
      bound_margins(loop, bounds, loop.chart.deviation(Eigen::VectorXd(x_aug.head(states)), t), g);
    } catch (const std::domain_error&) {
      g.setConstant(-1.0);  // beyond the chart is beyond every attitude bound
    }
  };
  IntegratorOptions integrator = options.integrator;
  integrator.root_action = RootAction::kStop;
  integrator.absolute_tolerance = integrator.relative_tolerance * state_scales(loop, out.momentum);
  const std::vector<double> times = formation_output_times(options.horizon_s, options.output_interval_s);

  const auto start = std::chrono::steady_clock::now();
  const IntegrationResult run = integrate(system, x0_aug, times, integrator);
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.statistics = run.statistics;
  out.times_s = run.times;
  out.final_time_s = run.final_time;
  const auto k = static_cast<Eigen::Index>(run.times.size());
  out.states = run.states.topRows(states);
  out.deviation.resize(n, k);
  out.inputs.resize(model.input_size(), k);
  for (Eigen::Index j = 0; j < k; ++j) {
    out.deviation.col(j) = chart.deviation(Eigen::VectorXd(out.states.col(j)), run.times[static_cast<std::size_t>(j)]);
    out.inputs.col(j) = loop.nominal_input - loop.design.chart_gain * out.deviation.col(j);
  }

  // The verdict.
  Outcome& outcome = out.outcome;
  outcome.initial_scaled_deviation = scaled_reduced_deviation(lin, out.initial_deviation);
  const double requested_scaled =
      options.initial_deviation.size() ? scaled_reduced_deviation(lin, options.initial_deviation) : 0.0;
  const double convergence_reference = requested_scaled > 0 ? requested_scaled : 1.0;
  const Eigen::VectorXd final_state = run.final_state.head(states);
  Eigen::VectorXd final_deviation;
  try {
    final_deviation = chart.deviation(final_state, run.final_time);
    outcome.final_scaled_deviation = scaled_reduced_deviation(lin, final_deviation);
  } catch (const std::domain_error&) {
    outcome.final_scaled_deviation = std::numeric_limits<double>::infinity();
  }
  if (run.status == IntegrationStatus::kRootFound) {
    outcome.verdict = Verdict::kDiverged;
    outcome.diverged_at_s = run.root_events.front().time;
    const auto& directions = run.root_events.front().directions;
    for (std::size_t r = 0; r < directions.size(); ++r) {
      if (directions[r] != 0) {
        outcome.first_failing_dof = bound_name(static_cast<int>(r));
        break;
      }
    }
  } else if (run.status == IntegrationStatus::kFailed) {
    outcome.solver_flag = run.flag_name;
    outcome.solver_message = run.message;
    outcome.verdict = run.flag_name == "CV_TOO_MUCH_WORK"  ? Verdict::kStepLimit
                      : run.flag_name == "WALL_TIME_LIMIT" ? Verdict::kTimeLimit
                                                           : Verdict::kSolverFailure;
  } else {
    const Eigen::MatrixXd J = reduced_loop_jacobian_at(loop, final_deviation);
    const Eigen::VectorXcd e =
        Eigen::EigenSolver<Eigen::MatrixXd>(
            lin.reduced_scale.cwiseInverse().asDiagonal() * J * lin.reduced_scale.asDiagonal(), false)
            .eigenvalues();
    out.final_spectral_abscissa = e.real().maxCoeff();
    out.final_equilibrium_stable = out.final_spectral_abscissa < 0.0;
    if (!out.final_equilibrium_stable) {
      outcome.verdict = Verdict::kUnstableEquilibrium;
    } else if (outcome.final_scaled_deviation <= options.convergence_fraction * convergence_reference) {
      outcome.verdict = Verdict::kConverged;
    } else {
      outcome.verdict = Verdict::kNotSettled;
    }
  }

  // Momentum: H_end − H_start − ∫ external torque, and P.
  FormationMomentumBudget& m = out.momentum;
  m.initial_Nms = model.angular_momentum<double>(x0);
  m.final_Nms = model.angular_momentum<double>(final_state);
  m.external_impulse_Nms = run.final_state.tail(kImpulseStates);
  m.residual_Nms = (m.final_Nms - m.initial_Nms - m.external_impulse_Nms).norm();
  m.linear_momentum_change_Ns = (model.linear_momentum<double>(final_state) - model.linear_momentum<double>(x0)).norm();
  for (int i = 0; i < craft; ++i) {
    m.linear_momentum_scale_Ns += model.craft()[static_cast<std::size_t>(i)].mass_kg *
                                  x0.segment<3>(CraftStateLayout::start(i) + CraftStateLayout::kVelocity).norm();
  }

  // The linear closed loop on every chart coordinate: z(t_{j+1}) = exp(A_cl Δt_j) z(t_j).
  if (options.linear && k > 0) {
    const Eigen::MatrixXd closed = lin.full.A - lin.full.B * loop.design.chart_gain;
    out.linear_deviation.resize(n, k);
    out.linear_inputs.resize(model.input_size(), k);
    out.linear_deviation.col(0) = out.initial_deviation;
    double cached_step = -1.0;
    Eigen::MatrixXd transition;
    for (Eigen::Index j = 1; j < k; ++j) {
      const double step = run.times[static_cast<std::size_t>(j)] - run.times[static_cast<std::size_t>(j - 1)];
      if (step != cached_step) {
        transition = (closed * step).exp();
        cached_step = step;
      }
      out.linear_deviation.col(j) = transition * out.linear_deviation.col(j - 1);
    }
    for (Eigen::Index j = 0; j < k; ++j) {
      out.linear_inputs.col(j) = loop.nominal_input - loop.design.chart_gain * out.linear_deviation.col(j);
      out.max_nonlinear_minus_linear =
          std::max(out.max_nonlinear_minus_linear,
                   scaled_reduced_deviation(lin, Eigen::VectorXd(out.deviation.col(j) - out.linear_deviation.col(j))));
    }
  }
  return out;
}

}  // namespace emff::sim
