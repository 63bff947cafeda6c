#include "emff/sim/paper_law_on_n_craft_model.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "emff/linear/physical_scales.hpp"
#include "emff/model/two_craft_mapping.hpp"

namespace emff::sim {

namespace {

/// rtol × the natural size of each N-craft state on the steady spin: r0, r0 |φ̇0|, 1 for quaternions, |φ̇0| for body
/// rates and the RW-3 rate for wheels.
Eigen::VectorXd absolute_tolerances(const model::SteadySpin& trim, double radius_m, double rtol) {
  const double spin = std::abs(trim.spin_rate_rad_s);
  const double wheel = std::max(std::abs(trim.wheel_rate_rad_s), spin);
  Eigen::VectorXd atol(2 * model::kCraftStates);
  for (int i = 0; i < 2; ++i) {
    using L = model::CraftStateLayout;
    const int o = L::start(i);
    atol.segment<3>(o + L::kPosition).setConstant(rtol * radius_m);
    atol.segment<3>(o + L::kVelocity).setConstant(rtol * radius_m * spin);
    atol.segment<4>(o + L::kQuaternion).setConstant(rtol);
    atol.segment<3>(o + L::kBodyRate).setConstant(rtol * spin);
    atol.segment<3>(o + L::kWheelRate).setConstant(rtol * wheel);
  }
  return atol;
}

}  // namespace

FormulationComparison compare_with_n_craft_model(const PairClosedLoop& loop, const std::vector<double>& times_s,
                                                 const Eigen::MatrixXd& paper_states, double relative_tolerance,
                                                 double max_wall_time_s) {
  if (paper_states.rows() != model::kNumStates || paper_states.cols() != static_cast<Eigen::Index>(times_s.size()) ||
      times_s.empty()) {
    throw std::invalid_argument("compare_with_n_craft_model: paper_states must be 22 × (number of times), not empty");
  }
  const model::TwoCraftParameters& p = loop.model().parameters();
  const model::SteadySpin& trim = loop.trim();
  const model::NCraftModel free(model::n_craft_parameters(p));

  OdeSystem system;
  system.size = free.state_size();
  // This right-hand side allocates a few small vectors per call (the N-craft model works on dynamic vectors): fine
  // for a cross-check, unlike the paper's allocation-free closed loop.
  system.rhs = [&](double t, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> xdot) {
    const Eigen::VectorXd state(x);
    const model::StateVector<double> seen = model::to_paper_state(state, trim.state(t));
    Eigen::VectorXd out;
    free.state_derivative<double>(state, model::to_n_craft_input(loop.input<double>(t, seen)), out);
    xdot = out;
  };
  IntegratorOptions options;
  options.nonlinear_solver = NonlinearSolver::kNewton;
  options.jacobian = JacobianSource::kDifferenceQuotient;
  options.relative_tolerance = relative_tolerance;
  options.absolute_tolerance = absolute_tolerances(trim, p.radius_m, relative_tolerance);
  options.max_steps = 2'000'000;
  options.max_wall_time_s = max_wall_time_s;

  const auto start = std::chrono::steady_clock::now();
  const model::StateVector<double> x0 = paper_states.col(0);
  FormulationComparison out;
  IntegrationResult run;
  try {
    run = integrate(system, model::to_n_craft_state(x0), times_s, options);
  } catch (const std::domain_error& e) {  // the state left the paper's coordinates (to_paper_state)
    out.message = e.what();
    return out;
  }
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  out.ok = run.ok();
  out.message = run.message;
  out.statistics = run.statistics;
  out.times_s = run.times;

  const Eigen::VectorXd scale = linear::physical_scales(trim).state;
  const auto index = linear::paper_state_indices();
  const double wheel_scale = std::max(std::abs(trim.wheel_rate_rad_s), std::abs(trim.spin_rate_rad_s));
  out.free_state_seen.resize(model::kNumStates, static_cast<Eigen::Index>(run.times.size()));
  for (std::size_t j = 0; j < run.times.size(); ++j) {
    const auto col = static_cast<Eigen::Index>(j);
    const Eigen::VectorXd free_state = run.states.col(col);
    // Angles on the paper run's own branches, so a run that turns far from the nominal compares without 2π jumps.
    const model::StateVector<double> paper_state = paper_states.col(col);
    const model::StateVector<double> seen = model::to_paper_state(free_state, paper_state);
    out.free_state_seen.col(col) = seen;
    const model::StateVector<double> difference = seen - paper_state;
    for (int i = 0; i < linear::kPaperStates; ++i) {
      out.max_scaled_difference = std::max(out.max_scaled_difference, std::abs(difference(index[i])) / scale(i));
    }
    for (int wheel : {model::kDelta3, model::kEpsilon3}) {
      out.max_scaled_difference =
          std::max(out.max_scaled_difference, std::abs(difference(model::kNumCoordinates + wheel)) / wheel_scale);
    }
    out.max_dependent_b_offset_m = std::max(out.max_dependent_b_offset_m, model::dependent_b_offset_m(free_state));
  }
  return out;
}

}  // namespace emff::sim
