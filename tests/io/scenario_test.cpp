// Scenario files: the embedded paper scenario equals Table 2, and bad input is refused with file, line, key and
// allowed range.
#include "emff/io/scenario.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <numbers>

#include "emff/io/pair_scenario.hpp"

namespace emff::io {
namespace {

const char* kValid = R"(
[array]
radius_m = 7.5
spin_period_s = 7200.0
[spacecraft]
body_mass_kg = 600.0
body_inertia_kg_m2 = [7.0, 7.0, 10.0]
wheel_mass_kg = 8.9
wheel_inertia_kg_m2 = [0.08, 0.08, 0.1]
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

/// Parses `text` expecting a refusal; returns the error.
ScenarioError refusal(const std::string& text) {
  try {
    parse_pair_scenario(text, "test.toml");
  } catch (const ScenarioError& e) {
    return e;
  }
  ADD_FAILURE() << "scenario was accepted:\n" << text;
  return ScenarioError("", 0, "", "", "");
}

TEST(Scenario, EmbeddedPaperScenarioIsTable2) {
  const PairScenario s = paper_scenario();
  const auto& p = s.parameters;
  EXPECT_EQ(p.radius_m, 7.5);
  EXPECT_DOUBLE_EQ(p.spin_rate_rad_s, 2.0 * std::numbers::pi / 7200.0);
  EXPECT_EQ(p.craft_a.body_mass_kg, 600.0);
  EXPECT_EQ(p.craft_a.wheel_mass_kg, 8.9);
  EXPECT_EQ(p.craft_a.body_inertia_kg_m2, (std::array<double, 3>{7.0, 7.0, 10.0}));
  EXPECT_EQ(p.craft_a.wheel_inertia_kg_m2, (std::array<double, 3>{0.08, 0.08, 0.1}));
  EXPECT_TRUE(p.craft_a == p.craft_b);
  EXPECT_TRUE(p.wheel_stores_momentum);
}

TEST(Scenario, EmbeddedTextIsTheRepositoryFile) {
  std::ifstream in(std::string(EMFF_SOURCE_DIR) + "/scenarios/paper.toml");
  const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(file, std::string(paper_scenario_text()));
}

TEST(Scenario, SpinRateMayBeGivenInsteadOfPeriodWithASign) {
  const PairScenario s =
      parse_pair_scenario(replaced(kValid, "spin_period_s = 7200.0", "spin_rate_rad_s = -0.001"), "t");
  EXPECT_EQ(s.parameters.spin_rate_rad_s, -0.001);
  EXPECT_EQ(refusal(replaced(kValid, "spin_period_s = 7200.0", "")).key(), "array.spin_rate_rad_s");
}

TEST(Scenario, UnknownKeyIsRefusedWithItsLine) {
  const ScenarioError e = refusal(replaced(kValid, "wheel_mass_kg = 8.9", "wheel_mass_kg = 8.9\nwheel_mas_kg = 1"));
  EXPECT_EQ(e.key(), "spacecraft.wheel_mas_kg");
  EXPECT_EQ(e.line(), 9);  // kValid starts with a newline: [spacecraft] is line 5
  EXPECT_NE(std::string(e.what()).find("test.toml:9"), std::string::npos) << e.what();
  EXPECT_EQ(refusal(std::string(kValid) + "[extra]\nx = 1\n").key(), "extra");
}

TEST(Scenario, WrongTypeIsRefused) {
  const ScenarioError e = refusal(replaced(kValid, "radius_m = 7.5", "radius_m = \"7.5\""));
  EXPECT_EQ(e.key(), "array.radius_m");
  EXPECT_NE(std::string(e.what()).find("expected a number"), std::string::npos) << e.what();
  EXPECT_EQ(refusal(replaced(kValid, "[7.0, 7.0, 10.0]", "[7.0, 7.0]")).key(), "spacecraft.body_inertia_kg_m2");
}

TEST(Scenario, NonPhysicalValuesAreRefusedWithTheAllowedRange) {
  struct Case {
    std::string from, to, key;
  };
  const std::vector<Case> cases = {
      {"body_mass_kg = 600.0", "body_mass_kg = 0.0", "spacecraft.body_mass_kg"},
      {"body_mass_kg = 600.0", "body_mass_kg = -600.0", "spacecraft.body_mass_kg"},
      {"body_mass_kg = 600.0", "body_mass_kg = nan", "spacecraft.body_mass_kg"},
      {"radius_m = 7.5", "radius_m = inf", "array.radius_m"},
      {"radius_m = 7.5", "radius_m = 0", "array.radius_m"},
      {"[7.0, 7.0, 10.0]", "[7.0, -7.0, 10.0]", "spacecraft.body_inertia_kg_m2"},
      {"[7.0, 7.0, 10.0]", "[1.0, 1.0, 10.0]", "spacecraft.body_inertia_kg_m2"},     // triangle inequality
      {"[0.08, 0.08, 0.1]", "[0.08, 0.07, 0.1]", "spacecraft.wheel_inertia_kg_m2"},  // wheel must be axisymmetric
      {"spin_period_s = 7200.0", "spin_period_s = -1.0", "array.spin_period_s"},
  };
  for (const auto& c : cases) {
    const ScenarioError e = refusal(replaced(kValid, c.from, c.to));
    EXPECT_EQ(e.key(), c.key) << c.to << ": " << e.what();
    EXPECT_FALSE(e.allowed().empty()) << c.to;
    EXPECT_GT(e.line(), 0) << c.to;
  }
}

TEST(Scenario, NonIdenticalSpacecraftAreRefusedByThePapersModel) {
  const std::string text = std::string(kValid) +
                           "[spacecraft_b]\nbody_mass_kg = 500.0\nbody_inertia_kg_m2 = [7.0, 7.0, 10.0]\n"
                           "wheel_mass_kg = 8.9\nwheel_inertia_kg_m2 = [0.08, 0.08, 0.1]\n";
  const ScenarioError e = refusal(text);
  EXPECT_EQ(e.key(), "spacecraft_b");
  EXPECT_NE(std::string(e.what()).find("identical"), std::string::npos) << e.what();
}

TEST(Scenario, SyntaxErrorsAndMissingFilesAreScenarioErrors) {
  EXPECT_EQ(refusal("[array\nradius_m = 1").key(), "(syntax)");
  EXPECT_THROW(load_scenario("/nonexistent/emff.toml"), ScenarioError);
}

}  // namespace
}  // namespace emff::io

