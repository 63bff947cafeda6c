#pragma once
/// What every ensemble (`emff roa`, `sweep`, `montecarlo`) writes the same way: the header fields that name the
/// scenario and design it ran, the summary's frame, the count of outcomes over its records, and its CSV table of
/// record fields. Records are the journal's JSON objects (io::run_record and the ensemble's own keys).
#include <map>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "emff/ensemble/closed_loop_case.hpp"

namespace emff::ensemble {

/// The header fields every ensemble starts with: its kind, the emff version, the scenario's digest and kind, the
/// formation's name (null for the pair) and the cost level of the design.
nlohmann::json ensemble_header(const char* kind, const ClosedLoopCase& nominal, const std::string& level);

/// A summary's frame: the header without the emff version (so that a summary depends on the numbers alone) and
/// the scenario's source.
nlohmann::json ensemble_summary(const io::Scenario& scenario, nlohmann::json header);

/// How many records converged, and how many ended in each outcome.
struct OutcomeCounts {
  long converged = 0;
  std::map<std::string, long> by_outcome;
  /// outcome → cause kind (docs/simulation.md, "Causes"; "none" where the record has no cause) → count.
  std::map<std::string, std::map<std::string, long>> by_outcome_and_cause;
};
OutcomeCounts count_outcomes(const std::vector<nlohmann::json>& records);

/// One CSV row per record: "index", then each of `columns` (a record key, or "a/b" for key b of the record's object
/// a), empty where the record has none. The header row names a column by its key ("a_b" for "a/b"; a drawn value
/// "values/<key>" by its scenario key alone).
std::string records_csv(const std::vector<nlohmann::json>& records, std::span<const std::string> columns);

}  // namespace emff::ensemble
