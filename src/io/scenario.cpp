#include "emff/io/scenario.hpp"

#include <fmt/format.h>

#include <stdexcept>

#include "toml_reader.hpp"

namespace emff::io {

Scenario::Scenario(PairScenario pair) : kind_(std::move(pair)) {}
Scenario::Scenario(FormationScenario formation) : kind_(std::move(formation)) {}

const ScenarioCommon& Scenario::common() const {
  return std::visit([](const auto& s) -> const ScenarioCommon& { return s; }, kind_);
}

ScenarioCommon& Scenario::common() {
  return std::visit([](auto& s) -> ScenarioCommon& { return s; }, kind_);
}

std::string Scenario::name() const { return is_pair() ? std::string("pair") : formation()->name; }

std::vector<std::string> Scenario::craft_names() const {
  return is_pair() ? std::vector<std::string>{"A", "B"} : formation()->craft_names();
}

bool Scenario::closed_loop() const { return is_pair() || formation()->control.has_value(); }

const std::map<std::string, double>& Scenario::cost_levels() const {
  if (is_pair()) return pair()->lqr.cost_levels;
  if (!formation()->control) {
    throw std::invalid_argument(fmt::format(
        "{}: an open-loop formation has nothing to design; give it a [spin] table (the steady spin) and a [control] "
        "table (docs/n-craft-control.md)",
        common().source));
  }
  return formation()->control->weights.cost_levels;
}

const std::string& Scenario::default_cost_level() const {
  if (is_pair()) return pair()->default_cost_level;
  (void)cost_levels();  // refuses an open-loop formation
  return formation()->control->default_cost_level;
}

std::string Scenario::checked_cost_level(const std::string& level) const {
  const std::string chosen = level.empty() ? default_cost_level() : level;
  const auto& levels = cost_levels();
  if (!levels.count(chosen)) {
    std::string names;
    for (const auto& [name, factor] : levels) names += (names.empty() ? "" : ", ") + name;
    throw std::invalid_argument(fmt::format("--cost {}: unknown cost level; the scenario has {}", chosen, names));
  }
  return chosen;
}

Scenario parse_scenario(std::string_view text, const std::string& source, std::span<const Override> overrides) {
  if (is_formation_scenario_text(text)) return parse_formation_scenario(text, source, overrides);
  return parse_pair_scenario(text, source, overrides);
}

Scenario load_scenario(const std::filesystem::path& path, std::span<const Override> overrides) {
  return parse_scenario(detail::read_scenario_file(path), path.string(), overrides);
}

std::string read_scenario_text(const std::filesystem::path& path) { return detail::read_scenario_file(path); }

Scenario reparse_scenario(const Scenario& scenario, std::span<const Override> more) {
  const ScenarioCommon& c = scenario.common();
  std::vector<Override> all = c.overrides;
  all.insert(all.end(), more.begin(), more.end());
  if (scenario.is_pair()) return parse_pair_scenario(c.file_text, c.source, all);
  return parse_formation_scenario(c.file_text, c.source, all);
}

}  // namespace emff::io
