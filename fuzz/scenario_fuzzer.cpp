// libFuzzer target: the paper-scenario reader (io::parse_pair_scenario) on arbitrary bytes. Every input must either
// load or be refused with io::ScenarioError (file, line, key, allowed range); any other exception, a crash or a
// sanitizer report is a finding. Seed corpus: scenarios/ (scripts/fuzz).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string_view>

#include "emff/io/pair_scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const emff::io::PairScenario scenario = emff::io::parse_pair_scenario(text, "fuzz.toml");
    // A loaded scenario must be physical: the ranges promise finite, positive parameters.
    if (!(scenario.parameters.radius_m > 0) || !(scenario.parameters.craft_a.body_mass_kg > 0)) std::abort();
  } catch (const emff::io::ScenarioError&) {
    // the expected refusal
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parse_pair_scenario threw something other than ScenarioError: %s\n", e.what());
    std::abort();
  }
  return 0;
}
