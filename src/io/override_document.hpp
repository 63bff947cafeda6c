#pragma once
// Applying --set overrides to a parsed TOML document (before validation), and reading values at dotted paths.
#include <toml++/toml.h>

#include <map>
#include <optional>
#include <span>
#include <string>

#include "emff/io/scenario_common.hpp"
#include "emff/io/scenario_overrides.hpp"

namespace emff::io::detail {

/// Where an overridden key's value came from: dotted key ("lqr.input_weights[8]" for an element) → origin. The
/// readers name the origin instead of a file line when such a key is refused.
using OverrideOrigins = std::map<std::string, std::string>;

/// Applies the overrides in order. Missing tables on the way are created (so that a key the file leaves at its
/// default can be set); an indexed key needs its array to be in the document. Throws ScenarioError naming the
/// override's origin for a path through a non-table, an index out of range, or a value that is not one TOML value.
void apply_overrides(toml::table& document, std::span<const Override> overrides, OverrideOrigins& origins);

/// The number at a dotted (optionally indexed) path, if the document has one there.
std::optional<double> number_at(const toml::table& document, const std::string& key);

/// The document as TOML text, headed by a comment listing the overrides: what a report stores as the scenario it ran.
std::string effective_text(const toml::table& document, std::span<const Override> overrides);

/// A scenario's text parsed and overridden, ready for its reader: the document, where each overridden key came
/// from, and the common identity fields (source, file_text, overrides, text) filled in `common`. Throws ScenarioError
/// for a syntax error (with the file and line) or a refused override.
struct OpenedDocument {
  toml::table document;
  OverrideOrigins origins;
};
OpenedDocument open_document(std::string_view text, const std::string& source, std::span<const Override> overrides,
                             ScenarioCommon& common);

}  // namespace emff::io::detail
