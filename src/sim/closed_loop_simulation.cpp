#include "emff/sim/closed_loop_simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "emff/linear/physical_scales.hpp"
#include "emff/sim/linear_response.hpp"
#include "emff/sim/output_grid.hpp"

namespace emff::sim {
namespace {

using Clock = std::chrono::steady_clock;

/// Root functions: the nine DOFs (r, then the eight angles), then their nine rates, in paper order.
constexpr int kWatched = linear::kPaperStates;

/// Signals whose peaks are taken: the 12 inputs, the 18 deviations, the two RW-3 momenta.
constexpr int kInputSignals = model::kNumInputs;
constexpr int kDeviationSignals = linear::kPaperStates;
constexpr int kSignals = kInputSignals + kDeviationSignals + 2;
constexpr int kLimited = kInputSignals + 2;  // the 12 actuators' demands, then the two RW-3 speeds

/// Per-component absolute tolerances: rtol × the state's natural magnitude (closed_loop_state_scales).
Eigen::VectorXd absolute_tolerances(const model::SteadySpin& trim, double rtol) {
  return rtol * closed_loop_state_scales(trim);
}

double max_scaled(const Eigen::VectorXd& deviation, const Eigen::VectorXd& scale) {
  return deviation.cwiseQuotient(scale).cwiseAbs().maxCoeff();
}

/// The bound on each watched state (the nine DOFs and their rates).
Eigen::Matrix<double, kWatched, 1> watched_bounds(const DivergenceBounds& b, double r0) {
  return initial_deviation_bounds(b, r0).head<kWatched>();
}

/// Peaks and the external angular impulse from the dense output of every internal step (docs/simulation.md).
class StepMonitor {
 public:
  /// `scale`: the 18 states' physical scales; a sample is above the settling bar when its largest scaled deviation
  /// exceeds `settling_bar`.
  StepMonitor(const ClosedLoop& loop, double t0, const model::StateVector<double>& x0, Eigen::VectorXd scale,
              double settling_bar)
      : loop_(loop), scale_(std::move(scale)), settling_bar_(settling_bar) {
    const ActuatorLimits& limits = loop.limits();
    limit_.fill(std::numeric_limits<double>::infinity());
    for (int i = 0; i < kInputSignals; ++i) {
      const std::optional<double>& l = i < 6 ? limits.dipole_Am2 : limits.torque_Nm;
      if (l) limit_[static_cast<std::size_t>(i)] = *l;
    }
    if (limits.wheel_speed_rad_s && loop.model().parameters().wheel_stores_momentum) {
      limit_[kInputSignals] = limit_[kInputSignals + 1] = *limits.wheel_speed_rad_s;
    }
    last_ = sample(t0, x0);
    for (int s = 0; s < kLimited; ++s) {
      peak_demand_[s] = {last_.demand[static_cast<std::size_t>(s)], t0};
      if (last_.demand[static_cast<std::size_t>(s)] > limit_[static_cast<std::size_t>(s)]) first_beyond_[s] = t0;
    }
    track_settling(last_);
    for (int s = 0; s < kSignals; ++s) peak_[s] = {last_.value[s], t0};
    samples_ = 1;
  }

  void observe(const DenseStep& step) {
    // Five samples: the previous step's end and four new ones (Boole's rule needs the five equally spaced).
    std::array<Sample, 5> at;
    at[0] = last_;
    const double a = step.start(), h = step.end() - step.start();
    for (int j = 1; j <= 4; ++j) {
      const double t = j == 4 ? step.end() : a + h * j / 4.0;
      step.state(t, x_);
      at[static_cast<std::size_t>(j)] = sample(t, x_);
    }
    impulse_ +=
        h / 90.0 *
        (7.0 * at[0].torque + 32.0 * at[1].torque + 12.0 * at[2].torque + 32.0 * at[3].torque + 7.0 * at[4].torque);
    for (const Sample& s : at) update(s);
    for (int j = 1; j <= 4; ++j) {
      track_settling(at[static_cast<std::size_t>(j)]);
      track_limits(at[static_cast<std::size_t>(j - 1)], at[static_cast<std::size_t>(j)]);
    }
    // A signal whose running peak now sits on one of this step's samples: evaluate the vertex of the parabola through
    // that sample and its neighbours (at an end of the step, the three nearest samples), if the vertex lies in the
    // step. The error is then the dense output's, not the sample spacing². A peak in the previous step was refined
    // there; one in the next step will be.
    std::array<double, kSignals * 5> vertices{};
    int vertex_count = 0;
    for (int s = 0; s < kSignals; ++s) {
      for (int j = 0; j <= 4; ++j) {
        if (peak_[s].time_s != at[static_cast<std::size_t>(j)].t) continue;
        const int c = std::clamp(j, 1, 3);  // the middle of the three samples used
        const double left = at[c - 1].value[s], mid = at[c].value[s], right = at[c + 1].value[s];
        const double curvature = left - 2.0 * mid + right;
        if (!(curvature < 0.0)) continue;  // no maximum there (or flat: a saturated signal; the sample is the peak)
        const double vertex = at[c].t + 0.5 * (left - right) / curvature * h / 4.0;
        if (vertex > a && vertex < step.end()) vertices[static_cast<std::size_t>(vertex_count++)] = vertex;
      }
    }
    for (int v = 0; v < vertex_count; ++v) {
      step.state(vertices[static_cast<std::size_t>(v)], x_);
      update(sample(vertices[static_cast<std::size_t>(v)], x_));
    }
    last_ = at[4];
  }

