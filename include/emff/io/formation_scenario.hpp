#pragma once
/// Formation scenario files (TOML): N ≥ 2 free spacecraft for the inertial N-craft model. Two kinds:
/// - open loop: the craft's initial states, constant inputs and the run's settings;
/// - closed loop (a [spin] table): the craft's nominal places and attitudes in the spinning array, the spin, the LQR
///   weights per craft and cost levels ([control]), and the keys every closed-loop scenario shares with the paper's
///   pair (io/scenario_common.hpp: [simulation], [simulation.initial], [coils], [montecarlo]), plus each craft's
///   own limits and initial_* keys; emff trims, designs and runs the closed loop (docs/n-craft-control.md).
/// Read as strictly as the paper scenario: an unknown key, a wrong type or length, a non-finite or out-of-range value
/// is refused with file, line, key and allowed range (io::ScenarioError; docs/scenarios.md, "Formation scenarios").
#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "emff/control/formation_lqr.hpp"
#include "emff/io/scenario_common.hpp"
#include "emff/model/formation_trim.hpp"
#include "emff/model/n_craft_model.hpp"
#include "emff/sim/formation_simulation.hpp"

namespace emff::io {

/// Closer than this the far-field point-dipole model has no meaning for spacecraft-sized coils (it holds at several
/// coil radii; the paper's coils are 0.75 m), so initial positions must keep every pair at least this far apart.
inline constexpr double kMinimumInitialSeparation_m = 1.0;

/// One [[spacecraft]] entry. In a closed-loop file, position_m and the attitude are the nominal ones (in the
/// spinning frame at t = 0) and the velocity, rates, dipoles and motor torques come from the trim.
struct FormationCraft {
  std::string name;  ///< unique; "sc<k>" (k counted from 1 in file order) when the file gives none
  model::FreeCraftParameters parameters;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();             ///< inertial
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();           ///< inertial
  Eigen::Vector4d attitude_quaternion_wxyz{1, 0, 0, 0};             ///< unit, body → inertial
  Eigen::Vector3d body_rate_rad_s = Eigen::Vector3d::Zero();        ///< body components
  Eigen::Vector3d wheel_rate_rad_s = Eigen::Vector3d::Zero();       ///< relative to the body, wheel on each body axis
  Eigen::Vector3d dipole_Am2 = Eigen::Vector3d::Zero();             ///< constant, body components
  Eigen::Vector3d wheel_motor_torque_Nm = Eigen::Vector3d::Zero();  ///< constant, on each wheel
  /// A closed loop's steady-spin dipole when the scenario gives it (trim_dipole_G_Am2, G components): on every craft
  /// or on none; checked to hold the array, instead of searched.
  std::optional<Eigen::Vector3d> trim_dipole_G_Am2;
};

/// The closed loop's own tables: [spin] and [control].
struct FormationControl {
  double spin_rate_rad_s = 0.0;
  model::WheelMomentumRule wheel_momentum = model::WheelMomentumRule::kCancelOwnShare;
  model::TrimChoice trim_choice = model::TrimChoice::kLeastNorm;  ///< [spin] trim
  control::FormationLqrWeights weights;  ///< one entry per craft, [control.weights] overridden by [spacecraft.weights]
  std::string default_cost_level;
};

/// A parsed, validated formation scenario.
struct FormationScenario : ScenarioCommon {
  std::string name;  ///< [formation] name, or the file's stem
  std::vector<FormationCraft> craft;
  sim::FormationSimulationOptions open_loop;  ///< an open-loop file's [simulation]
  std::optional<FormationControl> control;    ///< set for a closed-loop file (a [spin] table)

  [[nodiscard]] model::NCraftModel model() const;
  /// Open loop: the 16N initial state in the model's order.
  [[nodiscard]] Eigen::VectorXd initial_state() const;
  /// Open loop: the 6N constant inputs in the model's order.
  [[nodiscard]] Eigen::VectorXd inputs() const;
  /// Closed loop: what the trim needs (craft, nominal places and attitudes, spin, wheel rule).
  [[nodiscard]] model::FormationTrimRequest trim_request() const;
  [[nodiscard]] std::vector<std::string> craft_names() const;
};

/// True when the TOML text has a top-level [formation] table (how emff tells the two kinds apart). Text that is not
/// valid TOML is not a formation scenario; the paper reader then reports the syntax error.
bool is_formation_scenario_text(std::string_view text);

/// Parses and validates TOML text; `source` names it in error messages. Throws ScenarioError.
/// Overrides (--set) are applied first and checked like the file.
FormationScenario parse_formation_scenario(std::string_view text, const std::string& source,
                                           std::span<const Override> overrides = {});

}  // namespace emff::io