namespace emff::io {
namespace {

TEST(ScenarioLqr, DefaultsToTheTablesAndAcceptsFullMatrices) {
  const PairScenario plain = parse_pair_scenario(kValid, "t");
  EXPECT_EQ((plain.lqr.state_weight - control::paper_lqr_weights().state_weight).norm(), 0.0);
  EXPECT_EQ(plain.default_cost_level, "reasonable");
  std::string text = std::string(kValid) + "[lqr]\ninput_weight_matrix = [";
  for (int i = 0; i < 12; ++i) {
    text += "[";
    for (int j = 0; j < 12; ++j) text += (j ? ", " : "") + std::string(i == j ? "2.0" : (i + j == 1 ? "0.5" : "0.0"));
    text += i < 11 ? "], " : "]";
  }
  text += "]\n[lqr.cost_levels]\nfrugal = 10.0\n";
  const PairScenario full = parse_pair_scenario(text, "t");
  EXPECT_EQ(full.lqr.input_weight(0, 1), 0.5);
  EXPECT_EQ(full.lqr.input_weight(5, 5), 2.0);
  EXPECT_EQ(full.lqr.cost_levels.size(), 1u);
  EXPECT_EQ(full.default_cost_level, "frugal");
}

TEST(ScenarioLqr, BadWeightsAreRefused) {
  const std::string base = std::string(kValid) + "[lqr]\n";
  EXPECT_EQ(refusal(base + "state_weights = [1.0, 2.0]\n").key(), "lqr.state_weights");
  std::string negative = base + "input_weights = [";
  for (int i = 0; i < 12; ++i) negative += (i ? ", " : "") + std::string(i == 3 ? "-1.0" : "1.0");
  EXPECT_EQ(refusal(negative + "]\n").key(), "lqr.input_weights");
  EXPECT_EQ(refusal(base + "default_cost_level = \"free\"\n").key(), "lqr.default_cost_level");
  EXPECT_EQ(refusal(base + "[lqr.cost_levels]\ncheap = 0.0\n").key(), "lqr.cost_levels.cheap");
  EXPECT_EQ(refusal(base + "gain = 3\n").key(), "lqr.gain");
}

/// An n × n weight matrix in TOML: `diagonal` on the diagonal, `coupling` at (0, 1) and (1, 0), 0 elsewhere.
std::string weight_matrix(const std::string& key, int n, const std::string& diagonal, const std::string& coupling) {
  std::string text = key + " = [";
  for (int i = 0; i < n; ++i) {
    text += "[";
    for (int j = 0; j < n; ++j) text += (j ? ", " : "") + (i == j ? diagonal : (i + j == 1 ? coupling : "0.0"));
    text += i < n - 1 ? "], " : "]";
  }
  return text + "]\n";
}

TEST(ScenarioLqr, WeightMatricesObeyTheDiagonalRangesAndTheSignLqrNeeds) {
  const std::string base = std::string(kValid) + "[lqr]\n";
  // A symmetric R with a negative diagonal, and one with a positive diagonal that is indefinite (|coupling| > 1).
  ScenarioError e = refusal(base + weight_matrix("input_weight_matrix", 12, "-1.0", "0.0"));
  EXPECT_EQ(e.key(), "lqr.input_weight_matrix");
  EXPECT_NE(std::string(e.what()).find("diagonal entry [0][0]"), std::string::npos) << e.what();
  e = refusal(base + weight_matrix("input_weight_matrix", 12, "1.0", "2.0"));  // eigenvalues 1 ± 2
  EXPECT_NE(std::string(e.what()).find("not positive definite"), std::string::npos) << e.what();
  e = refusal(base + weight_matrix("state_weight_matrix", 18, "1.0", "1.5"));  // eigenvalue −0.5
  EXPECT_NE(std::string(e.what()).find("not positive semidefinite"), std::string::npos) << e.what();
  e = refusal(base + weight_matrix("state_weight_matrix", 18, "-2.0", "0.0"));  // every entry in range, Q_00 < 0
  EXPECT_NE(std::string(e.what()).find("diagonal entry [0][0] = -2"), std::string::npos) << e.what();
  // Q may be singular (a weight of 0 on a state); coupling 1 makes a semidefinite 2 × 2 block.
  EXPECT_NO_THROW(parse_pair_scenario(base + weight_matrix("state_weight_matrix", 18, "1.0", "1.0"), "t"));
}

TEST(ScenarioLqr, CostLevelsAreAtMostSixteenAndStartWithALetter) {
  std::string levels = std::string(kValid) + "[lqr.cost_levels]\n";
  for (int i = 0; i < 16; ++i) levels += "level" + std::to_string(i) + " = 1.0\n";
  EXPECT_EQ(parse_pair_scenario(levels, "t").lqr.cost_levels.size(), 16u);
  EXPECT_EQ(refusal(levels + "level16 = 1.0\n").key(), "lqr.cost_levels");
  const std::string one = std::string(kValid) + "[lqr.cost_levels]\n";
  EXPECT_EQ(refusal(one + "\"1\" = 1.0\n").key(), "lqr.cost_levels.1");
  EXPECT_EQ(refusal(one + "_x = 1.0\n").key(), "lqr.cost_levels._x");
  EXPECT_NO_THROW(parse_pair_scenario(one + "nan = 1.0\n", "t"));  // a name; the renderer reads it as text
}

TEST(ScenarioSimulation, OffsetsAreAtMostSixteenAndDistinctAsPrinted) {
  const std::string base = std::string(kValid) + "[simulation]\n";
  EXPECT_EQ(refusal(base + "offsets_percent = [10.0, 10.0000001]\n").key(), "simulation.offsets_percent");
  EXPECT_NO_THROW(parse_pair_scenario(base + "offsets_percent = [10.0, 10.001]\n", "t"));
  std::string many = base + "offsets_percent = [";
  for (int i = 0; i < 17; ++i) many += (i ? ", " : "") + std::to_string(i + 1) + ".0";
  EXPECT_EQ(refusal(many + "]\n").key(), "simulation.offsets_percent");
}

}  // namespace
}  // namespace emff::io

