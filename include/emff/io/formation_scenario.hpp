#pragma once
/// Formation scenario files (TOML): N ≥ 2 free spacecraft for the inertial N-craft model, their initial states,
/// constant inputs and the open-loop run's settings. Read as strictly as the paper scenario: an unknown key, a wrong
/// type or length, a non-finite or out-of-range value is refused with file, line, key and allowed range
/// (io::ScenarioError; docs/scenarios.md, "Formation scenarios").
#include <Eigen/Core>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "emff/io/scenario.hpp"
#include "emff/io/scenario_overrides.hpp"
#include "emff/model/n_craft_model.hpp"
#include "emff/sim/formation_simulation.hpp"

namespace emff::io {

/// Closer than this the far-field point-dipole model has no meaning for spacecraft-sized coils (it holds at several
/// coil radii; the paper's coils are 0.75 m), so initial positions must keep every pair at least this far apart.
inline constexpr double kMinimumInitialSeparation_m = 1.0;

/// One [[spacecraft]] entry.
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
};

/// A parsed, validated formation scenario.
struct FormationScenario {
  std::string source;  ///< file path as given
  std::string text;    ///< the TOML text as read (hashed into the summary)
  std::string name;    ///< [formation] name, or the file's stem
  std::vector<FormationCraft> craft;
  sim::FormationSimulationOptions simulation;

  [[nodiscard]] model::NCraftModel model() const;
  /// The 16N initial state in the model's order.
  [[nodiscard]] Eigen::VectorXd initial_state() const;
  /// The 6N constant inputs in the model's order.
  [[nodiscard]] Eigen::VectorXd inputs() const;
};

/// True when the TOML text has a top-level [formation] table (how `emff simulate` tells the two kinds apart). Text
/// that is not valid TOML is not a formation scenario; the paper reader then reports the syntax error.
bool is_formation_scenario_text(std::string_view text);

/// Parses and validates TOML text; `source` names it in error messages. Throws ScenarioError.
/// Overrides (--set) are applied first and checked like the file.
FormationScenario parse_formation_scenario(std::string_view text, const std::string& source,
                                           std::span<const Override> overrides = {});
/// Reads a file and parses it; a missing or unreadable file is a ScenarioError too.
FormationScenario load_formation_scenario(const std::filesystem::path& path, std::span<const Override> overrides = {});

}  // namespace emff::io
