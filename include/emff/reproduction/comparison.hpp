#pragma once
/// One row of the report's "paper vs emff" tables: a published number or claim beside emff's, with the kind of
/// evidence the row is (so that the headline counts only what is independent), its tolerance and its status.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace emff::reproduction {

/// The report's sections, in order (the renderer draws them in this order; summary.schema.json lists them).
enum class Section {
  kParameters,
  kTrim,
  kOpenLoop,
  kControllability,
  kLqr,
  kRuns,
  kSaturation,
  kBoundary,
  kRoa,
  kRobustness,
  kStiffening,
  kCoil,
  kNCraft
};
/// "parameters", "trim", "open_loop", "controllability", "lqr", "runs", "saturation", "boundary", "roa",
/// "robustness", "stiffening", "coil", "n_craft".
const char* to_string(Section section);

/// What agreement in a row proves.
enum class ComparisonKind {
  kInput,        ///< the paper's input echoed back (Tables 2-4, the offsets): differs only if the scenario changed it
  kIdentity,     ///< emff's formula evaluated twice (the same closed form on both sides): a check of the plumbing
  kOwnBar,       ///< emff's own accuracy bar (the Riccati residual): the paper reports no such number
  kIndependent,  ///< emff's result against the paper's by another route (a simulation, an eigenvalue solver, ...)
};
/// "input", "identity", "own_bar", "independent".
const char* to_string(ComparisonKind kind);

struct Comparison {
  std::string id;
  Section section = Section::kParameters;
  ComparisonKind kind = ComparisonKind::kIndependent;
  std::string quantity, unit;
  std::optional<double> paper;      ///< the paper's number, when it states one
  std::string paper_text;           ///< how the paper states it, e.g. "between 35 % and 40 %"
  std::string provenance;           ///< where in the paper: "Table 2", "Eq. 73", "Sec. V, Fig. 7", ...
  nlohmann::json ours;              ///< emff's value: a number, text, or null when it could not be computed
  std::string rule;                 ///< "relative", "order_of_magnitude" or "claim"
  std::optional<double> tolerance;  ///< for "relative": pass when |ours − paper| ≤ tolerance · |paper|
  std::string status;               ///< "pass", "differs" or "not computed"
  std::string note;
};

/// The summary.json row: every field above plus the relative difference.
nlohmann::json to_json(const Comparison& comparison);

}  // namespace emff::reproduction