  [[nodiscard]] Peaks peaks() const {
    Peaks p;
    for (int i = 0; i < kInputSignals; ++i) p.input[static_cast<std::size_t>(i)] = peak_[i];
    for (int i = 0; i < kDeviationSignals; ++i) p.deviation[static_cast<std::size_t>(i)] = peak_[kInputSignals + i];
    p.wheel_momentum = {peak_[kSignals - 2], peak_[kSignals - 1]};
    p.samples = samples_;
    return p;
  }
  [[nodiscard]] const Eigen::Vector3d& impulse() const { return impulse_; }
  /// Every limited actuator's use of its limit.
  [[nodiscard]] std::vector<LimitUse> limit_use() const {
    std::vector<LimitUse> out;
    for (int s = 0; s < kLimited; ++s) {
      const double limit = limit_[static_cast<std::size_t>(s)];
      if (!std::isfinite(limit)) continue;
      LimitUse use;
      use.actuator = s < kInputSignals ? model::input_name(s) : s == kInputSignals ? "RW-3 A speed" : "RW-3 B speed";
      use.unit = s < 6 ? "A·m²" : s < kInputSignals ? "N·m" : "rad/s";
      use.limit = limit;
      use.peak_demand = peak_demand_[s];
      use.time_beyond_s = time_beyond_[s];
      use.first_beyond_s = first_beyond_[s];
      out.push_back(use);
    }
    return out;
  }
  /// The time of the first sample after the last one above the bar; unset while the latest sample is above it.
  [[nodiscard]] std::optional<double> settling_time() const {
    return last_sample_above_ ? std::nullopt : std::optional<double>(settled_since_);
  }

 private:
  struct Sample {
    double t = 0.0;
    double scaled_deviation = 0.0;  ///< max_i |Δx_i| / scale_i
    std::array<double, kSignals> value{};
    std::array<double, kLimited> demand{};             ///< |u0 − K Δx| before the clamp, then |δ̇3| and |ε̇3|
    Eigen::Vector3d torque = Eigen::Vector3d::Zero();  ///< external torque (global), for the impulse
  };

  Sample sample(double t, const Eigen::VectorXd& x_dynamic) {
    const model::StateVector<double> x = x_dynamic;
    const model::InputVector<double> u = loop_.input<double>(t, x);
    const Eigen::Matrix<double, linear::kPaperStates, 1> dx = loop_.deviation<double>(t, x);
    const Eigen::Vector2d h = loop_.model().wheel_momenta_Nms(x);
    Sample s;
    s.t = t;
    for (int i = 0; i < kInputSignals; ++i) s.value[static_cast<std::size_t>(i)] = std::abs(u(i));
    for (int i = 0; i < kDeviationSignals; ++i) {
      s.value[static_cast<std::size_t>(kInputSignals + i)] = std::abs(dx(i));
      s.scaled_deviation = std::max(s.scaled_deviation, std::abs(dx(i)) / scale_(i));
    }
    s.value[kSignals - 2] = std::abs(h(0));
    s.value[kSignals - 1] = std::abs(h(1));
    if (any_limit()) {
      const model::InputVector<double> demand = loop_.demand(t, x);
      for (int i = 0; i < kInputSignals; ++i) s.demand[static_cast<std::size_t>(i)] = std::abs(demand(i));
      s.demand[kInputSignals] = std::abs(x(model::kNumCoordinates + model::kDelta3));
      s.demand[kInputSignals + 1] = std::abs(x(model::kNumCoordinates + model::kEpsilon3));
    }
    s.torque = loop_.model().external_torque_Nm(x, u);
    ++samples_;
    return s;
  }