namespace emff::io {
namespace {

TEST(ScenarioSimulation, InitialDeviationsPerturbationAndSolverKeysAreRead) {
  const std::string text = std::string(kValid) + R"(
[simulation]
perturbation_size = 1e-7
perturbation_seed = 42
divergence_rate_per_s = 2.0
max_steps_per_output = 5000
offsets_percent = [-20.0, 10.0]
[simulation.initial]
r = -0.5
alpha1 = 0.02
beta3_dot = 1e-4
epsilon3_dot = 3.0
)";
  const PairScenario s = parse_pair_scenario(text, "test.toml");
  EXPECT_EQ(s.simulation.perturbation.size, 1e-7);
  EXPECT_EQ(s.simulation.perturbation.seed, 42u);
  EXPECT_EQ(s.simulation.bounds.rate_per_s, 2.0);
  EXPECT_EQ(s.simulation.integrator.max_steps, 5000);
  EXPECT_EQ(s.offsets_percent, (std::vector<double>{-20.0, 10.0}));
  ASSERT_TRUE(s.start.has_value());
  const std::map<std::string, double> start(s.start->begin(), s.start->end());
  EXPECT_EQ(start,
            (std::map<std::string, double>{{"r", -0.5}, {"alpha1", 0.02}, {"beta3_dot", 1e-4}, {"epsilon3_dot", 3.0}}));
  EXPECT_FALSE(parse_pair_scenario(kValid, "test.toml").start.has_value());
}

TEST(ScenarioSimulation, BadInitialDeviationsAreRefusedWithKeyLineAndRange) {
  const std::string base = std::string(kValid) + "[simulation]\n[simulation.initial]\n";
  struct Case {
    std::string line, key, allowed_part;
  };
  const std::vector<Case> cases = {
      {"gamma = 0.1", "simulation.initial.gamma", "alpha1"},  // unknown name: the allowed names listed
      // r0 = 7.5 m: inward the collision bound −0.9 r0, outward the escape bound 3 r0.
      {"r = -7.0", "simulation.initial.r", "-6.75 < value < 22.5 m"},
      {"r = 23.0", "simulation.initial.r", "-6.75 < value < 22.5 m"},
      {"expansion_percent = 300.0", "simulation.initial.expansion_percent", "-90 < value < 300 %"},
      {"alpha2 = 1.2", "simulation.initial.alpha2", "1 rad"},          // beyond the divergence angle
      {"psi_dot = 150.0", "simulation.initial.psi_dot", "100 rad/s"},  // beyond the runaway rate
      {"delta3_dot = 5000.0", "simulation.initial.delta3_dot", "1000 rad/s"},
      {"alpha1 = \"small\"", "simulation.initial.alpha1", "rad"},  // wrong type
      {"alpha1 = nan", "simulation.initial.alpha1", "finite"},
  };
  for (const Case& c : cases) {
    const ScenarioError e = refusal(base + c.line + "\n");
    EXPECT_EQ(e.key(), c.key) << c.line;
    EXPECT_GT(e.line(), 0) << c.line;
    EXPECT_NE(e.allowed().find(c.allowed_part), std::string::npos) << c.line << ": " << e.allowed();
  }
  const ScenarioError seed = refusal(std::string(kValid) + "[simulation]\nperturbation_seed = 1.5\n");
  EXPECT_EQ(seed.key(), "simulation.perturbation_seed");
  const ScenarioError size = refusal(std::string(kValid) + "[simulation]\nperturbation_size = 0.1\n");
  EXPECT_EQ(size.key(), "simulation.perturbation_size");
  const ScenarioError offset = refusal(std::string(kValid) + "[simulation]\noffsets_percent = [10.0, -95.0]\n");
  EXPECT_EQ(offset.key(), "simulation.offsets_percent");
}

TEST(Scenario, CoilsChooseTheNearFieldPlantAndTheirDesignGivesTheDipoleLimit) {
  const PairScenario s = parse_pair_scenario(std::string(kValid) + R"(
[coils]
radius_m = 0.75
force_model = "near_field"
quadrature_nodes = 24
turns = 600
max_current_A = 100
)",
                                             "t");
  EXPECT_EQ(s.force_model, model::ForceModel::kNearField);
  ASSERT_TRUE(s.near_field_coils.has_value());
  EXPECT_EQ(s.near_field_coils->quadrature_nodes, 24);
  // Eq. 19: 600 turns × 100 A × π (0.75 m)² = 1.06e5 A·m², the paper's "~1e5" (Sec. V).
  ASSERT_TRUE(s.limits.dipole_Am2.has_value());
  EXPECT_NEAR(*s.limits.dipole_Am2, 600 * 100 * std::numbers::pi * 0.5625, 1e-9);
  // Eq. 82 instead: 16,250 A·m/kg × 30 kg × 1 m / 2.
  const PairScenario wire = parse_pair_scenario(std::string(kValid) + R"(
[coils]
radius_m = 1.0
mass_kg = 30
wire_technology_A_m_per_kg = 16250
)",
                                                "t");
  EXPECT_EQ(wire.force_model, model::ForceModel::kFarField);
  EXPECT_NEAR(*wire.limits.dipole_Am2, 16250.0 * 30.0 / 2.0, 1e-9);
}

