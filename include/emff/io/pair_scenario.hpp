#pragma once
/// The paper's kind of scenario file (TOML; scenarios/paper.toml): two identical craft spinning about their centre
/// ([array], [spacecraft], [model]), the paper's LQR weights ([lqr]), and the keys every closed-loop scenario shares
/// (io/scenario_common.hpp). Strict: an unknown key, a wrong type or an out-of-range value is refused with the file,
/// line, key and allowed range (docs/scenarios.md).
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "emff/control/lqr_weights.hpp"
#include "emff/io/scenario_common.hpp"
#include "emff/model/parameters.hpp"

namespace emff::io {

/// A parsed, validated scenario of the paper's kind.
struct PairScenario : ScenarioCommon {
  model::TwoCraftParameters parameters;
  control::LqrWeights lqr;  ///< [lqr]: Tables 3-4 and the cost levels unless the file says otherwise
  std::string default_cost_level = "reasonable";  ///< [lqr] default_cost_level
};

/// Parses and validates TOML text with the overrides applied first; `source` names it in error messages, and an
/// overridden key's errors name its override's origin instead.
PairScenario parse_pair_scenario(std::string_view text, const std::string& source,
                                 std::span<const Override> overrides = {});
/// The paper's scenario (scenarios/paper.toml, embedded at build time).
PairScenario paper_scenario(std::span<const Override> overrides = {});
/// The embedded text of scenarios/paper.toml.
std::string_view paper_scenario_text();
/// The name error messages give the embedded paper scenario.
inline constexpr const char* kEmbeddedPaperScenarioName = "<embedded paper scenario>";

}  // namespace emff::io
