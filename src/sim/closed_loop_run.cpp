#include "emff/sim/closed_loop_run.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "emff/sim/linear_response.hpp"
#include "step_monitor.hpp"

namespace emff::sim {
namespace {

using Clock = std::chrono::steady_clock;

/// How far the deviation still moves at the end of a run that reached its horizon: the largest scaled distance of
/// the output samples over the last quarter of the run from the deviation it ended on. A plant whose equilibria are
/// offset from the design's nominal (ClosedLoopPlant::plant_differs_from_design) has converged when this, not the
/// deviation itself, is below the bar: it came to rest on an equilibrium of its own, whose offset is the run's final
/// error (final_scaled_deviation).
double final_motion(const ClosedLoopPlant& plant, const Eigen::MatrixXd& deviation, const std::vector<double>& times) {
  const Eigen::Index k = deviation.cols();
  if (k == 0) return 0.0;
  const double end = times[static_cast<std::size_t>(k - 1)], from = 0.75 * end;
  const Eigen::VectorXd last = deviation.col(k - 1);
  double motion = 0.0;
  for (Eigen::Index j = k - 1; j >= 0 && times[static_cast<std::size_t>(j)] >= from; --j) {
    motion = std::max(motion, plant.scaled_deviation(Eigen::VectorXd(deviation.col(j) - last)));
  }
  return motion;
}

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

/// The bound whose root fired first, and whether it was its lower limit (roots: every bound's limit, then the lower
/// limits in bound order).
struct CrossedBound {
  std::size_t index = 0;
  bool lower = false;
};
CrossedBound crossed_bound(const std::vector<DivergenceBound>& bounds, const RootEvent& event) {
  std::vector<std::size_t> lower_of;
  for (std::size_t k = 0; k < bounds.size(); ++k) {
    if (bounds[k].lower) lower_of.push_back(k);
  }
  for (std::size_t i = 0; i < event.directions.size(); ++i) {
    if (event.directions[i] == 0) continue;
    if (i < bounds.size()) return {i, false};
    return {lower_of[i - bounds.size()], true};
  }
  return {0, false};
}

/// How long before a failure an actuator must have been saturated for the failure to be the saturation's.
constexpr double kSaturationLead_s = 1.0;

/// The [simulation.limits] key of a family of bounds.
const char* criterion_key(BoundKind kind) {
  switch (kind) {
    case BoundKind::kSeparation:
      return "separation_fraction";
    case BoundKind::kAttitude:
      return "angle_rad";
    case BoundKind::kRate:
      return "rate_per_s";
  }
  return "";
}

/// A failure after a coil or motor was held at its limit is the saturation's, if the saturation began before the
/// transient left its deviation limits and at least kSaturationLead_s before the failure: a runaway drives the
/// actuators to their limits in its last tens of milliseconds (66 ms before the end for the reasonable design's RW-3
/// motors limited to 0.5 N·m, a limit that does not move its boundary), and that saturation is its consequence, not
/// its cause. The cause names the actuator held longest (the run ends at the failure, so its whole time beyond
/// counts), and keeps what then happened.
void attribute_to_saturation(const std::vector<LimitUse>& uses, const std::vector<LimitExceeded>& exceeded,
                             double failed_at_s, Outcome& outcome) {
  if (classify(outcome.verdict) != VerdictClass::kFail || !outcome.cause) return;
  double onset = failed_at_s;  // when the trajectory first left a deviation limit
  for (const LimitExceeded& e : exceeded) onset = std::min(onset, e.first_s);
  const LimitUse* longest = nullptr;
  for (const LimitUse& use : uses) {
    if (use.unit == "rad/s") continue;  // a wheel's speed limit is checked, not enforced: it changes nothing
    if (!use.first_beyond_s || *use.first_beyond_s > onset || !(use.time_beyond_s > 0.0)) continue;
    if (failed_at_s - *use.first_beyond_s < kSaturationLead_s) continue;
    if (longest == nullptr || use.time_beyond_s > longest->time_beyond_s) longest = &use;
  }
  if (longest == nullptr) return;
  FailureCause& cause = *outcome.cause;
  cause.then = cause.kind;
  cause.kind = CauseKind::kSaturation;
  cause.actuator = longest->actuator;
  cause.saturated_s = longest->time_beyond_s;
  cause.detail = fmt::format("{} held at its limit {:g} {} for {:.4g} s, then: {}", longest->actuator, longest->limit,
                             longest->unit, longest->time_beyond_s, cause.detail);
}

}  // namespace

OdeSystem closed_loop_system_with_bounds(const ClosedLoopPlant& plant, const std::vector<DivergenceBound>& bounds) {
  OdeSystem system = plant.system();
  // Each bound's components flattened once: component c of bound k is view(entry[c]) − view(minus[c]) + offset[c]
  // (minus −1: nothing subtracted), for c in [first[k], first[k + 1]). Root k is limit_k² − |w_k|²; a bound with a
  // lower limit adds a root |w_k|² − lower_k² after all the others.
  std::vector<int> entry, minus, first{0}, lower_of;
  std::vector<double> offset;
  Eigen::VectorXd squared_limit(static_cast<Eigen::Index>(bounds.size()));
  std::vector<double> squared_lower;
  for (std::size_t k = 0; k < bounds.size(); ++k) {
    const DivergenceBound& b = bounds[k];
    for (std::size_t c = 0; c < b.entries.size(); ++c) {
      entry.push_back(b.entries[c]);
      minus.push_back(b.subtracted.empty() ? -1 : b.subtracted[c]);
      offset.push_back(b.offset.empty() ? 0.0 : b.offset[c]);
    }
    first.push_back(static_cast<int>(entry.size()));
    squared_limit(static_cast<Eigen::Index>(k)) = b.limit * b.limit;
    if (b.lower) {
      lower_of.push_back(static_cast<int>(k));
      squared_lower.push_back(*b.lower * *b.lower);
    }
  }
  system.root_count = static_cast<int>(bounds.size() + lower_of.size());
  system.roots = [&plant, entry = std::move(entry), minus = std::move(minus), offset = std::move(offset),
                  first = std::move(first), lower_of = std::move(lower_of), squared_lower = std::move(squared_lower),
                  squared_limit, squared = Eigen::VectorXd(static_cast<Eigen::Index>(bounds.size())),
                  z = Eigen::VectorXd(plant.deviation_size()), view = Eigen::VectorXd(plant.bound_view_size())](
                     double t, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> g) mutable {
    plant.deviation(t, x, z);
    if (!z.allFinite()) {  // outside the chart: beyond every bound
      g.setConstant(-1.0);
      return;
    }
    plant.bound_view(z, view);
    const Eigen::Index count = squared_limit.size();
    for (Eigen::Index k = 0; k < count; ++k) {
      double sum = 0.0;
      for (int c = first[static_cast<std::size_t>(k)]; c < first[static_cast<std::size_t>(k) + 1]; ++c) {
        const auto i = static_cast<std::size_t>(c);
        double w = view(entry[i]) + offset[i];
        if (minus[i] >= 0) w -= view(minus[i]);
        sum += w * w;
      }
      squared(k) = sum;
      g(k) = squared_limit(k) - sum;
    }
    for (std::size_t l = 0; l < lower_of.size(); ++l) {
      g(count + static_cast<Eigen::Index>(l)) = squared(lower_of[l]) - squared_lower[l];
    }
  };
  return system;
}

TerminalBounds terminal_bounds(const ClosedLoopPlant& plant, const RunOptions& options) {
  TerminalBounds out;
  out.bounds = plant.divergence_bounds(options.bounds);
  out.divergence_count = out.bounds.size();
  const DeviationLimits& limits = options.limits;
  if (limits.fail_on_separation || limits.fail_on_angle || limits.fail_on_rate) {
    for (DivergenceBound& b : plant.deviation_limits(limits)) {
      const bool criterion = (b.kind == BoundKind::kSeparation && limits.fail_on_separation) ||
                             (b.kind == BoundKind::kAttitude && limits.fail_on_angle) ||
                             (b.kind == BoundKind::kRate && limits.fail_on_rate);
      if (criterion) out.bounds.push_back(std::move(b));
    }
  }
  return out;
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
  s.cause = r.outcome.cause;
  s.limits_exceeded = r.limits_exceeded;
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
  const TerminalBounds terminal = terminal_bounds(plant, options);
  const std::vector<DivergenceBound>& bounds = terminal.bounds;
  require_inside_bounds(plant, bounds, result.start);
  const std::vector<DivergenceBound> limits = plant.deviation_limits(options.limits);

  const std::vector<double> times = closed_loop_output_times(options);
  const Eigen::VectorXd x0 = plant.initial_state(result.start);
  const double initial_scaled = plant.scaled_deviation(plant.start_deviation(result.start));
  detail::StepMonitor monitor(plant, limits, times.front(), x0, options.settling_fraction * initial_scaled);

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
  result.limits_exceeded = monitor.limits_exceeded();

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
  const LimitExceeded* beyond_at_end = nullptr;  // the first deviation limit the run ended beyond
  for (const LimitExceeded& e : result.limits_exceeded) {
    if (e.beyond_at_end) {
      beyond_at_end = &e;
      break;
    }
  }
  if (run.status == IntegrationStatus::kRootFound) {
    const RootEvent& event = run.root_events.front();
    outcome.diverged_at_s = event.time;
    const auto crossed = crossed_bound(bounds, event);
    const DivergenceBound& b = bounds[crossed.index];
    outcome.first_failing_bound = b.name;
    FailureCause cause;
    cause.bound = b.name;
    if (crossed.index < terminal.divergence_count) {
      outcome.verdict = Verdict::kDiverged;
      cause.kind = b.kind != BoundKind::kSeparation ? CauseKind::kRunaway
                   : crossed.lower                  ? CauseKind::kCollision
                                                    : CauseKind::kEscape;
      const char* space = b.unit.empty() ? "" : " ";
      cause.detail =
          cause.kind == CauseKind::kCollision
              ? fmt::format("{} below the collision bound {:.4g}{}{}", b.name, *b.lower, space, b.unit)
          : cause.kind == CauseKind::kEscape
              ? fmt::format("{} beyond the escape bound {:.4g}{}{}", b.name, b.limit, space, b.unit)
          : b.kind == BoundKind::kRate
              ? fmt::format("a runaway: {} beyond the runaway rate bound {:.4g}{}{}", b.name, b.limit, space, b.unit)
              : fmt::format("a runaway: {} beyond the attitude bound {:.4g} rad", b.name, options.bounds.angle_rad);
    } else {
      outcome.verdict = Verdict::kLimitExceeded;
      cause.kind = CauseKind::kCriterion;
      cause.criterion = criterion_key(b.kind);
      cause.detail = fmt::format("{} beyond its limit {:g}{}{} ([simulation.limits] {}, a failure criterion)", b.name,
                                 b.limit, b.unit.empty() ? "" : " ", b.unit, cause.criterion);
    }
    outcome.cause = cause;
  } else if (run.status == IntegrationStatus::kFailed) {
    describe_solver_failure(run, options, outcome);
    FailureCause cause;
    if (beyond_at_end != nullptr) {
      // The step collapsed while a deviation was beyond its limit: the solution blows up there.
      outcome.verdict = Verdict::kDiverged;
      outcome.diverged_at_s = run.final_time;
      outcome.first_failing_bound = beyond_at_end->bound;
      cause.kind = CauseKind::kRunaway;
      cause.bound = beyond_at_end->bound;
      cause.detail = fmt::format("a finite-time blow-up: the solver stopped ({}) with {} beyond its limit",
                                 run.flag_name, beyond_at_end->bound);
    } else {
      cause.kind = CauseKind::kSolverFailure;
      cause.detail = outcome.solver_message;
    }
    outcome.cause = cause;
  } else {
    result.final_equilibrium = plant.final_equilibrium(run.final_time, result.final_state);
    // From the nominal itself (no deviation asked for) "converged" means it stayed within convergence_fraction of it:
    // the seeded perturbation only breaks symmetry.
    const double requested_scaled = plant.scaled_deviation(plant.start_deviation(requested));
    const double reference = requested_scaled > 0 ? requested_scaled : 1.0;
    if (beyond_at_end != nullptr) {
      // It did not come back: at the horizon a deviation is still beyond its limit.
      outcome.verdict = Verdict::kDiverged;
      outcome.diverged_at_s = beyond_at_end->first_s;
      outcome.first_failing_bound = beyond_at_end->bound;
      outcome.cause = FailureCause{CauseKind::kRunaway,
                                   beyond_at_end->bound,
                                   {},
                                   {},
                                   {},
                                   0.0,
                                   std::nullopt,
                                   fmt::format("{} still beyond its limit at the horizon", beyond_at_end->bound)};
    } else if (!result.final_equilibrium->stable) {
      outcome.verdict = Verdict::kUnstableEquilibrium;
      const std::string modes = unstable_dofs(*result.final_equilibrium);
      outcome.cause = FailureCause{CauseKind::kUnstableEquilibrium,
                                   {},
                                   {},
                                   modes,
                                   {},
                                   0.0,
                                   std::nullopt,
                                   fmt::format("ended on an equilibrium whose closed loop is unstable ({})", modes)};
    } else if ((plant.plant_differs_from_design()
                    ? final_motion(plant, result.deviation, run.times)
                    : outcome.final_scaled_deviation) <= options.convergence_fraction * reference) {
      outcome.verdict = Verdict::kConverged;
    } else {
      outcome.verdict = Verdict::kNotSettled;
    }
  }
  attribute_to_saturation(result.limit_use, result.limits_exceeded, run.final_time, outcome);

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
