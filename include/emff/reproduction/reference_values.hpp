#pragma once
/// The paper's published values and claims, in one table with their provenance, tolerance and kind (the rows of the
/// report). A value that depends on the scenario (a closed form evaluated for its parameters) has no number here;
/// the step that compares supplies it. Ids with "{level}" are one row per cost level.
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "emff/reproduction/comparison.hpp"

namespace emff::reproduction {

/// How a numeric row passes.
enum class Rule {
  kRelative,          ///< |ours − paper| ≤ tolerance · |paper|
  kOrderOfMagnitude,  ///< within a factor √10 of the paper's (the paper says "about" or "~")
  kClaim,             ///< a yes/no or text claim; the step decides
};

struct ReferenceValue {
  std::string id;  ///< may hold "{level}"
  Section section;
  ComparisonKind kind;
  std::string quantity;  ///< may hold "{level}"
  std::string unit;
  std::optional<double> value;  ///< the paper's number; unset when evaluated for the scenario or a claim
  std::string text;             ///< how the paper states it
  std::string provenance;       ///< where in the paper
  Rule rule = Rule::kRelative;
  std::optional<double> tolerance;  ///< for kRelative
  std::string note;                 ///< why the tolerance or rule, or what a difference means
};

const std::vector<ReferenceValue>& reference_values();

/// The row for `id` (with "{level}" replaced by level). Throws std::logic_error for an id not in the table.
ReferenceValue reference(std::string_view id, const std::string& level = "");

/// A numeric row: the paper's value is ref.value, or `paper` when the row is evaluated for the scenario. A
/// non-finite `ours` differs.
Comparison compare(const ReferenceValue& ref, double ours, std::optional<double> paper = std::nullopt,
                   const std::string& note = "");
/// A claim row: passes exactly when `agrees`.
Comparison compare_claim(const ReferenceValue& ref, nlohmann::json ours, bool agrees, const std::string& note = "");
/// A row whose step failed: ours is null, the status "not computed", the note the cause.
Comparison not_computed(const ReferenceValue& ref, const std::string& cause);

}  // namespace emff::reproduction
