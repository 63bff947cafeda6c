#pragma once
/// Formation scenario files (TOML): N ≥ 2 free spacecraft for the inertial N-craft model. Two kinds:
/// - open loop: the craft's initial states, constant inputs and the run's settings;
/// - closed loop (a [spin] table): the craft's nominal places and attitudes in the spinning array, the spin, the LQR
///   weights per craft and cost levels ([control]), and each craft's initial deviation; emff trims, designs and runs
///   the closed loop (docs/n-craft-control.md).
/// Read as strictly as the paper scenario: an unknown key, a wrong
/// type or length, a non-finite or out-of-range value is refused with file, line, key and allowed range
/// (io::ScenarioError; docs/scenarios.md, "Formation scenarios").
#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "emff/control/formation_lqr.hpp"
#include "emff/io/scenario.hpp"
#include "emff/io/scenario_overrides.hpp"
#include "emff/model/formation_trim.hpp"
#include "emff/model/n_craft_model.hpp"
#include "emff/model/rotating_frame.hpp"
#include "emff/sim/formation_closed_loop.hpp"
#include "emff/sim/formation_simulation.hpp"

namespace emff::io {

/// Closer than this the far-field point-dipole model has no meaning for spacecraft-sized coils (it holds at several
/// coil radii; the paper's coils are 0.75 m), so initial positions must keep every pair at least this far apart.
inline constexpr double kMinimumInitialSeparation_m = 1.0;

/// A closed-loop craft's start: its deviation from its nominal place on the steady spin.
struct FormationCraftStart {
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();             ///< position, G axes
  Eigen::Vector3d velocity_offset_m_s = Eigen::Vector3d::Zero();  ///< velocity relative to G, G axes
  Eigen::Vector3d attitude_error_rad = Eigen::Vector3d::Zero();   ///< rotation vector, body axes, |·| < π
  Eigen::Vector3d rate_offset_rad_s = Eigen::Vector3d::Zero();    ///< body rate, body axes
};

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
  FormationCraftStart start;                                        ///< closed loop only
};

/// The closed loop's part of a scenario: [spin], [control] and the closed-loop keys of [simulation].
struct FormationControl {
  double spin_rate_rad_s = 0.0;
  model::WheelMomentumRule wheel_momentum = model::WheelMomentumRule::kCancelOwnShare;
  control::FormationLqrWeights weights;  ///< one entry per craft, [control.weights] overridden by [spacecraft.weights]
  std::string default_cost_level;
  sim::FormationClosedLoopOptions closed_loop;  ///< its initial_deviation is left empty (initial_deviation() below)
};

/// A parsed, validated formation scenario.
struct FormationScenario {
  std::string source;  ///< file path as given
  std::string text;    ///< the TOML text as read (hashed into the summary)
  std::string name;    ///< [formation] name, or the file's stem
  std::vector<FormationCraft> craft;
  sim::FormationSimulationOptions simulation;  ///< open loop only
  std::optional<FormationControl> control;     ///< set for a closed-loop file (a [spin] table)

  [[nodiscard]] model::NCraftModel model() const;
  /// The 16N initial state in the model's order.
  [[nodiscard]] Eigen::VectorXd initial_state() const;
  /// The 6N constant inputs in the model's order.
  [[nodiscard]] Eigen::VectorXd inputs() const;
  /// Closed loop: what the trim needs (craft, nominal places and attitudes, spin, wheel rule).
  [[nodiscard]] model::FormationTrimRequest trim_request() const;
  /// Closed loop: the craft's starts as a deviation in the chart's coordinates (the attitude error's rotation vector
  /// φ becomes the chart's 2 tan(|φ|/2) φ/|φ|; momentum-wheel rates start at their nominal).
  [[nodiscard]] Eigen::VectorXd initial_deviation(const model::RotatingFrameChart& chart) const;
};

/// True when the TOML text has a top-level [formation] table (how `emff simulate` tells the two kinds apart). Text
/// that is not valid TOML is not a formation scenario; the paper reader then reports the syntax error.
bool is_formation_scenario_text(std::string_view text);
/// True when it is a formation scenario with a [spin] table: a closed-loop one.
bool is_formation_control_scenario_text(std::string_view text);

/// Parses and validates TOML text; `source` names it in error messages. Throws ScenarioError.
/// Overrides (--set) are applied first and checked like the file.
FormationScenario parse_formation_scenario(std::string_view text, const std::string& source,
                                           std::span<const Override> overrides = {});
/// Reads a file and parses it; a missing or unreadable file is a ScenarioError too.
FormationScenario load_formation_scenario(const std::filesystem::path& path, std::span<const Override> overrides = {});

}  // namespace emff::io
