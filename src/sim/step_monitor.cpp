#include "step_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace emff::sim::detail {

StepMonitor::StepMonitor(const ClosedLoopPlant& plant, const std::vector<DivergenceBound>& limits, double t0,
                         const Eigen::VectorXd& x0, double settling_bar)
    : plant_(plant), deviation_limits_(limits), settling_bar_(settling_bar) {
  const auto& inputs = plant.input_channels();
  const auto& wheels = plant.wheel_channels();
  inputs_ = static_cast<int>(inputs.size());
  deviations_ = plant.deviation_size();
  wheels_ = static_cast<int>(wheels.size());
  bounds_ = static_cast<int>(limits.size());
  signals_ = inputs_ + deviations_ + wheels_ + bounds_;
  limited_ = inputs_ + wheels_;  // the actuators' demands, then the wheels' speeds
  limit_.assign(static_cast<std::size_t>(limited_), std::numeric_limits<double>::infinity());
  for (int i = 0; i < inputs_; ++i) {
    if (inputs[static_cast<std::size_t>(i)].limit)
      limit_[static_cast<std::size_t>(i)] = *inputs[static_cast<std::size_t>(i)].limit;
  }
  for (int k = 0; k < wheels_; ++k) {
    const auto& limit = wheels[static_cast<std::size_t>(k)].speed_limit_rad_s;
    if (limit) limit_[static_cast<std::size_t>(inputs_ + k)] = *limit;
  }
  any_limit_ = std::any_of(limit_.begin(), limit_.end(), [](double l) { return std::isfinite(l); });
  any_input_limit_ =
      std::any_of(inputs.begin(), inputs.end(), [](const InputChannel& c) { return c.limit.has_value(); });
  x_.resize(plant.state_size());
  u_.resize(inputs_);
  z_.resize(deviations_);
  h_.resize(wheels_);
  demand_.resize(inputs_);
  speeds_.resize(wheels_);
  view_.resize(plant.bound_view_size());
  limit_first_.assign(static_cast<std::size_t>(bounds_), std::nullopt);
  limit_duration_.assign(static_cast<std::size_t>(bounds_), 0.0);
  limit_beyond_now_.assign(static_cast<std::size_t>(bounds_), 0);
  auto make = [this] {
    Sample s;
    s.value = Eigen::VectorXd::Zero(signals_);
    s.demand = Eigen::VectorXd::Zero(limited_);
    return s;
  };
  at_.assign(5, make());
  peak_value_.resize(signals_);
  peak_time_.resize(signals_);
  peak_demand_.resize(static_cast<std::size_t>(limited_));
  time_beyond_.assign(static_cast<std::size_t>(limited_), 0.0);
  first_beyond_.assign(static_cast<std::size_t>(limited_), std::nullopt);
  vertices_.reserve(static_cast<std::size_t>(5 * signals_));

  Sample& first = at_[4];  // where the next step's first sample is taken from
  sample(t0, x0, first);
  for (int s = 0; s < limited_; ++s) {
    const auto i = static_cast<std::size_t>(s);
    peak_demand_[i] = {first.demand(s), t0};
    if (first.demand(s) > limit_[i]) first_beyond_[i] = t0;
  }
  track_settling(first);
  for (int k = 0; k < bounds_; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (first.value(signals_ - bounds_ + k) > deviation_limits_[i].limit) {
      limit_first_[i] = t0;
      limit_beyond_now_[i] = 1;
    }
  }
  peak_value_ = first.value.array();
  peak_time_.setConstant(t0);
  samples_ = 1;
}

