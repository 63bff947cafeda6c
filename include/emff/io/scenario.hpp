#pragma once
/// Scenario files (TOML): the physical parameters and, later, designs and runs. Strict: an unknown key, a wrong
/// type or an out-of-range value is refused with the file, line, key and allowed range (docs/scenarios.md).
#include <filesystem>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "emff/control/lqr_weights.hpp"
#include "emff/ensemble/dispersion.hpp"
#include "emff/io/scenario_overrides.hpp"
#include "emff/model/parameters.hpp"
#include "emff/sim/closed_loop_simulation.hpp"
#include "emff/sizing/coil_design.hpp"

namespace emff::io {

/// A scenario refused: where (file, line; 0 when unknown), which key, what is allowed.
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(std::string source, int line, std::string key, std::string problem, std::string allowed);
  [[nodiscard]] const std::string& source() const { return source_; }
  [[nodiscard]] int line() const { return line_; }
  [[nodiscard]] const std::string& key() const { return key_; }
  [[nodiscard]] const std::string& allowed() const { return allowed_; }

 private:
  std::string source_, key_, allowed_;
  int line_;
};

/// A parsed, validated scenario.
struct Scenario {
  std::string source;     ///< file path, or "<embedded paper scenario>"
  std::string text;       ///< the scenario as run (hashed into reports): the file's text, or with overrides the
                          ///< document they produced, headed by a comment that lists them
  std::string file_text;  ///< the TOML text as read, before any override
  std::vector<Override> overrides;  ///< --set and the like, in the order applied
  model::TwoCraftParameters parameters;
  control::LqrWeights lqr;  ///< [lqr]: Tables 3-4 and the cost levels unless the file says otherwise
  std::string default_cost_level = "reasonable";  ///< [lqr] default_cost_level
  sim::SimulationOptions simulation;              ///< [simulation]: horizon, solver, limits, bounds, perturbation
  std::vector<double> offsets_percent = {10.0, 35.0, 40.0};  ///< [simulation] offsets_percent (the paper's runs)
  /// [simulation.initial]: the start of `emff simulate` when the command line gives none (default: Δr = 10 % of r0)
  std::optional<sim::InitialDeviation> initial_deviation;
  /// [coils]: each craft's coils as built (docs/near-field.md). Unset: no [coils] table (point dipoles, no design).
  std::optional<sizing::CoilDesign> coil_design;
  /// The plant's force model ([coils] force_model); when near field, simulation.near_field_coils holds the geometry.
  model::ForceModel force_model = model::ForceModel::kFarField;
  /// [montecarlo]: the dispersions of `emff montecarlo` (the paper scenario ships a documented default; none if the
  /// file has no such table). The means default to the scenario's nominal values (0 for an initial deviation).
  ensemble::MonteCarloSpec montecarlo;
};

/// Parses and validates TOML text with the overrides applied first; `source` names it in error messages, and an
/// overridden key's errors name its override's origin instead.
Scenario parse_scenario(std::string_view text, const std::string& source, std::span<const Override> overrides = {});
/// Reads a file and parses it; a missing or unreadable file, one that is not a regular file (a directory, a device)
/// or one larger than 1 MiB is a ScenarioError too, before anything is parsed.
Scenario load_scenario(const std::filesystem::path& path, std::span<const Override> overrides = {});
/// The text of a scenario file under the same rules, without parsing it.
std::string read_scenario_text(const std::filesystem::path& path);
/// The paper's scenario (scenarios/paper.toml, embedded at build time).
Scenario paper_scenario(std::span<const Override> overrides = {});
/// The same scenario again with more overrides after its own (a sweep value, a Monte Carlo sample's draws).
Scenario reparse_scenario(const Scenario& scenario, std::span<const Override> more);
/// The embedded text of scenarios/paper.toml.
std::string_view paper_scenario_text();

}  // namespace emff::io
