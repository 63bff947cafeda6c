#include "emff/ensemble/montecarlo.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "emff/ensemble/grid_axis.hpp"
#include "emff/io/scenario.hpp"

namespace emff::ensemble {
namespace {

TEST(WilsonInterval, MatchesScipy) {
  // scipy.stats.binomtest(k, n).proportion_ci(method="wilson") on this machine (SciPy 1.10).
  const ProportionInterval a = wilson_interval(8, 10);
  EXPECT_NEAR(a.low, 0.4901624715366418, 1e-12);
  EXPECT_NEAR(a.high, 0.9433178485456248, 1e-12);
  const ProportionInterval b = wilson_interval(0, 20);
  EXPECT_NEAR(b.low, 0.0, 1e-15);
  EXPECT_NEAR(b.high, 0.16112515805281935, 1e-12);
}

TEST(PaperMonteCarlo, TheShippedDispersionsAreValidAndDrawInsideTheirSupport) {
  const io::Scenario paper = io::paper_scenario();
  const io::MonteCarloSpec& spec = paper.common().montecarlo;
  ASSERT_FALSE(spec.dispersions.empty());
  EXPECT_NO_THROW(check_dispersions(paper));
  EXPECT_EQ(spec.gain, io::SampleGain::kNominal);  // the nominal design on every sample, by default
  EXPECT_FALSE(redesigns_each_sample(spec));
  io::MonteCarloSpec redesigned = spec;
  redesigned.gain = io::SampleGain::kRedesigned;
  EXPECT_TRUE(redesigns_each_sample(redesigned));  // an inertia moves the trim
  const auto overrides = sample_overrides(spec, spec.seed, 3, spec.samples);
  const io::Scenario sample = io::reparse_scenario(paper, overrides);
  ASSERT_TRUE(sample.common().start.has_value());
  const auto& d = spec.dispersions.front();
  EXPECT_EQ(d.key, "simulation.initial.alpha1");  // TOML tables list their keys sorted
  const sim::NamedValues& start = *sample.common().start;
  const auto alpha1 = std::find_if(start.begin(), start.end(), [](const auto& v) { return v.first == "alpha1"; });
  ASSERT_NE(alpha1, start.end());
  EXPECT_EQ(alpha1->second, std::stod(overrides.front().value));
}

TEST(FormationMonteCarlo, TheShippedDispersionsReachCraftByNameAndAxisByName) {
  // The same [montecarlo] table in a formation file: a start axis of one craft, and a craft's mass by its name.
  const io::Scenario three = io::load_scenario(std::string(EMFF_SOURCE_DIR) + "/scenarios/collinear_three.toml");
  const io::MonteCarloSpec& spec = three.common().montecarlo;
  ASSERT_EQ(spec.dispersions.size(), 3u);
  EXPECT_NO_THROW(check_dispersions(three));
  EXPECT_TRUE(is_plant_key(three, "spacecraft.west.mass_kg"));
  EXPECT_FALSE(is_plant_key(three, "spacecraft.west.position_m[0]"));  // the operating point
  EXPECT_FALSE(is_plant_key(three, "spin.period_s"));
  const auto overrides = sample_overrides(spec, spec.seed, 0, spec.samples);
  const io::Scenario sample = io::reparse_scenario(three, overrides);
  const io::FormationScenario& f = *sample.formation();
  for (const io::Override& o : overrides) {
    const double drawn = std::stod(o.value);
    if (o.key == "spacecraft.west.mass_kg") {
      const auto west = std::find_if(f.craft.begin(), f.craft.end(), [](const auto& c) { return c.name == "west"; });
      ASSERT_NE(west, f.craft.end());
      EXPECT_EQ(west->parameters.mass_kg, drawn);
    } else {
      const std::string axis = o.key.substr(std::string("simulation.initial.").size());
      ASSERT_TRUE(f.start.has_value());
      const auto it = std::find_if(f.start->begin(), f.start->end(), [&](const auto& v) { return v.first == axis; });
      ASSERT_NE(it, f.start->end()) << axis;
      EXPECT_EQ(it->second, drawn) << axis;
    }
  }
}

TEST(PaperMonteCarlo, ADispersionReachingARefusedValueIsRefusedNamingIt) {
  const std::string minimal =
      "[array]\nradius_m = 7.5\nspin_period_s = 7200.0\n[spacecraft]\nbody_mass_kg = 600.0\n"
      "body_inertia_kg_m2 = [7.0, 7.0, 10.0]\nwheel_mass_kg = 8.9\nwheel_inertia_kg_m2 = [0.08, 0.08, 0.1]\n"
      "[montecarlo.dispersions]\n\"spacecraft.body_mass_kg\" = { distribution = \"normal\", sigma = 300.0 }\n";
  const io::Scenario s = io::parse_scenario(minimal, "minimal.toml");
  ASSERT_EQ(s.common().montecarlo.dispersions.size(), 1u);
  EXPECT_EQ(s.common().montecarlo.dispersions[0].mean, 600.0);  // the nominal
  try {
    check_dispersions(s);
    FAIL() << "a support down to -300 kg was accepted";
  } catch (const io::ScenarioError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("spacecraft.body_mass_kg"), std::string::npos) << what;
    EXPECT_NE(what.find("-300"), std::string::npos) << what;
  }
}

TEST(GridAxis, ParsesFromTheRightAndKeepsTheEndsExact) {
  const GridAxis a = parse_grid_axis("lqr.input_weights[8]:0.1:10:5", "--param", true);
  EXPECT_EQ(a.name, "lqr.input_weights[8]");
  const auto v = a.values();
  ASSERT_EQ(v.size(), 5u);
  EXPECT_EQ(v.front(), 0.1);
  EXPECT_EQ(v.back(), 10.0);
  EXPECT_NEAR(v[2], 1.0, 1e-15);
  const GridAxis r = parse_grid_axis("r:-1.5:3:7", "--x");
  EXPECT_EQ(r.values()[2], 0.0);
  for (const char* bad : {"r:1:2", "r:2:1:3", "r:1:2:0", "r:nan:2:3", ":1:2:3", "r:1:1:3", "r:1:2:1"}) {
    EXPECT_THROW(parse_grid_axis(bad, "--x"), std::invalid_argument) << bad;
  }
  EXPECT_THROW(parse_grid_axis("x:-1:1:3", "--param", true), std::invalid_argument);
}

}  // namespace
}  // namespace emff::ensemble
