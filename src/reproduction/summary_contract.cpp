#include "emff/reproduction/summary_contract.hpp"

// GCC 12 reports false positives inside libstdc++ for valijson's use of std::string and std::regex: -Wrestrict
// (GCC bug 105329, fixed in GCC 13) and, at -O1 with the sanitizers, -Wmaybe-uninitialized in std::function within
// the regex compiler (GCC bug 105562). This file only, and only those two warnings.
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ == 12
#pragma GCC diagnostic ignored "-Wrestrict"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <fmt/format.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>  // std::runtime_error: an internal error (exit 1), not a numerical one
#include <valijson/adapters/nlohmann_json_adapter.hpp>
#include <valijson/schema.hpp>
#include <valijson/schema_parser.hpp>
#include <valijson/validator.hpp>

#include "emff/reproduction/summary_schema.hpp"

namespace emff::reproduction {

namespace {

/// Parsed once (the schema is not copyable): the embedded draft-07 text.
std::unique_ptr<valijson::Schema> parse_summary_schema() {
  auto parsed = std::make_unique<valijson::Schema>();
  const nlohmann::json document = nlohmann::json::parse(detail::kSummarySchemaJson);
  valijson::SchemaParser parser(valijson::SchemaParser::kDraft7);
  valijson::adapters::NlohmannJsonAdapter adapter(document);
  parser.populateSchema(adapter, *parsed);
  return parsed;
}

const valijson::Schema& summary_schema() {
  static const std::unique_ptr<valijson::Schema> schema = parse_summary_schema();
  return *schema;
}

}  // namespace

const std::string& check_summary_text(const std::string& text) {
  const nlohmann::json document = nlohmann::json::parse(text);
  valijson::Validator validator;
  valijson::ValidationResults results;
  valijson::adapters::NlohmannJsonAdapter adapter(document);
  if (validator.validate(summary_schema(), adapter, &results)) return text;
  std::string problems;
  valijson::ValidationResults::Error error;
  int shown = 0;
  while (results.popError(error) && shown < 20) {
    std::string where;
    for (const std::string& part : error.context) where += part;
    problems += fmt::format("\n  {}: {}", where, error.description);
    ++shown;
  }
  throw std::runtime_error("emff's summary.json does not follow summary.schema.json:" + problems);
}

}  // namespace emff::reproduction