TEST(Scenario, ATrimBeyondTheCoilsOrTheWheelsIsRefusedWithTheNumbers) {
  // The paper's trim needs 1.713e4 A·m² (Eq. 49): 600 turns at 10 A give 1.06e4.
  ScenarioError e = refusal(std::string(kValid) + "[coils]\nradius_m = 0.75\nturns = 600\nmax_current_A = 10\n");
  EXPECT_EQ(e.key(), "coils.max_current_A");
  EXPECT_NE(std::string(e.what()).find("1.713e+04"), std::string::npos) << e.what();
  EXPECT_EQ(e.line(), 13);  // the max_current_A line
  e = refusal(std::string(kValid) + "[simulation]\ndipole_limit_Am2 = 1.0e4\n");
  EXPECT_EQ(e.key(), "simulation.dipole_limit_Am2");
  // RW-3 runs at −2855 rpm relative to its body (Eqs. 56-57).
  e = refusal(std::string(kValid) + "[simulation]\nwheel_speed_limit_rpm = 2000\n");
  EXPECT_EQ(e.key(), "simulation.wheel_speed_limit_rpm");
  EXPECT_NE(std::string(e.what()).find("-2855"), std::string::npos) << e.what();
  EXPECT_NO_THROW(parse_pair_scenario(std::string(kValid) + "[simulation]\nwheel_speed_limit_rpm = 3000\n", "t"));
}

