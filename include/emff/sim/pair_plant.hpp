#pragma once
/// The paper's pair behind the closed-loop engine's interface (sim/closed_loop_plant.hpp): the two-craft model in the
/// paper's coordinates under the paper's law (PairClosedLoop), its 18-state linearization and design.
///
/// - state: the model's 22, x = [q; q̇] with the RW-3 angles and rates;
/// - deviation: the paper's 18 states Δx (linear::paper_state_name);
/// - start: the 20 initial deviations (sim::initial_deviation_names: the 18 and the two RW-3 rates); its start axes are
///   those 20 names and `expansion_percent` (Δr in percent of r0, the paper's radial offset);
/// - craft "A" and "B"; wheels "A" and "B" (each craft's RW-3);
/// - bounds: one per paper state (|Δr| < f r0, |angle| < angle_rad, |rate| < rate_per_s, |Δṙ| < rate_per_s r0);
/// - the equilibrium a run ends on: the steady spin with the RW-3 momenta it ended with (sim/pair_equilibrium.hpp),
///   predicted from the start by conservation of angular momentum.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "emff/linear/linearize.hpp"
#include "emff/sim/closed_loop_plant.hpp"
#include "emff/sim/pair_closed_loop.hpp"

namespace emff::sim {

/// The natural magnitude of each of the 22 model states (r0, 1 rad, r0 |φ̇0|, |φ̇0|, and for the RW-3 rates the larger
/// of |δ̇3,0| and |φ̇0|): the run's absolute tolerances are rtol times these.
Eigen::VectorXd pair_state_scales(const model::SteadySpin& trim);

/// The pair's closed loop as an ODE for the integrator: ẋ = PairClosedLoop::state_derivative with its exact AutoDiff
/// Jacobian (no root functions, no observer). The loop must outlive the system.
OdeSystem pair_closed_loop_system(const PairClosedLoop& loop);

class PairPlant final : public ClosedLoopPlant {
 public:
  /// `model` is the design model (far field); `near_field_coils` makes the plant's loads those of these coils' exact
  /// fields, the trim, linearization and gain staying the far field's.
  /// `plant_parameters`: the spacecraft the law runs on when they are not the design's (a Monte Carlo sample of the
  /// nominal controller on dispersed spacecraft); the reference, u0 and the gain stay the design's. Such a plant's
  /// final equilibrium is read at the state a run ends on (end_state_stability) and it predicts none.
  PairPlant(const model::TwoCraftModel& model, linear::Linearization linearization, const PairClosedLoop::Gain& gain,
            ActuatorLimits limits = {}, const std::optional<model::CoilGeometry>& near_field_coils = {},
            const std::optional<model::TwoCraftParameters>& plant_parameters = {});

  [[nodiscard]] const PairClosedLoop& loop() const { return loop_; }
  [[nodiscard]] const linear::Linearization& linearization() const { return linearization_; }
  [[nodiscard]] const model::SteadySpin& trim() const { return loop_.trim(); }
  [[nodiscard]] bool plant_differs_from_design() const override { return loop_.plant_differs_from_design(); }

  [[nodiscard]] const PlantDescription& description() const override { return description_; }
  [[nodiscard]] const std::vector<std::string>& craft_names() const override { return craft_names_; }
  [[nodiscard]] const std::vector<InputChannel>& input_channels() const override { return inputs_; }
  [[nodiscard]] const std::vector<WheelChannel>& wheel_channels() const override { return wheels_; }
  [[nodiscard]] const std::vector<std::string>& deviation_names() const override { return deviation_names_; }
  [[nodiscard]] const std::vector<std::string>& deviation_units() const override { return deviation_units_; }
  [[nodiscard]] const std::vector<StartAxis>& start_axes() const override { return start_axes_; }
  [[nodiscard]] std::string start_axis_summary() const override;
  [[nodiscard]] const std::vector<std::string>& start_names() const override { return start_names_; }

  [[nodiscard]] int state_size() const override { return model::kNumStates; }
  [[nodiscard]] Eigen::VectorXd start(const NamedValues& values) const override;
  [[nodiscard]] Eigen::VectorXd expansion(double percent) const override;
  [[nodiscard]] Eigen::VectorXd perturbation(const Perturbation& perturbation) const override;
  [[nodiscard]] Eigen::VectorXd initial_state(const Eigen::VectorXd& start) const override;
  [[nodiscard]] Eigen::VectorXd start_deviation(const Eigen::VectorXd& start) const override;
  [[nodiscard]] Eigen::VectorXd state_scales() const override;

  [[nodiscard]] OdeSystem system() const override;
  void deviation(double time_s, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> z) const override;
  void demand_of_deviation(Eigen::Ref<const Eigen::VectorXd> z, Eigen::Ref<Eigen::VectorXd> u) const override;
  void wheel_momenta(Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> h) const override;
  void wheel_speeds(Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> speeds) const override;
  [[nodiscard]] double scaled_deviation(Eigen::Ref<const Eigen::VectorXd> z) const override;

  [[nodiscard]] std::vector<DivergenceBound> divergence_bounds(const DivergenceBounds& settings) const override;
  [[nodiscard]] std::vector<DivergenceBound> deviation_limits(const DeviationLimits& settings) const override;
  [[nodiscard]] int bound_view_size() const override { return linear::kPaperStates; }
  void bound_view(Eigen::Ref<const Eigen::VectorXd> z, Eigen::Ref<Eigen::VectorXd> view) const override { view = z; }

  [[nodiscard]] Eigen::Vector3d angular_momentum(Eigen::Ref<const Eigen::VectorXd> x) const override;
  [[nodiscard]] Eigen::Vector3d external_torque(Eigen::Ref<const Eigen::VectorXd> x,
                                                Eigen::Ref<const Eigen::VectorXd> u) const override;
  [[nodiscard]] double angular_momentum_scale() const override;

  [[nodiscard]] const Eigen::MatrixXd& linear_closed_loop() const override { return linear_closed_loop_; }
  [[nodiscard]] const Eigen::MatrixXd& deviation_gain() const override { return gain_; }
  [[nodiscard]] const Eigen::VectorXd& nominal_input() const override { return nominal_input_; }

  [[nodiscard]] EquilibriumStability final_equilibrium(double time_s,
                                                       Eigen::Ref<const Eigen::VectorXd> x) const override;
  [[nodiscard]] std::optional<EquilibriumPrediction> predicted_equilibrium(const Eigen::VectorXd& start) const override;

 private:
  PairClosedLoop loop_;
  linear::Linearization linearization_;
  PlantDescription description_;
  std::vector<std::string> craft_names_, deviation_names_, deviation_units_, start_names_;
  std::vector<InputChannel> inputs_;
  std::vector<WheelChannel> wheels_;
  std::vector<StartAxis> start_axes_;
  Eigen::VectorXd deviation_scale_, start_scale_;
  Eigen::MatrixXd linear_closed_loop_, gain_;
  Eigen::VectorXd nominal_input_;
};

}  // namespace emff::sim
