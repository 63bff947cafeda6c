// libFuzzer target: the formation-scenario reader (io::parse_formation_scenario) on arbitrary bytes. Every input must
// either load or be refused with io::ScenarioError; any other exception, a crash or a sanitizer report is a finding.
// Seed corpus: scenarios/ (scripts/fuzz).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string_view>

#include "emff/io/formation_scenario.hpp"
#include "emff/io/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const emff::io::FormationScenario scenario = emff::io::parse_formation_scenario(text, "fuzz.toml");
    if (scenario.craft.size() < 2) std::abort();  // the reader promises at least two craft
    (void)emff::io::is_formation_scenario_text(text);
  } catch (const emff::io::ScenarioError&) {
    // the expected refusal
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parse_formation_scenario threw something other than ScenarioError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
