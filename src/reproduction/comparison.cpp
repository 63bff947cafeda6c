#include "emff/reproduction/comparison.hpp"

#include <cmath>

namespace emff::reproduction {

const char* to_string(Section section) {
  switch (section) {
    case Section::kParameters:
      return "parameters";
    case Section::kTrim:
      return "trim";
    case Section::kOpenLoop:
      return "open_loop";
    case Section::kControllability:
      return "controllability";
    case Section::kLqr:
      return "lqr";
    case Section::kRuns:
      return "runs";
    case Section::kSaturation:
      return "saturation";
    case Section::kBoundary:
      return "boundary";
    case Section::kRoa:
      return "roa";
    case Section::kRobustness:
      return "robustness";
    case Section::kStiffening:
      return "stiffening";
    case Section::kCoil:
      return "coil";
    case Section::kNCraft:
      return "n_craft";
  }
  return "unknown";
}

const char* to_string(ComparisonKind kind) {
  switch (kind) {
    case ComparisonKind::kInput:
      return "input";
    case ComparisonKind::kIdentity:
      return "identity";
    case ComparisonKind::kOwnBar:
      return "own_bar";
    case ComparisonKind::kIndependent:
      return "independent";
  }
  return "unknown";
}

nlohmann::json to_json(const Comparison& c) {
  using nlohmann::json;
  std::optional<double> difference;
  if (c.paper && c.ours.is_number() && *c.paper != 0.0)
    difference = (c.ours.get<double>() - *c.paper) / std::abs(*c.paper);
  return {{"id", c.id},
          {"section", to_string(c.section)},
          {"kind", to_string(c.kind)},
          {"quantity", c.quantity},
          {"unit", c.unit},
          {"paper", c.paper ? json(*c.paper) : json(nullptr)},
          {"paper_text", c.paper_text},
          {"provenance", c.provenance},
          {"ours", c.ours},
          {"relative_difference", difference ? json(*difference) : json(nullptr)},
          {"rule", c.rule},
          {"tolerance", c.tolerance ? json(*c.tolerance) : json(nullptr)},
          {"status", c.status},
          {"note", c.note}};
}

}  // namespace emff::reproduction