void StepMonitor::observe(const DenseStep& step) {
  // Five samples: the previous step's end and four new ones (Boole's rule needs the five equally spaced).
  std::swap(at_[0], at_[4]);  // the previous step's end (storage swapped, not copied)
  const double a = step.start(), h = step.end() - step.start();
  for (int j = 1; j <= 4; ++j) {
    const double t = j == 4 ? step.end() : a + h * j / 4.0;
    step.state(t, x_);
    sample(t, x_, at_[static_cast<std::size_t>(j)]);
  }
  impulse_ +=
      h / 90.0 *
      (7.0 * at_[0].torque + 32.0 * at_[1].torque + 12.0 * at_[2].torque + 32.0 * at_[3].torque + 7.0 * at_[4].torque);
  for (int j = 1; j <= 4; ++j) update(at_[static_cast<std::size_t>(j)]);  // at_[0] was counted with its own step
  for (int j = 1; j <= 4; ++j) {
    track_settling(at_[static_cast<std::size_t>(j)]);
    if (any_limit_) track_limits(at_[static_cast<std::size_t>(j - 1)], at_[static_cast<std::size_t>(j)]);
    if (bounds_ > 0) track_deviation_limits(at_[static_cast<std::size_t>(j - 1)], at_[static_cast<std::size_t>(j)]);
  }
  // A signal whose running peak now sits on one of this step's samples: evaluate the vertex of the parabola through
  // that sample and its neighbours (at an end of the step, the three nearest samples), if the vertex lies in the
  // step. The error is then the dense output's, not the sample spacing². A peak in the previous step was refined
  // there; one in the next step will be.
  vertices_.clear();
  for (int s = 0; s < signals_; ++s) {
    for (int j = 0; j <= 4; ++j) {
      if (peak_time_(s) != at_[static_cast<std::size_t>(j)].t) continue;
      const auto c = static_cast<std::size_t>(std::clamp(j, 1, 3));  // the middle of the three samples used
      const double left = at_[c - 1].value(s), mid = at_[c].value(s), right = at_[c + 1].value(s);
      const double curvature = left - 2.0 * mid + right;
      if (!(curvature < 0.0)) continue;  // no maximum there (or flat: a saturated signal; the sample is the peak)
      const double vertex = at_[c].t + 0.5 * (left - right) / curvature * h / 4.0;
      if (vertex > a && vertex < step.end()) vertices_.push_back(vertex);
    }
  }
  Sample& scratch = at_[0];  // at_[0] is done with: reuse its storage for the vertices
  for (const double vertex : vertices_) {
    step.state(vertex, x_);
    sample(vertex, x_, scratch);
    update(scratch);
  }
}

Peaks StepMonitor::peaks() const {
  Peaks p;
  auto peak = [this](int s) { return Peak{peak_value_(s), peak_time_(s)}; };
  for (int s = 0; s < inputs_; ++s) p.inputs.push_back(peak(s));
  for (int s = inputs_; s < inputs_ + deviations_; ++s) p.deviations.push_back(peak(s));
  for (int s = inputs_ + deviations_; s < signals_ - bounds_; ++s) p.wheel_momenta.push_back(peak(s));
  p.samples = samples_;
  const auto& channels = plant_.input_channels();
  for (int i = 0; i < inputs_; ++i) {
    const double value = p.inputs[static_cast<std::size_t>(i)].value;
    double& largest =
        channels[static_cast<std::size_t>(i)].kind == ActuatorKind::kDipole ? p.max_dipole_Am2 : p.max_torque_Nm;
    largest = std::max(largest, value);
  }
  return p;
}

std::vector<LimitUse> StepMonitor::limit_use() const {
  std::vector<LimitUse> out;
  const auto& inputs = plant_.input_channels();
  const auto& wheels = plant_.wheel_channels();
  for (int s = 0; s < limited_; ++s) {
    const auto i = static_cast<std::size_t>(s);
    if (!std::isfinite(limit_[i])) continue;
    LimitUse use;
    if (s < inputs_) {
      use.actuator = inputs[i].name;
      use.unit = inputs[i].unit();
    } else {
      use.actuator = wheels[static_cast<std::size_t>(s - inputs_)].label + " speed";
      use.unit = "rad/s";
    }
    use.limit = limit_[i];
    use.peak_demand = peak_demand_[i];
    use.time_beyond_s = time_beyond_[i];
    use.first_beyond_s = first_beyond_[i];
    out.push_back(use);
  }
  return out;
}