TEST(Scenario, ACoilDesignIsGivenOnceAndWhole) {
  EXPECT_EQ(refusal(std::string(kValid) + "[coils]\nradius_m = 0.75\nturns = 600\n").key(), "coils.turns");
  EXPECT_EQ(refusal(std::string(kValid) + "[coils]\nradius_m = 0.75\nturns = 600\nmax_current_A = 100\nmass_kg = 3\n")
                .key()
                .rfind("coils.", 0),
            0U);
  EXPECT_EQ(
      refusal(std::string(kValid) +
              "[simulation]\ndipole_limit_Am2 = 2e5\n[coils]\nradius_m = 0.75\nturns = 600\nmax_current_A = 100\n")
          .key(),
      "coils.turns");
  EXPECT_EQ(refusal(std::string(kValid) + "[coils]\nradius_m = 7.5\n").key(), "coils.radius_m");  // would overlap
  EXPECT_EQ(refusal(std::string(kValid) + "[coils]\nradius_m = 0.75\nforce_model = \"exact\"\n").key(),
            "coils.force_model");
  EXPECT_EQ(refusal(std::string(kValid) + "[coils]\nradius_m = 0.75\nquadrature_nodes = 1\n").key(),
            "coils.quadrature_nodes");
}

}  // namespace
}  // namespace emff::io
