#pragma once
/// `--set KEY=VALUE`: a change to one scenario key by its dotted path, applied to the TOML document before it is
/// validated, so that an override is checked exactly like the file (same rules, same ranges, same unknown-key
/// refusal) and its errors name the override instead of a file line (docs/ensembles.md). Sweeps and Monte Carlo
/// samples change the scenario through the same path.
#include <string>
#include <string_view>
#include <vector>

namespace emff::io {

/// One override. `key` is a dotted path of bare TOML keys (A-Z a-z 0-9 _ -), the last one optionally indexed:
/// "array.radius_m", "lqr.cost_levels.cheap", "lqr.input_weights[8]", "spacecraft.body_inertia_kg_m2[2]",
/// "simulation.initial.alpha1". `value` is TOML value syntax ("7.5", "1e-3", "true", "[7.0, 7.0, 10.0]",
/// "\"adams\""); a value that is not TOML is taken as a string, so that `--set simulation.method=adams` works unquoted.
struct Override {
  std::string key;
  std::string value;
  /// How error messages name it: "--set KEY=VALUE" for the command line, or e.g. "montecarlo sample 17: KEY=VALUE".
  std::string origin;
};

/// Splits "KEY=VALUE" (from --set); throws ScenarioError (source "--set ...") when there is no '=' or the key is not
/// a valid dotted path.
Override parse_override(std::string_view assignment);

/// An override of `key` with a number, printed to round-trip exactly (17 significant digits).
Override number_override(const std::string& key, double value, const std::string& origin);

/// The components of a dotted path and the index on its last component (-1 if none); throws ScenarioError naming
/// `origin` for an empty component, a character outside the bare-key set or a malformed index.
struct OverridePath {
  std::vector<std::string> components;
  long index = -1;
};
OverridePath parse_override_path(const std::string& key, const std::string& origin);

}  // namespace emff::io