std::vector<LimitExceeded> StepMonitor::limits_exceeded() const {
  std::vector<LimitExceeded> out;
  for (int k = 0; k < bounds_; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (!limit_first_[i]) continue;
    const DivergenceBound& b = deviation_limits_[i];
    const int s = signals_ - bounds_ + k;
    out.push_back({b.name,
                   b.kind,
                   b.unit,
                   b.limit,
                   {peak_value_(s), peak_time_(s)},
                   *limit_first_[i],
                   limit_duration_[i],
                   limit_beyond_now_[i] != 0});
  }
  return out;
}

void StepMonitor::sample(double t, const Eigen::VectorXd& x, Sample& s) {
  // One chart evaluation per sample: the demand and the applied input follow from z.
  plant_.deviation(t, x, z_);
  plant_.demand_of_deviation(z_, demand_);
  u_ = demand_;
  if (any_input_limit_) plant_.clamp_at_limits(u_);
  plant_.wheel_momenta(x, h_);
  s.t = t;
  s.value.head(inputs_) = u_.cwiseAbs();
  s.value.segment(inputs_, deviations_) = z_.cwiseAbs();
  s.value.segment(inputs_ + deviations_, wheels_) = h_.cwiseAbs();
  if (bounds_ > 0) {
    if (z_.allFinite()) {
      plant_.bound_view(z_, view_);
      for (int k = 0; k < bounds_; ++k) {
        s.value(signals_ - bounds_ + k) = bound_norm(deviation_limits_[static_cast<std::size_t>(k)], view_);
      }
    } else {
      s.value.tail(bounds_).setConstant(std::numeric_limits<double>::infinity());  // outside the chart
    }
  }
  s.scaled_deviation = plant_.scaled_deviation(z_);
  if (any_limit_) {
    plant_.wheel_speeds(x, speeds_);
    s.demand.head(inputs_) = demand_.cwiseAbs();
    s.demand.tail(wheels_) = speeds_.cwiseAbs();
  }
  s.torque = plant_.external_torque(x, u_);
  ++samples_;
}

void StepMonitor::update(const Sample& s) {
  for (int i = 0; i < signals_; ++i) {
    if (s.value(i) > peak_value_(i)) {  // strictly larger (a NaN never is)
      peak_value_(i) = s.value(i);
      peak_time_(i) = s.t;
    }
  }
}

/// Time beyond each limit over [a.t, b.t]: the interval counts in full when both ends are beyond, half when one is.
void StepMonitor::track_limits(const Sample& a, const Sample& b) {
  for (int s = 0; s < limited_; ++s) {
    const auto i = static_cast<std::size_t>(s);
    if (!std::isfinite(limit_[i])) continue;
    const bool was = a.demand(s) > limit_[i], is = b.demand(s) > limit_[i];
    time_beyond_[i] += 0.5 * (b.t - a.t) * ((was ? 1.0 : 0.0) + (is ? 1.0 : 0.0));
    if (is && !first_beyond_[i]) first_beyond_[i] = b.t;
    if (b.demand(s) > peak_demand_[i].value) peak_demand_[i] = {b.demand(s), b.t};
  }
}

/// Time beyond each deviation limit over [a.t, b.t], as track_limits counts an actuator's.
void StepMonitor::track_deviation_limits(const Sample& a, const Sample& b) {
  for (int k = 0; k < bounds_; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const int s = signals_ - bounds_ + k;
    const double limit = deviation_limits_[i].limit;
    const bool was = a.value(s) > limit, is = b.value(s) > limit;
    limit_duration_[i] += 0.5 * (b.t - a.t) * ((was ? 1.0 : 0.0) + (is ? 1.0 : 0.0));
    if (is && !limit_first_[i]) limit_first_[i] = b.t;
    limit_beyond_now_[i] = is ? 1 : 0;
  }
}

void StepMonitor::track_settling(const Sample& s) {
  if (!(s.scaled_deviation <= settling_bar_)) {  // a sample outside the chart (NaN) is not settled
    last_sample_above_ = true;
  } else if (last_sample_above_ || samples_ <= 1) {
    last_sample_above_ = false;
    settled_since_ = s.t;
  }
}

}  // namespace emff::sim::detail
