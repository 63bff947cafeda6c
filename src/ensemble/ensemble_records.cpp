#include "emff/ensemble/ensemble_records.hpp"

#include <algorithm>

#include "emff/io/digest.hpp"
#include "emff/io/json.hpp"
#include "emff/version.hpp"

namespace emff::ensemble {

nlohmann::json ensemble_header(const char* kind, const ClosedLoopCase& nominal, const std::string& level) {
  const io::Scenario& s = nominal.scenario;
  return {{"kind", kind},
          {"emff_version", kVersion},
          {"scenario_sha256", io::sha256_hex(s.common().text)},
          {"scenario_kind", s.kind()},
          {"formation", s.is_formation() ? nlohmann::json(s.name()) : nlohmann::json()},
          {"cost", level}};
}

nlohmann::json ensemble_summary(const io::Scenario& scenario, nlohmann::json header) {
  header.erase("emff_version");
  header["scenario"] = scenario.common().source;
  return header;
}

OutcomeCounts count_outcomes(const std::vector<nlohmann::json>& records) {
  OutcomeCounts counts;
  for (const auto& r : records) {
    counts.converged += r["converged"].get<bool>() ? 1 : 0;
    const std::string outcome = r["outcome"].get<std::string>();
    ++counts.by_outcome[outcome];
    const bool has_cause = r.contains("cause") && r["cause"].is_object() && r["cause"].contains("kind");
    ++counts.by_outcome_and_cause[outcome][has_cause ? r["cause"]["kind"].get<std::string>() : "none"];
  }
  return counts;
}

std::string records_csv(const std::vector<nlohmann::json>& records, std::span<const std::string> columns) {
  auto last_part = [](const std::string& column) {
    const auto slash = column.find('/');
    return slash == std::string::npos ? column : column.substr(slash + 1);
  };
  // A column below "values" (a Monte Carlo sample's drawn values) is headed by the scenario key alone; another nested
  // one by both parts ("cause/kind": cause_kind).
  auto header = [&](const std::string& column) {
    if (column.rfind("values/", 0) == 0) return last_part(column);
    std::string h = column;
    std::replace(h.begin(), h.end(), '/', '_');
    return h;
  };
  std::string csv = "index";
  for (const auto& column : columns) csv += ',' + header(column);
  csv += '\n';
  for (const auto& r : records) {
    csv += std::to_string(r["index"].get<long>());
    for (const auto& column : columns) {
      csv += ',';
      const auto slash = column.find('/');
      const nlohmann::json* object = &r;
      if (slash != std::string::npos) {
        const auto outer = r.find(column.substr(0, slash));
        object = outer != r.end() && outer->is_object() ? &*outer : nullptr;
      }
      if (object == nullptr) continue;
      const auto cell = object->find(last_part(column));
      if (cell != object->end()) csv += io::csv_cell(*cell);
    }
    csv += '\n';
  }
  return csv;
}

}  // namespace emff::ensemble
