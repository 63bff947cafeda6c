#pragma once
// The report's "paper vs emff" rows (internal to emff reproduce): one comparison, its JSON, and the two ways rows
// are made (a number with a tolerance, a claim that holds or not).
#include <nlohmann/json.hpp>

#include <cmath>
#include <optional>
#include <string>

namespace emff::io::detail {

using nlohmann::json;

/// One row of the report's "paper vs emff" tables.
struct Comparison {
  std::string id, section, quantity, unit, paper_text;
  std::optional<double> paper;
  json ours;
  std::optional<double> tolerance;  ///< relative; pass when |ours − paper| ≤ tolerance·|paper|
  std::string status;               ///< "pass", "differs" or "reported"
  std::string note;
};

inline json to_json(const Comparison& c) {
  std::optional<double> difference;
  if (c.paper && c.ours.is_number() && *c.paper != 0.0)
    difference = (c.ours.get<double>() - *c.paper) / std::abs(*c.paper);
  return {{"id", c.id},
          {"section", c.section},
          {"quantity", c.quantity},
          {"unit", c.unit},
          {"paper", c.paper ? json(*c.paper) : json(nullptr)},
          {"paper_text", c.paper_text},
          {"ours", c.ours},
          {"relative_difference", difference ? json(*difference) : json(nullptr)},
          {"tolerance", c.tolerance ? json(*c.tolerance) : json(nullptr)},
          {"status", c.status},
          {"note", c.note}};
}

/// A numeric comparison whose status follows from the tolerance.
inline Comparison numeric(std::string id, std::string section, std::string quantity, std::string unit, double paper,
                   std::string paper_text, double ours, double tolerance, std::string note = "") {
  const bool pass = std::abs(ours - paper) <= tolerance * std::abs(paper);
  return {std::move(id), std::move(section), std::move(quantity),       std::move(unit), std::move(paper_text), paper,
          ours,          tolerance,          pass ? "pass" : "differs", std::move(note)};
}

/// A yes/no or text comparison.
inline Comparison claim(std::string id, std::string section, std::string quantity, std::string paper_text, json ours,
                 bool agrees, std::string note = "") {
  return {std::move(id),
          std::move(section),
          std::move(quantity),
          "",
          std::move(paper_text),
          std::nullopt,
          std::move(ours),
          std::nullopt,
          agrees ? "pass" : "differs",
          std::move(note)};
}

}  // namespace emff::io::detail
