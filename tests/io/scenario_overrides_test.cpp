// --set KEY=VALUE: applied before validation, so an override is checked exactly like the file, and its errors name
// the override instead of a file line.
#include "emff/io/scenario_overrides.hpp"

#include <gtest/gtest.h>

#include <string>

#include "emff/io/pair_scenario.hpp"

namespace emff::io {
namespace {

PairScenario with(std::initializer_list<const char*> sets) {
  std::vector<Override> overrides;
  for (const char* s : sets) overrides.push_back(parse_override(s));
  return paper_scenario(overrides);
}

/// The paper's text with one line replaced, as a user's file.
std::string paper_with_line(const std::string& from, const std::string& to) {
  std::string text(paper_scenario_text());
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return text.replace(at, from.size(), to);
}

/// The message without its "source[:line]: " prefix: what the file and the override must have in common.
std::string without_source(const ScenarioError& e, const std::string& source) {
  std::string what = e.what();
  const auto colon = what.find(": ", source.size());
  return what.substr(colon + 2);
}

TEST(ScenarioOverrides, SetNumbersEntriesAndNewKeys) {
  const PairScenario s = with({"array.radius_m=10", "lqr.input_weights[8]=0.3", "simulation.initial.alpha1=0.05",
                               "simulation.method=adams", "lqr.cost_levels.cheap=0.02"});
  EXPECT_EQ(s.parameters.radius_m, 10.0);
  EXPECT_EQ(s.lqr.input_weight(8, 8), 0.3);
  ASSERT_TRUE(s.start.has_value());
  EXPECT_EQ(*s.start, (sim::NamedValues{{"alpha1", 0.05}}));
  EXPECT_EQ(s.simulation.integrator.method, sim::Method::kAdams);
  EXPECT_EQ(s.lqr.cost_levels.at("cheap"), 0.02);
  EXPECT_EQ(s.overrides.size(), 5u);
  EXPECT_NE(s.text.find("lqr.input_weights[8] = 0.3"), std::string::npos);  // the report keeps what ran
  EXPECT_EQ(s.file_text, paper_scenario_text());
  // The effective text parses back to the same scenario.
  const PairScenario again = parse_pair_scenario(s.text, "effective");
  EXPECT_EQ(again.parameters.radius_m, 10.0);
  EXPECT_EQ(again.lqr.input_weight(8, 8), 0.3);
}

TEST(ScenarioOverrides, AnOutOfRangeValueIsRefusedAsTheFileIs) {
  try {
    (void)parse_pair_scenario(paper_with_line("radius_m = 7.5", "radius_m = -1"), "user.toml");
    FAIL();
  } catch (const ScenarioError& from_file) {
    try {
      (void)with({"array.radius_m=-1"});
      FAIL();
    } catch (const ScenarioError& from_set) {
      EXPECT_EQ(from_set.source(), "--set array.radius_m=-1");
      EXPECT_EQ(from_set.line(), 0);
      EXPECT_EQ(from_set.key(), from_file.key());
      EXPECT_EQ(from_set.allowed(), from_file.allowed());
      EXPECT_EQ(without_source(from_set, from_set.source()), without_source(from_file, "user.toml:6"));
    }
  }
}

TEST(ScenarioOverrides, AnUnknownKeyIsRefusedAsTheFileIs) {
  try {
    (void)with({"array.radius=7"});
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.key(), "array.radius");
    EXPECT_EQ(e.source(), "--set array.radius=7");
    EXPECT_NE(std::string(e.what()).find("unknown key"), std::string::npos) << e.what();
  }
  try {
    (void)with({"nosuchtable.key=1"});
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.source(), "--set nosuchtable.key=1");
  }
}

TEST(ScenarioOverrides, ABadEntryIsNamedByItsOverrideAndAnotherEntryByTheFile) {
  try {
    (void)with({"lqr.input_weights[8]=-3"});
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.source(), "--set lqr.input_weights[8]=-3");
    EXPECT_NE(std::string(e.what()).find("input_weights[8] = -3 is out of range"), std::string::npos) << e.what();
  }
}

TEST(ScenarioOverrides, ReplacingAWholeTableIsBlamedOnTheOverride) {
  try {
    (void)with({"array={}"});
    FAIL();
  } catch (const ScenarioError& e) {
    EXPECT_EQ(e.source(), "--set array={}");  // not the file, which has radius_m
    EXPECT_EQ(e.key(), "array.radius_m");
  }
}

TEST(ScenarioOverrides, MalformedOverridesAreRefused) {
  for (const char* bad :
       {"array.radius_m", "=3", "array..radius_m=3", "array.radius m=3", "a.b[x]=1", "a.b[-1]=1", "array.radius_m="}) {
    EXPECT_THROW(parse_override(bad), ScenarioError) << bad;
  }
  EXPECT_THROW(with({"lqr.input_weights[12]=1"}), ScenarioError);                  // index out of range
  EXPECT_THROW(with({"array.radius_m.x=1"}), ScenarioError);                       // through a number
  EXPECT_THROW(with({"lqr.state_weight_matrix[0]=1"}), ScenarioError);             // no such array in the file
  EXPECT_THROW(with({"array.radius_m=\"far\""}), ScenarioError);                   // a string where a number goes
  EXPECT_THROW(with({"array.radius_m=7.5\nspin_rate_rad_s = 1"}), ScenarioError);  // no smuggled keys
}

}  // namespace
}  // namespace emff::io
