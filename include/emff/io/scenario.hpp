#pragma once
/// A scenario of either kind: the paper's pair (io/pair_scenario.hpp) or a formation (io/formation_scenario.hpp),
/// told apart by a top-level [formation] table. Every closed-loop command and analysis takes this one type; what the
/// two kinds share (the run's settings and start, the limits, the coils, the dispersions) is its common() part, read
/// from the same keys (docs/scenarios.md).
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "emff/io/formation_scenario.hpp"
#include "emff/io/pair_scenario.hpp"
#include "emff/io/scenario_common.hpp"

namespace emff::io {

class Scenario {
 public:
  Scenario(PairScenario pair);            // NOLINT(google-explicit-constructor): every pair scenario is a scenario
  Scenario(FormationScenario formation);  // NOLINT(google-explicit-constructor)

  [[nodiscard]] bool is_pair() const { return std::holds_alternative<PairScenario>(kind_); }
  [[nodiscard]] bool is_formation() const { return !is_pair(); }
  /// The pair's or the formation's own part (nullptr for the other kind).
  [[nodiscard]] const PairScenario* pair() const { return std::get_if<PairScenario>(&kind_); }
  [[nodiscard]] const FormationScenario* formation() const { return std::get_if<FormationScenario>(&kind_); }
  [[nodiscard]] const ScenarioCommon& common() const;
  [[nodiscard]] ScenarioCommon& common();

  /// "paper" (the paper's kind of file: a pair in the paper's coordinates) or "formation".
  [[nodiscard]] const char* kind() const { return is_pair() ? "paper" : "formation"; }
  /// The pair's "pair", a formation's [formation] name: what names a run's files.
  [[nodiscard]] std::string name() const;
  [[nodiscard]] std::vector<std::string> craft_names() const;
  /// False for an open-loop formation (no [spin]): it has nothing to design or run closed loop.
  [[nodiscard]] bool closed_loop() const;
  /// The cost levels (name → factor on every input weight) and the default one. Throws std::invalid_argument for an
  /// open-loop formation.
  [[nodiscard]] const std::map<std::string, double>& cost_levels() const;
  [[nodiscard]] const std::string& default_cost_level() const;
  /// `level`, or the default when empty; throws std::invalid_argument naming the scenario's levels for an unknown one.
  [[nodiscard]] std::string checked_cost_level(const std::string& level) const;

 private:
  std::variant<PairScenario, FormationScenario> kind_;
};

/// Parses and validates TOML text of either kind, with the overrides applied first (checked like the file); `source`
/// names it in error messages. Throws ScenarioError.
Scenario parse_scenario(std::string_view text, const std::string& source, std::span<const Override> overrides = {});
/// Reads a file and parses it; a missing or unreadable file, one that is not a regular file (a directory, a device)
/// or one larger than 1 MiB is a ScenarioError too, before anything is parsed.
Scenario load_scenario(const std::filesystem::path& path, std::span<const Override> overrides = {});
/// The text of a scenario file under the same rules, without parsing it.
std::string read_scenario_text(const std::filesystem::path& path);
/// The same scenario again with more overrides after its own (a sweep value, a Monte Carlo sample's draws).
Scenario reparse_scenario(const Scenario& scenario, std::span<const Override> more);

}  // namespace emff::io