  void update(const Sample& s) {
    for (int i = 0; i < kSignals; ++i) {
      if (s.value[static_cast<std::size_t>(i)] > peak_[i].value) peak_[i] = {s.value[static_cast<std::size_t>(i)], s.t};
    }
  }

  [[nodiscard]] bool any_limit() const {
    return std::any_of(limit_.begin(), limit_.end(), [](double l) { return std::isfinite(l); });
  }

  /// Time beyond each limit over [a.t, b.t]: the interval counts in full when both ends are beyond, half when one is.
  void track_limits(const Sample& a, const Sample& b) {
    for (int s = 0; s < kLimited; ++s) {
      const auto i = static_cast<std::size_t>(s);
      if (!std::isfinite(limit_[i])) continue;
      const bool was = a.demand[i] > limit_[i], is = b.demand[i] > limit_[i];
      time_beyond_[s] += 0.5 * (b.t - a.t) * ((was ? 1.0 : 0.0) + (is ? 1.0 : 0.0));
      if (is && !first_beyond_[s]) first_beyond_[s] = b.t;
      if (b.demand[i] > peak_demand_[s].value) peak_demand_[s] = {b.demand[i], b.t};
    }
  }

  void track_settling(const Sample& s) {
    if (s.scaled_deviation > settling_bar_) {
      last_sample_above_ = true;
    } else if (last_sample_above_ || samples_ <= 1) {
      last_sample_above_ = false;
      settled_since_ = s.t;
    }
  }

  const ClosedLoop& loop_;
  Eigen::VectorXd scale_;
  double settling_bar_ = 0.0;
  bool last_sample_above_ = false;
  double settled_since_ = 0.0;
  Sample last_;
  std::array<Peak, kSignals> peak_;
  std::array<double, kLimited> limit_{};  // +inf: no limit
  std::array<Peak, kLimited> peak_demand_;
  std::array<double, kLimited> time_beyond_{};
  std::array<std::optional<double>, kLimited> first_beyond_;
  Eigen::Vector3d impulse_ = Eigen::Vector3d::Zero();
  Eigen::VectorXd x_ = Eigen::VectorXd(model::kNumStates);
  long samples_ = 0;
};

/// The linear loop's demand against the coil and motor limits, from its output samples (trapezoidal in the
/// indicator, as the monitor does for the nonlinear loop's dense samples).
std::vector<LimitUse> sampled_limit_use(const std::vector<LimitUse>& nonlinear, const Eigen::MatrixXd& input,
                                        const std::vector<double>& times) {
  std::vector<LimitUse> out;
  for (const LimitUse& limited : nonlinear) {
    int row = -1;
    for (int i = 0; i < model::kNumInputs; ++i) {
      if (limited.actuator == model::input_name(i)) row = i;
    }
    if (row < 0) continue;  // a wheel speed: the linear model has no wheel states
    LimitUse use;
    use.actuator = limited.actuator;
    use.unit = limited.unit;
    use.limit = limited.limit;
    for (std::size_t k = 0; k < times.size(); ++k) {
      const double demand = std::abs(input(row, static_cast<Eigen::Index>(k)));
      if (demand > use.peak_demand.value) use.peak_demand = {demand, times[k]};
      const bool is = demand > use.limit;
      if (is && !use.first_beyond_s) use.first_beyond_s = times[k];
      if (k > 0) {
        const bool was = std::abs(input(row, static_cast<Eigen::Index>(k - 1))) > use.limit;
        use.time_beyond_s += 0.5 * (times[k] - times[k - 1]) * ((was ? 1.0 : 0.0) + (is ? 1.0 : 0.0));
      }
    }
    out.push_back(use);
  }
  return out;
}

void validate(const SimulationOptions& o) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(o.horizon_s) || !positive(o.output_interval_s)) {
    throw std::invalid_argument(
        fmt::format("simulate_closed_loop: horizon_s ({}) and output_interval_s ({}) must be "
                    "finite and > 0",
                    o.horizon_s, o.output_interval_s));
  }
  if (!(std::isfinite(o.initial_output_interval_s) && o.initial_output_interval_s >= 0.0) ||
      !(std::isfinite(o.initial_output_until_s) && o.initial_output_until_s >= 0.0)) {
    throw std::invalid_argument("simulate_closed_loop: the initial output grid must be finite and >= 0 (0: off)");
  }
  if (!o.initial.values.allFinite())
    throw std::invalid_argument("simulate_closed_loop: the initial deviation is not finite");
  if (!positive(o.bounds.radius_fraction) || !positive(o.bounds.angle_rad) || !positive(o.bounds.rate_per_s)) {
    throw std::invalid_argument("simulate_closed_loop: the divergence bounds must be finite and > 0");
  }
  if (!(o.convergence_fraction > 0.0 && o.convergence_fraction <= 1.0)) {
    throw std::invalid_argument("simulate_closed_loop: convergence_fraction must lie in (0, 1]");
  }
  if (!(o.settling_fraction > 0.0 && o.settling_fraction <= 1.0)) {
    throw std::invalid_argument("simulate_closed_loop: settling_fraction must lie in (0, 1]");
  }
}

