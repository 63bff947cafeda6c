#pragma once
/// N free craft behind the closed-loop engine's interface (sim/closed_loop_plant.hpp; docs/n-craft-control.md §4):
/// the inertial N-craft model under the formation LQR, Δu = −K W z with z the rotating-frame deviation the chart
/// reads off the state, and its actuators' saturation.
///
/// - state: the model's 16N (model::CraftStateLayout);
/// - deviation and start: the chart's coordinates z (model::RotatingFrameChart), named "<craft>.drho_x", ...;
/// - start axes: `expansion_percent` (the array expanded about its centre of mass, replacing every position offset)
///   and per craft `<craft>.offset_{x,y,z}_m` (G axes), `.velocity_{x,y,z}_m_s` (relative to G),
///   `.attitude_{x,y,z}_rad` (a rotation vector, body axes), `.rate_{x,y,z}_rad_s` (body axes) and, for each
///   momentum wheel, `.wheel_rate_<k>_rad_s` (relative to its body);
/// - divergence bounds: the distance of every two craft (a collision below, an escape above a fraction of their
///   nominal distance), and per craft its attitude, body rate and velocity relative to the centre of mass (which
///   internal forces cannot move);
/// - deviation limits (reported): per craft, relative to the centre of mass, its position (a fraction of half the
///   closest nominal separation), attitude, body rate and velocity;
/// - the scaled deviation: the reduced coordinates y = W z over their natural sizes (the centre of mass and the
///   wheel rates nothing depends on left out);
/// - the equilibrium a run ends on: the loop linearized at the final state, in the reduced coordinates.
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "emff/sim/closed_loop_plant.hpp"
#include "emff/sim/designed_formation.hpp"

namespace emff::sim {

class FormationPlant final : public ClosedLoopPlant {
 public:
  /// `craft_names`: one per craft, in the model's order. `near_field_coils`: the plant's loads from these coils'
  /// exact fields (the trim, linearization and design stay the far field's). Throws std::invalid_argument for a
  /// wrong count of names.
  ///
  /// `plant_craft`: the spacecraft the law runs on when they are not the design's (a Monte Carlo sample of the
  /// nominal controller on dispersed spacecraft): the trim, the chart and the gain stay the design's, the dynamics are
  /// these craft's. They must have the design's wheels (a wheel stores momentum where the design's does), or
  /// std::invalid_argument. Such a plant's final equilibrium is linearized in a chart of its own model.
  FormationPlant(std::shared_ptr<const DesignedFormation> design, std::vector<std::string> craft_names,
                 ActuatorLimits limits = {}, const std::optional<model::CoilGeometry>& near_field_coils = {},
                 const std::optional<std::vector<model::FreeCraftParameters>>& plant_craft = {});
  /// The plant's craft are not the design's.
  [[nodiscard]] bool plant_differs_from_design() const override { return plant_chart_ != nullptr || coil_errors_; }

  [[nodiscard]] const DesignedFormation& design() const { return *design_; }
  [[nodiscard]] const std::shared_ptr<const DesignedFormation>& shared_design() const { return design_; }
  /// The model the plant integrates (the design's, or its near-field twin).
  [[nodiscard]] const model::NCraftModel& model() const { return plant_model_; }
  /// The reduced coordinates' names, in the scenario's craft names.
  [[nodiscard]] const std::vector<std::string>& reduced_names() const { return reduced_names_; }

  [[nodiscard]] const PlantDescription& description() const override { return description_; }
  [[nodiscard]] const std::vector<std::string>& craft_names() const override { return craft_names_; }
  [[nodiscard]] const std::vector<InputChannel>& input_channels() const override { return inputs_; }
  [[nodiscard]] const std::vector<WheelChannel>& wheel_channels() const override { return wheels_; }
  [[nodiscard]] const std::vector<std::string>& deviation_names() const override { return deviation_names_; }
  [[nodiscard]] const std::vector<std::string>& deviation_units() const override { return deviation_units_; }
  [[nodiscard]] const std::vector<StartAxis>& start_axes() const override { return start_axes_; }
  [[nodiscard]] std::string start_axis_summary() const override;
  [[nodiscard]] const std::vector<std::string>& start_names() const override { return deviation_names_; }

