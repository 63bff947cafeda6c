#pragma once
// What a closed-loop run reads off the dense output of every internal step: the peaks of every input, deviation and
// wheel momentum, the settling time, each limited actuator's use of its limit, each deviation limit's excess, and
// the impulse of the external torque (Boole's rule on five equally spaced samples per step). Internal to
// run_closed_loop.
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "emff/sim/closed_loop_run.hpp"

namespace emff::sim::detail {

class StepMonitor {
 public:
  /// `settling_bar`: a sample is above it when the plant's scaled deviation exceeds it.
  /// `limits`: the deviation limits whose excess is tracked (ClosedLoopPlant::deviation_limits); they must outlive
  /// the monitor.
  StepMonitor(const ClosedLoopPlant& plant, const std::vector<DivergenceBound>& limits, double t0,
              const Eigen::VectorXd& x0, double settling_bar);

  void observe(const DenseStep& step);

  [[nodiscard]] Peaks peaks() const;
  [[nodiscard]] const Eigen::Vector3d& impulse() const { return impulse_; }
  /// Every limited actuator's use of its limit: the coils and motors, then the wheels' speeds.
  [[nodiscard]] std::vector<LimitUse> limit_use() const;
  /// The deviation limits exceeded so far, in the order given.
  [[nodiscard]] std::vector<LimitExceeded> limits_exceeded() const;
  /// The time of the first sample after the last one above the bar; unset while the latest sample is above it.
  [[nodiscard]] std::optional<double> settling_time() const {
    return last_sample_above_ ? std::nullopt : std::optional<double>(settled_since_);
  }

 private:
  struct Sample {
    double t = 0.0;
    double scaled_deviation = 0.0;
    Eigen::VectorXd value;   ///< |u_i|, then |z_i|, then |h_k|, then each deviation limit's |w|
    Eigen::VectorXd demand;  ///< |u0 − K z| before the clamp, then the wheels' |speed| (only with limits)
    Eigen::Vector3d torque = Eigen::Vector3d::Zero();  ///< external torque, for the impulse
  };

  void sample(double t, const Eigen::VectorXd& x, Sample& s);
  void update(const Sample& s);
  void track_limits(const Sample& a, const Sample& b);
  void track_settling(const Sample& s);
  void track_deviation_limits(const Sample& a, const Sample& b);

  const ClosedLoopPlant& plant_;
  const std::vector<DivergenceBound>& deviation_limits_;
  int inputs_ = 0, deviations_ = 0, wheels_ = 0, bounds_ = 0, signals_ = 0, limited_ = 0;
  double settling_bar_ = 0.0;
  bool any_limit_ = false;        // any coil, motor or wheel speed limit
  bool any_input_limit_ = false;  // any coil or motor limit: the applied input is clamped
  bool last_sample_above_ = false;
  double settled_since_ = 0.0;
  std::vector<Sample> at_;  // the five samples of a step; at_[4] ends it (and, before the first, is the start)
  Eigen::ArrayXd peak_value_, peak_time_;  // each signal's running peak and its time
  std::vector<double> limit_;              // +inf: no limit
  std::vector<Peak> peak_demand_;
  std::vector<double> time_beyond_;
  std::vector<std::optional<double>> first_beyond_;
  std::vector<double> vertices_;
  Eigen::Vector3d impulse_ = Eigen::Vector3d::Zero();
  // Each deviation limit: when first beyond, for how long, and whether the latest sample is.
  std::vector<std::optional<double>> limit_first_;
  std::vector<double> limit_duration_;
  std::vector<char> limit_beyond_now_;
  // Scratch, sized once: the monitor allocates nothing per step.
  Eigen::VectorXd x_, u_, z_, h_, demand_, speeds_, view_;
  long samples_ = 0;
};

}  // namespace emff::sim::detail
