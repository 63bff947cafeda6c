// Formation scenario files: what they parse to, and that every refusal names the file, line and key with the
// allowed range. Expected values come from the text of the scenario itself or from an independent construction
// (the Euler-angle quaternion is built from axis-angle rotations, not from dcm_321).
#include "emff/io/formation_scenario.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "emff/io/scenario.hpp"

namespace emff::io {
namespace {

const char* kValidFormation = R"([formation]
name = "pair"
[simulation]
horizon_s = 100.0
output_interval_s = 10.0
[[spacecraft]]
mass_kg = 600.0
inertia_kg_m2 = [7.0, 7.0, 10.0]
wheel_axial_inertia_kg_m2 = [0.0, 0.0, 0.1]
position_m = [-7.5, 0.0, 0.0]
velocity_m_s = [0.0, -0.01, 0.0]
attitude_quaternion_wxyz = [1.0, 0.0, 0.0, 0.0]
dipole_Am2 = [1.7e4, 0.0, 0.0]
[[spacecraft]]
name = "b"
mass_kg = 610.0
inertia_kg_m2 = [7.5, 7.0, 10.0]
wheel_axial_inertia_kg_m2 = [0.1, 0.1, 0.1]
position_m = [7.5, 0.0, 0.0]
velocity_m_s = [0.0, 0.01, 0.0]
attitude_euler_321_rad = [0.1, -0.2, 0.3]
body_rate_rad_s = [0.0, 0.0, 1e-3]
wheel_rate_rad_s = [1.0, 2.0, 3.0]
dipole_Am2 = [1.6e4, 0.0, 0.0]
wheel_motor_torque_Nm = [0.0, 0.0, 0.01]
)";

std::string replaced_in_formation(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

ScenarioError formation_refusal(const std::string& text) {
  try {
    parse_formation_scenario(text, "f.toml");
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("f.toml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("allowed"), std::string::npos) << e.what();
    return e;
  }
  ADD_FAILURE() << "scenario was accepted:\n" << text;
  return ScenarioError("", 0, "", "", "");
}

TEST(FormationScenario, ParsesTheValuesAsWritten) {
  const FormationScenario s = parse_formation_scenario(kValidFormation, "f.toml");
  EXPECT_EQ(s.name, "pair");
  ASSERT_EQ(s.craft.size(), 2u);
  EXPECT_EQ(s.craft[0].name, "sc1");  // no name given: counted from 1
  EXPECT_EQ(s.craft[1].name, "b");
  EXPECT_EQ(s.craft[1].parameters.mass_kg, 610.0);
  EXPECT_EQ(s.craft[0].parameters.wheel_axial_inertia_kg_m2, (std::array<double, 3>{0.0, 0.0, 0.1}));
  EXPECT_EQ(s.craft[0].body_rate_rad_s, Eigen::Vector3d::Zero());  // defaults
  EXPECT_EQ(s.craft[0].wheel_motor_torque_Nm, Eigen::Vector3d::Zero());
  EXPECT_EQ(s.open_loop.horizon_s, 100.0);
  EXPECT_EQ(s.open_loop.integrator.relative_tolerance, 1e-10);
  EXPECT_FALSE(s.open_loop.absolute_tolerances.position_m.has_value());

  const Eigen::VectorXd x = s.initial_state(), u = s.inputs();
  ASSERT_EQ(x.size(), 32);
  ASSERT_EQ(u.size(), 12);
  EXPECT_EQ(x.segment<3>(16), Eigen::Vector3d(7.5, 0.0, 0.0));
  EXPECT_EQ(x.segment<3>(16 + 3), Eigen::Vector3d(0.0, 0.01, 0.0));
  EXPECT_EQ(x.segment<3>(16 + 10), Eigen::Vector3d(0.0, 0.0, 1e-3));
  EXPECT_EQ(x.segment<3>(16 + 13), Eigen::Vector3d(1.0, 2.0, 3.0));
  EXPECT_EQ(u.segment<3>(6), Eigen::Vector3d(1.6e4, 0.0, 0.0));
  EXPECT_EQ(u(11), 0.01);
  EXPECT_EQ(s.model().craft_count(), 2);
}

TEST(FormationScenario, EulerAnglesAndTheirQuaternionGiveTheSameState) {
  // 3-2-1: C_NB = R3(a3) R2(a2) R1(a1); the same rotation composed from axis-angle quaternions.
  const double a1 = 0.1, a2 = -0.2, a3 = 0.3;
  const Eigen::Quaterniond q = Eigen::AngleAxisd(a3, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(a2, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(a1, Eigen::Vector3d::UnitX());
  const std::string quaternion_text =
      fmt::format("attitude_quaternion_wxyz = [{:.17g}, {:.17g}, {:.17g}, {:.17g}]", q.w(), q.x(), q.y(), q.z());
  const FormationScenario euler = parse_formation_scenario(kValidFormation, "f.toml");
  const FormationScenario quaternion = parse_formation_scenario(
      replaced_in_formation(kValidFormation, "attitude_euler_321_rad = [0.1, -0.2, 0.3]", quaternion_text), "f.toml");
  const Eigen::VectorXd difference = euler.initial_state() - quaternion.initial_state();
  EXPECT_LE(difference.cwiseAbs().maxCoeff(), 1e-15);
  // And a body vector maps the same way: body axis 1 in inertial components.
  const Eigen::Vector4d wxyz = euler.craft[1].attitude_quaternion_wxyz;
  const Eigen::Matrix3d C = model::dcm_from_quaternion<double>(wxyz);
  EXPECT_LE((C.col(0) - q.toRotationMatrix().col(0)).norm(), 1e-15);
}

TEST(FormationScenario, RepositoryScenariosParse) {
  EXPECT_EQ(load_scenario(std::string(EMFF_SOURCE_DIR) + "/scenarios/formation_three.toml").formation()->craft.size(),
            3u);
  EXPECT_EQ(load_scenario(std::string(EMFF_SOURCE_DIR) + "/scenarios/formation_four.toml").formation()->craft.size(),
            4u);
}

TEST(FormationScenario, TellsFormationFilesFromPaperFiles) {
  EXPECT_TRUE(is_formation_scenario_text(kValidFormation));
  EXPECT_FALSE(is_formation_scenario_text("[array]\nradius_m = 7.5\n"));
  EXPECT_FALSE(is_formation_scenario_text("[formation"));  // not TOML: left to the paper reader's syntax error
}

TEST(FormationScenario, EachRefusalNamesItsKey) {
  const std::string b_mass = "mass_kg = 610.0";
  struct Case {
    std::string from, to, key;
  };
  const std::vector<Case> cases = {
      {b_mass, b_mass + "\nmas_kg = 1", "spacecraft[2].mas_kg"},
      {b_mass, "mass_kg = \"610\"", "spacecraft[2].mass_kg"},
      {b_mass, "mass_kg = 0.0", "spacecraft[2].mass_kg"},
      {b_mass, "", "spacecraft[2].mass_kg"},
      {"[7.5, 7.0, 10.0]", "[7.5, 7.0, 20.0]", "spacecraft[2].inertia_kg_m2"},  // triangle inequality
      {"[0.1, 0.1, 0.1]", "[0.1, -0.1, 0.1]", "spacecraft[2].wheel_axial_inertia_kg_m2"},
      {"position_m = [7.5, 0.0, 0.0]", "position_m = [7.5, 0.0]", "spacecraft[2].position_m"},
      {"position_m = [7.5, 0.0, 0.0]", "position_m = [7.5, inf, 0.0]", "spacecraft[2].position_m"},
      {"position_m = [7.5, 0.0, 0.0]", "position_m = [-7.0, 0.0, 0.0]", "spacecraft[2].position_m"},  // 0.5 m
      {"velocity_m_s = [0.0, 0.01, 0.0]", "", "spacecraft[2].velocity_m_s"},
      {"[1.0, 0.0, 0.0, 0.0]", "[1.0, 0.0, 0.0, 0.01]", "spacecraft[1].attitude_quaternion_wxyz"},
      {"attitude_quaternion_wxyz = [1.0, 0.0, 0.0, 0.0]", "", "spacecraft[1].attitude_quaternion_wxyz"},
      {"dipole_Am2 = [1.6e4, 0.0, 0.0]",
       "dipole_Am2 = [1.6e4, 0.0, 0.0]\nattitude_quaternion_wxyz = [1.0, 0.0, 0.0, 0.0]",
       "spacecraft[2].attitude_euler_321_rad"},
      {"body_rate_rad_s = [0.0, 0.0, 1e-3]", "body_rate_rad_s = [0.0, 0.0, nan]", "spacecraft[2].body_rate_rad_s"},
      {"[0.0, 0.0, 0.01]", "[0.0, 0.01]", "spacecraft[2].wheel_motor_torque_Nm"},
      {"name = \"b\"", "name = \"sc1\"", "spacecraft[2].name"},  // the first craft's default name
      {"name = \"b\"", "name = \"b,c\"", "spacecraft[2].name"},
      {"name = \"b\"", "name = 2", "spacecraft[2].name"},
      {"output_interval_s = 10.0", "output_interval_s = 200.0", "simulation.output_interval_s"},
      {"horizon_s = 100.0", "horizon_s = -1.0", "simulation.horizon_s"},
      {"horizon_s = 100.0", "horizon_s = 100.0\nrelative_tolerance = 0.1", "simulation.relative_tolerance"},
      {"horizon_s = 100.0", "horizon_s = 100.0\nmax_steps_per_output = 2.5", "simulation.max_steps_per_output"},
      {"horizon_s = 100.0", "horizon_s = 100.0\nmethod = \"rk4\"", "simulation.method"},
      {"horizon_s = 100.0", "horizon_s = 100.0\nclose_approach_m = 2.0", "simulation.close_approach_m"},
      {"name = \"pair\"", "name = \"pair\"\ncolour = 1", "formation.colour"},
      {"[formation]", "[array]\nradius_m = 1.0\n[formation]", "array"},
  };
  for (const Case& c : cases) {
    const ScenarioError e = formation_refusal(replaced_in_formation(kValidFormation, c.from, c.to));
    EXPECT_EQ(e.key(), c.key) << c.to << "\n" << e.what();
    EXPECT_GT(e.line(), 0) << e.what();
  }
}

TEST(FormationScenario, RefusesMissingTablesAndTooFewCraft) {
  EXPECT_EQ(formation_refusal(replaced_in_formation(kValidFormation,
                                                    "[simulation]\nhorizon_s = 100.0\noutput_interval_s = 10.0\n", ""))
                .key(),
            "simulation");
  const std::string one_craft =
      std::string(kValidFormation).substr(0, std::string(kValidFormation).rfind("[[spacecraft]]"));
  EXPECT_EQ(formation_refusal(one_craft).key(), "spacecraft");
  EXPECT_EQ(formation_refusal("[formation]\n[simulation]\nhorizon_s = 1.0\noutput_interval_s = 1.0\n").key(),
            "spacecraft");
  EXPECT_EQ(
      formation_refusal("[formation]\n[simulation]\nhorizon_s = 1.0\noutput_interval_s = 1.0\n[spacecraft]\nx = 1\n")
          .key(),
      "spacecraft");
  EXPECT_EQ(formation_refusal("[formation\n").key(), "(syntax)");
  EXPECT_THROW(load_scenario("/nonexistent/f.toml"), ScenarioError);
}

TEST(FormationScenario, RefusedPositionsStateTheMinimumSeparation) {
  const ScenarioError e = formation_refusal(
      replaced_in_formation(kValidFormation, "position_m = [7.5, 0.0, 0.0]", "position_m = [-7.5, 0.0, 0.0]"));
  EXPECT_NE(std::string(e.what()).find("0 m from sc1"), std::string::npos) << e.what();
  EXPECT_NE(e.allowed().find(fmt::format("more than {:g} m apart", kMinimumInitialSeparation_m)), std::string::npos);
}

}  // namespace
}  // namespace emff::io
