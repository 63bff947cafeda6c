// summary.json's contract (python/emff_report/summary.schema.json), checked by emff before it writes the file.
#include "emff/reproduction/summary_contract.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace emff::reproduction {
namespace {

using nlohmann::json;

/// The smallest summary the schema accepts, written from the schema's required lists (not from emff's output).
json minimal_summary() {
  return {{"emff_version", "0.0.0"},
          {"scenario", {{"source", "s.toml"}, {"sha256", std::string(64, 'a')}}},
          {"steps",
           json::array({{{"name", "parameters"}, {"sections", {"parameters"}}, {"ok", true}, {"wall_time_s", 0.1}}})},
          {"comparisons", json::array()},
          {"counts",
           {{"comparisons", 0},
            {"independent", 0},
            {"independent_pass", 0},
            {"independent_differ", 0},
            {"not_computed", 0}}},
          {"failures", json::array()},
          {"partial", false},
          {"figures", json::array()}};
}

std::string what_of(const json& summary) {
  try {
    (void)check_summary_text(summary.dump());
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(SummaryContract, TheMinimalSummaryConforms) { EXPECT_EQ(what_of(minimal_summary()), ""); }

TEST(SummaryContract, AMissingRequiredKeyIsNamed) {
  json s = minimal_summary();
  s.erase("counts");
  EXPECT_NE(what_of(s).find("summary.schema.json"), std::string::npos);
}

TEST(SummaryContract, AnUnknownKindSectionOrPathIsRefused) {
  const json row = {{"id", "x"},
                    {"section", "runs"},
                    {"kind", "independent"},
                    {"quantity", "q"},
                    {"unit", ""},
                    {"paper", nullptr},
                    {"paper_text", ""},
                    {"provenance", "Sec. V"},
                    {"ours", 1.0},
                    {"relative_difference", nullptr},
                    {"rule", "claim"},
                    {"tolerance", nullptr},
                    {"status", "pass"},
                    {"note", ""}};
  json s = minimal_summary();
  s["comparisons"].push_back(row);
  EXPECT_EQ(what_of(s), "") << "a well-formed row";
  for (const auto& [key, bad] : {std::pair<std::string, json>{"kind", "guess"},
                                 {"section", "Open-loop spectrum"},
                                 {"status", "reported"},
                                 {"rule", "vibes"}}) {
    json t = minimal_summary();
    json r = row;
    r[key] = bad;
    t["comparisons"].push_back(r);
    EXPECT_NE(what_of(t), "") << key << " = " << bad;
  }
  json t = minimal_summary();
  t["figures"].push_back({{"name", "../x"}, {"section", "runs"}, {"kind", "boundary"}, {"caption", ""}});
  EXPECT_NE(what_of(t), "") << "a figure name is a file name";
}

TEST(SummaryContract, NonFiniteNumbersAreCheckedAsTheyAreWritten) {
  // NaN is written as null: a required number that is NaN in memory does not conform on disk.
  json s = minimal_summary();
  s["steps"][0]["wall_time_s"] = NAN;  // the schema allows null here
  EXPECT_EQ(what_of(s), "");
  s["counts"]["independent"] = NAN;  // an integer is required
  EXPECT_NE(what_of(s), "");
}

TEST(SummaryContract, TheEmbeddedSchemaIsTheRenderersFile) {
  std::ifstream file(EMFF_SOURCE_DIR "/python/emff_report/summary.schema.json");
  std::stringstream text;
  text << file.rdbuf();
  const json on_disk = json::parse(text.str());
  EXPECT_EQ(on_disk["$schema"], "http://json-schema.org/draft-07/schema#");
  // A summary that breaks a rule only the file states (the figure kinds) is refused by the embedded copy.
  json s = minimal_summary();
  s["figures"].push_back({{"name", "f"},
                          {"section", "runs"},
                          {"kind", on_disk["definitions"]["figure"]["properties"]["kind"]["enum"][0]},
                          {"caption", ""}});
  EXPECT_EQ(what_of(s), "");
  s["figures"][0]["kind"] = "hologram";
  EXPECT_NE(what_of(s), "");
}

}  // namespace
}  // namespace emff::reproduction
