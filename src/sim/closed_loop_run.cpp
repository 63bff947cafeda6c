#include "emff/sim/closed_loop_run.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "emff/sim/linear_response.hpp"
#include "step_monitor.hpp"

namespace emff::sim {
namespace {

using Clock = std::chrono::steady_clock;

/// The linear loop's demand against the coil and motor limits, from its output samples (trapezoidal in the
/// indicator, as the monitor does for the nonlinear loop's dense samples).
std::vector<LimitUse> sampled_limit_use(const ClosedLoopPlant& plant, const Eigen::MatrixXd& input,
                                        const std::vector<double>& times) {
  std::vector<LimitUse> out;
  const auto& channels = plant.input_channels();
  for (std::size_t row = 0; row < channels.size(); ++row) {
    const InputChannel& channel = channels[row];
    if (!channel.limit) continue;
    LimitUse use;
    use.actuator = channel.name;
    use.unit = channel.unit();
    use.limit = *channel.limit;
    const auto r = static_cast<Eigen::Index>(row);
    for (std::size_t k = 0; k < times.size(); ++k) {
      const double demand = std::abs(input(r, static_cast<Eigen::Index>(k)));
      if (demand > use.peak_demand.value) use.peak_demand = {demand, times[k]};
      const bool is = demand > use.limit;
      if (is && !use.first_beyond_s) use.first_beyond_s = times[k];
      if (k > 0) {
        const bool was = std::abs(input(r, static_cast<Eigen::Index>(k - 1))) > use.limit;
        use.time_beyond_s += 0.5 * (times[k] - times[k - 1]) * ((was ? 1.0 : 0.0) + (is ? 1.0 : 0.0));
      }
    }
    out.push_back(use);
  }
  return out;
}

/// The solver's failure in the user's terms: its advice names the scenario keys and options that set its limits.
void describe_solver_failure(const IntegrationResult& run, const RunOptions& options, Outcome& outcome) {
  outcome.verdict = run.flag_name == "CV_TOO_MUCH_WORK"  ? Verdict::kStepLimit
                    : run.flag_name == "WALL_TIME_LIMIT" ? Verdict::kTimeLimit
                                                         : Verdict::kSolverFailure;
  outcome.solver_flag = run.flag_name;
  if (outcome.verdict == Verdict::kStepLimit) {
    outcome.solver_message = fmt::format(
        "{} More than {} solver steps between two outputs: if the run is merely long, raise [simulation] "
        "max_steps_per_output (or --max-steps); a step size that collapses means the solution blows up there.",
        run.diagnosis, options.integrator.max_steps);
  } else if (outcome.verdict == Verdict::kTimeLimit) {
    outcome.solver_message = fmt::format(
        "{} If the run is merely long, raise [simulation] max_wall_time_s (or --max-wall-time).", run.diagnosis);
  } else {
    outcome.solver_message = run.message;
  }
}

}  // namespace

OdeSystem closed_loop_system_with_bounds(const ClosedLoopPlant& plant, const std::vector<DivergenceBound>& bounds) {
  OdeSystem system = plant.system();
  system.root_count = static_cast<int>(bounds.size());
  // Divergence bounds as smooth roots g = limit² − |view entries|²; outside the chart (NaN) is beyond every bound.
  // The bounds flattened once: bound k squares the view entries entries[first[k]] .. entries[first[k + 1] − 1].
  std::vector<int> entries, first{0};
  Eigen::VectorXd squared_limit(static_cast<Eigen::Index>(bounds.size()));
  for (std::size_t k = 0; k < bounds.size(); ++k) {
    entries.insert(entries.end(), bounds[k].entries.begin(), bounds[k].entries.end());
    first.push_back(static_cast<int>(entries.size()));
    squared_limit(static_cast<Eigen::Index>(k)) = bounds[k].limit * bounds[k].limit;
  }
  system.roots = [&plant, entries = std::move(entries), first = std::move(first), squared_limit,
                  z = Eigen::VectorXd(plant.deviation_size()), view = Eigen::VectorXd(plant.bound_view_size())](
                     double t, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> g) mutable {
    plant.deviation(t, x, z);
    if (!z.allFinite()) {
      g.setConstant(-1.0);
      return;
    }
    plant.bound_view(z, view);
    for (Eigen::Index k = 0; k < squared_limit.size(); ++k) {
      double squared = 0.0;
      for (int e = first[static_cast<std::size_t>(k)]; e < first[static_cast<std::size_t>(k) + 1]; ++e) {
        const double v = view(entries[static_cast<std::size_t>(e)]);
        squared += v * v;
      }
      g(k) = squared_limit(k) - squared;
    }
  };
  return system;
}

RunSummary summarize(const RunResult& r) {
  RunSummary s;
  s.verdict = r.outcome.verdict;
  s.first_failing_bound = r.outcome.first_failing_bound;
  s.diverged_at_s = r.outcome.diverged_at_s;
  s.settling_time_s = r.outcome.settling_time_s;
  s.initial_scaled_deviation = r.outcome.initial_scaled_deviation;
  s.final_scaled_deviation = r.outcome.final_scaled_deviation;
  if (r.final_equilibrium) {
    s.final_spectral_abscissa = r.final_equilibrium->max_real_part;
    if (!r.final_equilibrium->stable) s.unstable_mode_dofs = unstable_dofs(*r.final_equilibrium);
  }
  s.final_time_s = r.final_time_s;
  s.final_wheel_momenta_Nms = r.final_wheel_momenta_Nms;
  s.peak_dipole_Am2 = r.peaks.max_dipole_Am2;
  s.peak_torque_Nm = r.peaks.max_torque_Nm;
  s.steps = r.statistics.steps;
  s.solver_message = r.outcome.solver_message;
  return s;
}

RunResult run_closed_loop(const ClosedLoopPlant& plant, const RunOptions& options) {
  validate(options);
  const int starts = plant.start_size();
  if (options.start.size() != 0 && options.start.size() != starts) {
    throw std::invalid_argument(
        fmt::format("closed-loop run: the start has {} entries, the plant {}", options.start.size(), starts));
  }
  RunResult result;
  result.options = options;
  const Eigen::VectorXd requested = options.start.size() ? options.start : Eigen::VectorXd::Zero(starts);
  result.perturbation = plant.perturbation(options.perturbation);
  result.start = requested + result.perturbation;
  const std::vector<DivergenceBound> bounds = plant.divergence_bounds(options.bounds);
  require_inside_bounds(plant, bounds, result.start);

  const std::vector<double> times = closed_loop_output_times(options);
  const Eigen::VectorXd x0 = plant.initial_state(result.start);
  const double initial_scaled = plant.scaled_deviation(plant.start_deviation(result.start));
  detail::StepMonitor monitor(plant, times.front(), x0, options.settling_fraction * initial_scaled);

  // The bounds the roots refer to live until the integration returns.
  OdeSystem system = closed_loop_system_with_bounds(plant, bounds);
  system.step_observer = [&monitor](const DenseStep& step) { monitor.observe(step); };

  IntegratorOptions integrator = options.integrator;
  integrator.root_action = RootAction::kStop;
  if (integrator.absolute_tolerance.size() != plant.state_size()) {
    integrator.absolute_tolerance = integrator.relative_tolerance * plant.state_scales();
  }

  const auto started = Clock::now();
  const IntegrationResult run = integrate(system, x0, times, integrator);
  result.wall_time_s = std::chrono::duration<double>(Clock::now() - started).count();
  result.statistics = run.statistics;
  result.times_s = run.times;
  result.states = run.states;
  result.peaks = monitor.peaks();
  result.limit_use = monitor.limit_use();

  const auto k = static_cast<Eigen::Index>(run.times.size());
  const int wheels = static_cast<int>(plant.wheel_channels().size());
  result.deviation.resize(plant.deviation_size(), k);
  result.inputs.resize(static_cast<Eigen::Index>(plant.input_channels().size()), k);
  result.wheel_momenta_Nms.resize(wheels, k);
  for (Eigen::Index j = 0; j < k; ++j) {
    const double t = run.times[static_cast<std::size_t>(j)];
    plant.deviation(t, run.states.col(j), result.deviation.col(j));
    plant.demand_of_deviation(result.deviation.col(j), result.inputs.col(j));
    plant.clamp_at_limits(result.inputs.col(j));
    plant.wheel_momenta(run.states.col(j), result.wheel_momenta_Nms.col(j));
  }

  // Where the run ended, and the angular momentum: what it started and ended with, and what came from outside.
  result.final_time_s = run.final_time;
  result.final_state = run.final_state;
  result.final_deviation.resize(plant.deviation_size());
  plant.deviation(run.final_time, result.final_state, result.final_deviation);
  result.final_wheel_momenta_Nms.resize(wheels);
  plant.wheel_momenta(result.final_state, result.final_wheel_momenta_Nms);
  AngularMomentumBudget& budget = result.angular_momentum;
  budget.initial_Nms = plant.angular_momentum(x0);
  budget.final_Nms = plant.angular_momentum(result.final_state);
  budget.external_impulse_Nms = monitor.impulse();
  budget.residual_Nms = (budget.final_Nms - budget.initial_Nms - budget.external_impulse_Nms).norm();
  budget.scale_Nms = plant.angular_momentum_scale();
  if (const auto p0 = plant.linear_momentum(x0)) {
    LinearMomentumBudget linear_budget;
    linear_budget.change_Ns = (plant.linear_momentum(result.final_state)->momentum_Ns - p0->momentum_Ns).norm();
    linear_budget.scale_Ns = p0->scale_Ns;
    result.linear_momentum = linear_budget;
  }

  result.predicted = plant.predicted_equilibrium(result.start);

  // The verdict.
  Outcome& outcome = result.outcome;
  outcome.initial_scaled_deviation = initial_scaled;
  if (run.status == IntegrationStatus::kSuccess) outcome.settling_time_s = monitor.settling_time();
  const double final_scaled = plant.scaled_deviation(result.final_deviation);
  outcome.final_scaled_deviation = std::isfinite(final_scaled) ? final_scaled : std::numeric_limits<double>::infinity();
  if (run.status == IntegrationStatus::kRootFound) {
    outcome.verdict = Verdict::kDiverged;
    const RootEvent& event = run.root_events.front();
    outcome.diverged_at_s = event.time;
    for (std::size_t i = 0; i < event.directions.size(); ++i) {
      if (event.directions[i] != 0) {
        outcome.first_failing_bound = bounds[i].name;
        break;
      }
    }
  } else if (run.status == IntegrationStatus::kFailed) {
    describe_solver_failure(run, options, outcome);
  } else {
    result.final_equilibrium = plant.final_equilibrium(run.final_time, result.final_state);
    // From the nominal itself (no deviation asked for) "converged" means it stayed within convergence_fraction of it:
    // the seeded perturbation only breaks symmetry.
    const double requested_scaled = plant.scaled_deviation(plant.start_deviation(requested));
    const double reference = requested_scaled > 0 ? requested_scaled : 1.0;
    if (!result.final_equilibrium->stable) {
      outcome.verdict = Verdict::kUnstableEquilibrium;
    } else if (outcome.final_scaled_deviation <= options.convergence_fraction * reference) {
      outcome.verdict = Verdict::kConverged;
    } else {
      outcome.verdict = Verdict::kNotSettled;
    }
  }

  if (options.linear && k > 0) {
    result.linear_deviation =
        initial_response(plant.linear_closed_loop(), plant.start_deviation(result.start), run.times);
    result.linear_inputs = (-plant.deviation_gain() * result.linear_deviation).colwise() + plant.nominal_input();
    result.linear_limit_use = sampled_limit_use(plant, result.linear_inputs, run.times);
    for (Eigen::Index j = 0; j < k; ++j) {
      const double difference =
          plant.scaled_deviation(Eigen::VectorXd(result.deviation.col(j) - result.linear_deviation.col(j)));
      if (difference > result.max_nonlinear_minus_linear) result.max_nonlinear_minus_linear = difference;
    }
  }
  return result;
}

}  // namespace emff::sim