  [[nodiscard]] int state_size() const override { return plant_model_.state_size(); }
  [[nodiscard]] Eigen::VectorXd start(const NamedValues& values) const override;
  [[nodiscard]] Eigen::VectorXd expansion(double percent) const override;
  [[nodiscard]] Eigen::VectorXd perturbation(const Perturbation& perturbation) const override;
  [[nodiscard]] Eigen::VectorXd initial_state(const Eigen::VectorXd& start) const override;
  [[nodiscard]] Eigen::VectorXd start_deviation(const Eigen::VectorXd& start) const override { return start; }
  [[nodiscard]] Eigen::VectorXd state_scales() const override { return state_scale_; }

  [[nodiscard]] OdeSystem system() const override;
  void deviation(double time_s, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> z) const override;
  void wheel_momenta(Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> h) const override;
  void wheel_speeds(Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> speeds) const override;
  [[nodiscard]] double scaled_deviation(Eigen::Ref<const Eigen::VectorXd> z) const override;

  [[nodiscard]] std::vector<DivergenceBound> divergence_bounds(const DivergenceBounds& settings) const override;
  [[nodiscard]] std::vector<DivergenceBound> deviation_limits(const DeviationLimits& settings) const override;
  [[nodiscard]] int bound_view_size() const override { return design_->chart.size(); }
  void bound_view(Eigen::Ref<const Eigen::VectorXd> z, Eigen::Ref<Eigen::VectorXd> view) const override;

  [[nodiscard]] Eigen::Vector3d angular_momentum(Eigen::Ref<const Eigen::VectorXd> x) const override;
  [[nodiscard]] Eigen::Vector3d external_torque(Eigen::Ref<const Eigen::VectorXd> x,
                                                Eigen::Ref<const Eigen::VectorXd> u) const override;
  [[nodiscard]] double angular_momentum_scale() const override { return angular_momentum_scale_; }
  [[nodiscard]] std::optional<LinearMomentum> linear_momentum(Eigen::Ref<const Eigen::VectorXd> x) const override;

  [[nodiscard]] const Eigen::MatrixXd& linear_closed_loop() const override { return linear_closed_loop_; }
  [[nodiscard]] const Eigen::MatrixXd& deviation_gain() const override { return design_->design.chart_gain; }
  [[nodiscard]] const Eigen::VectorXd& nominal_input() const override { return design_->trim.input; }

  [[nodiscard]] EquilibriumStability final_equilibrium(double time_s,
                                                       Eigen::Ref<const Eigen::VectorXd> x) const override;

  /// ẋ of the closed loop in any scalar (u = u0 − K z, clamped at the limits).
  template <class S>
  void closed_loop_derivative(double time_s, const Eigen::Matrix<S, Eigen::Dynamic, 1>& x,
                              Eigen::Matrix<S, Eigen::Dynamic, 1>& xdot) const;

 private:
  template <class S>
  Eigen::Matrix<S, Eigen::Dynamic, 1> law(const Eigen::Matrix<S, Eigen::Dynamic, 1>& z) const;

  std::shared_ptr<const DesignedFormation> design_;
  model::NCraftModel plant_model_;
  std::shared_ptr<const model::RotatingFrameChart> plant_chart_;  ///< set when the plant's craft are not the design's
  bool coil_errors_ = false;                ///< the coils make g R μ, not the μ commanded (sim/coil_errors.hpp)
  std::vector<Eigen::Matrix3d> coil_maps_;  ///< one per craft
  PlantDescription description_;
  std::vector<std::string> craft_names_, deviation_names_, deviation_units_, reduced_names_;
  std::vector<InputChannel> inputs_;
  std::vector<WheelChannel> wheels_;
  std::vector<StartAxis> start_axes_;
  Eigen::VectorXd state_scale_;
  Eigen::MatrixXd linear_closed_loop_;
  Eigen::VectorXd expansion_per_percent_;  // the chart deviation of a 1 % expansion
  Eigen::Matrix3Xd nominal_places_m_;      // each craft's nominal place in G at t = 0
  double closest_separation_m_ = 0.0;
  double angular_momentum_scale_ = 0.0;
};

}  // namespace emff::sim