/// Refuses a start that already lies on or beyond a divergence bound (or a wheel rate beyond any wheel's), naming it.
void require_inside_bounds(const InitialDeviation& start, const DivergenceBounds& bounds, double r0) {
  const auto bound = initial_deviation_bounds(bounds, r0);
  for (int i = 0; i < kInitialDeviations; ++i) {
    if (!(std::abs(start.values(i)) < bound(i))) {
      throw std::invalid_argument(fmt::format(
          "simulate_closed_loop: the initial deviation {} = {:g} {} is at or beyond its bound ±{:g} {}; start inside "
          "the bound or widen it",
          initial_deviation_names()[static_cast<std::size_t>(i)], start.values(i), initial_deviation_unit(i), bound(i),
          initial_deviation_unit(i)));
    }
  }
}

}  // namespace

double Peaks::max_dipole_Am2() const {
  double peak = 0.0;
  for (int i = 0; i < 6; ++i) peak = std::max(peak, input[static_cast<std::size_t>(i)].value);
  return peak;
}

double Peaks::max_torque_Nm() const {
  double peak = 0.0;
  for (int i = 6; i < model::kNumInputs; ++i) peak = std::max(peak, input[static_cast<std::size_t>(i)].value);
  return peak;
}

IntegratorOptions closed_loop_integrator_defaults() {
  IntegratorOptions o;
  o.method = Method::kBdf;
  o.nonlinear_solver = NonlinearSolver::kNewton;
  o.jacobian = JacobianSource::kExact;
  o.relative_tolerance = 1e-10;
  o.max_steps = 100'000;
  return o;
}

const char* to_string(Verdict verdict) {
  switch (verdict) {
    case Verdict::kConverged:
      return "converged";
    case Verdict::kDiverged:
      return "diverged";
    case Verdict::kUnstableEquilibrium:
      return "unstable_equilibrium";
    case Verdict::kNotSettled:
      return "not_settled";
    case Verdict::kStepLimit:
      return "step_limit";
    case Verdict::kTimeLimit:
      return "time_limit";
    case Verdict::kSolverFailure:
      return "solver_failure";
  }
  return "unknown";
}

VerdictClass classify(Verdict verdict) {
  switch (verdict) {
    case Verdict::kConverged:
      return VerdictClass::kPass;
    case Verdict::kDiverged:
    case Verdict::kUnstableEquilibrium:
      return VerdictClass::kFail;
    case Verdict::kNotSettled:
    case Verdict::kStepLimit:
    case Verdict::kTimeLimit:
    case Verdict::kSolverFailure:
      return VerdictClass::kUnresolved;
  }
  return VerdictClass::kUnresolved;
}

const char* to_string(VerdictClass verdict_class) {
  switch (verdict_class) {
    case VerdictClass::kPass:
      return "pass";
    case VerdictClass::kFail:
      return "fail";
    case VerdictClass::kUnresolved:
      return "unresolved";
  }
  return "unknown";
}

OdeSystem closed_loop_system(const ClosedLoop& loop) {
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

Eigen::VectorXd closed_loop_state_scales(const model::SteadySpin& trim) {
  const linear::PhysicalScales scales = linear::physical_scales(trim);
  Eigen::VectorXd scale(model::kNumStates);
  const auto index = linear::paper_state_indices();
  for (int i = 0; i < linear::kPaperStates; ++i) scale(index[i]) = scales.state(i);
  const double wheel_rate = std::max(std::abs(trim.wheel_rate_rad_s), std::abs(trim.spin_rate_rad_s));
  scale(model::kDelta3) = scale(model::kEpsilon3) = 1.0;
  scale(model::kNumCoordinates + model::kDelta3) = scale(model::kNumCoordinates + model::kEpsilon3) = wheel_rate;
  return scale;
}

std::vector<double> closed_loop_output_times(const SimulationOptions& options) {
  validate(options);
  if (!options.output_times_s.empty()) {
    const std::vector<double>& t = options.output_times_s;
    require_output_count(static_cast<double>(t.size()), "the explicit output times");
    if (t.size() < 2 || t.front() != 0.0 || t.back() != options.horizon_s) {
      throw std::invalid_argument(
          fmt::format("simulate_closed_loop: explicit output times must run from 0 to the "
                      "horizon {:g} s, at least two of them (given {} from {:g} to {:g} s)",
                      options.horizon_s, t.size(), t.front(), t.back()));
    }
    for (std::size_t i = 1; i < t.size(); ++i) {
      if (!(std::isfinite(t[i]) && t[i] > t[i - 1])) {
        throw std::invalid_argument(
            fmt::format("simulate_closed_loop: explicit output times must be finite and "
                        "strictly increasing; entry {} ({:g}) follows {:g}",
                        i, t[i], t[i - 1]));
      }
    }
    return t;
  }
  const double fine_until = options.initial_output_interval_s > 0
                                ? std::min(std::max(options.initial_output_until_s, 0.0), options.horizon_s)
                                : 0.0;
  // Count in floating point first: a tiny interval or a huge horizon must be refused, not overflow a long.
  const double fine = fine_until > 0 ? std::ceil(fine_until / options.initial_output_interval_s - 1e-9) : 0.0;
  const double coarse = std::ceil((options.horizon_s - fine_until) / options.output_interval_s - 1e-9);
  require_output_count(fine + coarse + 1,
                       fmt::format("horizon_s {:g} s, output_interval_s {:g} s, initial_output_interval_s {:g} s until "
                                   "{:g} s",
                                   options.horizon_s, options.output_interval_s, options.initial_output_interval_s,
                                   options.initial_output_until_s));
  std::vector<double> times;
  times.reserve(static_cast<std::size_t>(fine + coarse + 1));
  for (long k = 0; k < static_cast<long>(fine); ++k) {
    times.push_back(static_cast<double>(k) * options.initial_output_interval_s);
  }
  for (long k = 0; k <= static_cast<long>(coarse); ++k) {
    times.push_back(std::min(fine_until + static_cast<double>(k) * options.output_interval_s, options.horizon_s));
  }
  // Two grid points closer than rounding (the fine grid's last and the coarse grid's first) would not be increasing.
  times.erase(std::unique(times.begin(), times.end(), [](double a, double b) { return !(b > a); }), times.end());
  return times;
}

SimulationResult simulate_closed_loop(const ClosedLoop& loop, const linear::Linearization& linearization,
                                      const SimulationOptions& options) {
  validate(options);
  SimulationResult result;
  result.options = options;
  const model::SteadySpin& trim = loop.trim();
  const model::TwoCraftModel& model = loop.model();
  const double r0 = trim.radius_m;
  result.perturbation = seeded_perturbation(trim, options.perturbation);
  result.initial.values = options.initial.values + result.perturbation.values;
  require_inside_bounds(result.initial, options.bounds, r0);

  const std::vector<double> times = closed_loop_output_times(options);
  const model::StateVector<double> x0 = initial_state(trim, result.initial);
  const Eigen::VectorXd scale = linear::physical_scales(trim).state;
  const double initial_scaled = max_scaled(result.initial.paper_states(), scale);
  StepMonitor monitor(loop, times.front(), x0, scale, options.settling_fraction * initial_scaled);

  OdeSystem system = closed_loop_system(loop);
  // Divergence bounds as smooth roots g = bound² − Δ² on the nine DOFs and their rates.
  const Eigen::Matrix<double, kWatched, 1> bound = watched_bounds(options.bounds, r0);
  system.root_count = kWatched;
  system.roots = [&loop, bound](double t, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> g) {
    const auto dx = loop.deviation<double>(t, model::StateVector<double>(x));
    g = bound.cwiseProduct(bound) - dx.cwiseProduct(dx);
  };
  system.step_observer = [&monitor](const DenseStep& step) { monitor.observe(step); };

  IntegratorOptions integrator = options.integrator;
  integrator.root_action = RootAction::kStop;
  if (integrator.absolute_tolerance.size() != model::kNumStates) {
    integrator.absolute_tolerance = absolute_tolerances(trim, integrator.relative_tolerance);
  }

  const auto start = Clock::now();
  const IntegrationResult run = integrate(system, x0, times, integrator);
  result.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  result.statistics = run.statistics;
  result.times_s = run.times;
  result.nonlinear_state = run.states;
  result.peaks = monitor.peaks();
  result.limit_use = monitor.limit_use();

  const auto k = static_cast<Eigen::Index>(run.times.size());
  result.nonlinear_deviation.resize(linear::kPaperStates, k);
  result.nonlinear_input.resize(model::kNumInputs, k);
  result.wheel_momenta_Nms.resize(2, k);
  for (Eigen::Index j = 0; j < k; ++j) {
    const model::StateVector<double> x = run.states.col(j);
    const double t = run.times[static_cast<std::size_t>(j)];
    result.nonlinear_deviation.col(j) = loop.deviation(t, x);
    result.nonlinear_input.col(j) = loop.input(t, x);
    result.wheel_momenta_Nms.col(j) = model.wheel_momenta_Nms(x);
  }

  // Angular momentum: what the run started and ended with, and what came from outside (RW-1/2 reactions).
  const model::StateVector<double> final_state = run.final_state;
  result.final_time_s = run.final_time;
  result.final_state = final_state;
  result.final_wheel_momenta_Nms = model.wheel_momenta_Nms(final_state);
  result.final_deviation = loop.deviation(run.final_time, final_state);
  AngularMomentumBudget& budget = result.angular_momentum;
  budget.initial_Nms = model.total_angular_momentum<double>(x0);
  budget.final_Nms = model.total_angular_momentum<double>(final_state);
  budget.external_impulse_Nms = monitor.impulse();
  budget.residual_Nms = (budget.final_Nms - budget.initial_Nms - budget.external_impulse_Nms).norm();
  budget.scale_Nms = 2.0 * model.parameters().craft_a.total_mass_kg() * r0 * r0 * std::abs(trim.spin_rate_rad_s);

  result.predicted_wheel_momenta = predict_final_wheel_momenta(loop, linearization, result.initial);
  result.predicted_equilibrium = equilibrium_stability(loop, result.predicted_wheel_momenta.each_Nms);

  // The verdict.
  Outcome& outcome = result.outcome;
  outcome.initial_scaled_deviation = initial_scaled;
  if (run.status == IntegrationStatus::kSuccess) outcome.settling_time_s = monitor.settling_time();
  outcome.final_scaled_deviation = max_scaled(result.final_deviation, scale);
  if (run.status == IntegrationStatus::kRootFound) {
    outcome.verdict = Verdict::kDiverged;
    const RootEvent& event = run.root_events.front();
    outcome.diverged_at_s = event.time;
    for (int i = 0; i < kWatched; ++i) {
      if (event.directions[static_cast<std::size_t>(i)] != 0) {
        outcome.first_failing_dof = linear::paper_state_name(i);
        break;
      }
    }
  } else if (run.status == IntegrationStatus::kFailed) {
    outcome.verdict = run.flag_name == "CV_TOO_MUCH_WORK"  ? Verdict::kStepLimit
                      : run.flag_name == "WALL_TIME_LIMIT" ? Verdict::kTimeLimit
                                                           : Verdict::kSolverFailure;
    outcome.solver_flag = run.flag_name;
    // The integrator's advice names its own fields; say instead which scenario key or option sets them.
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
  } else {
    result.final_equilibrium = equilibrium_stability(loop, result.final_wheel_momenta_Nms);
    // From the nominal itself (no deviation at all) "converged" means it stayed within convergence_fraction of it.
    const double reference = outcome.initial_scaled_deviation > 0 ? outcome.initial_scaled_deviation : 1.0;
    if (!result.final_equilibrium->stable) {
      outcome.verdict = Verdict::kUnstableEquilibrium;
    } else if (outcome.final_scaled_deviation <= options.convergence_fraction * reference) {
      outcome.verdict = Verdict::kConverged;
    } else {
      outcome.verdict = Verdict::kNotSettled;
    }
  }

  if (options.linear && k > 0) {
    const Eigen::MatrixXd Acl = linearization.A - linearization.B * loop.gain();
    result.linear_deviation = initial_response(Acl, result.initial.paper_states(), run.times);
    result.linear_input = (-loop.gain() * result.linear_deviation).colwise() + trim.input();
    result.linear_limit_use = sampled_limit_use(result.limit_use, result.linear_input, run.times);
  }
  return result;
}

}  // namespace emff::sim
