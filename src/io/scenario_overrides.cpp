#include "emff/io/scenario_overrides.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>

#include "emff/io/scenario.hpp"
#include "override_document.hpp"

namespace emff::io {
namespace {

constexpr const char* kPathRule =
    "a dotted path of keys from A-Z a-z 0-9 _ -, the last optionally indexed, e.g. lqr.input_weights[8]";
constexpr std::size_t kMaxOverrideBytes = 4096;  // a key and a value typed on a command line

bool is_bare_key(const std::string& s) {
  if (s.empty()) return false;
  for (const char c : s) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

}  // namespace

OverridePath parse_override_path(const std::string& key, const std::string& origin) {
  if (key.size() > 256)
    throw ScenarioError(origin, 0, "(override)", "the key is longer than 256 characters", kPathRule);
  OverridePath path;
  std::string rest = key;
  if (!rest.empty() && rest.back() == ']') {
    const auto open = rest.rfind('[');
    if (open == std::string::npos) throw ScenarioError(origin, 0, key, "an index needs '[' and ']'", kPathRule);
    const std::string digits = rest.substr(open + 1, rest.size() - open - 2);
    long index = -1;
    const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), index);
    if (digits.empty() || ec != std::errc() || ptr != digits.data() + digits.size() || index < 0) {
      throw ScenarioError(origin, 0, key, fmt::format("\"[{}]\" is not an index", digits),
                          "a whole number >= 0 in brackets");
    }
    path.index = index;
    rest = rest.substr(0, open);
  }
  std::size_t start = 0;
  while (true) {
    const auto dot = rest.find('.', start);
    const std::string part = rest.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!is_bare_key(part)) {
      throw ScenarioError(origin, 0, key.empty() ? "(override)" : key,
                          part.empty() ? "an empty key component" : fmt::format("\"{}\" is not a bare key", part),
                          kPathRule);
    }
    path.components.push_back(part);
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return path;
}

Override parse_override(std::string_view assignment) {
  const std::string text(assignment.substr(0, std::min(assignment.size(), kMaxOverrideBytes)));
  const std::string origin = "--set " + text;
  if (assignment.size() > kMaxOverrideBytes) {
    throw ScenarioError(origin, 0, "(override)", "longer than 4096 characters", "KEY=VALUE");
  }
  const auto eq = text.find('=');
  if (eq == std::string::npos) {
    throw ScenarioError(origin, 0, "(override)", "expected KEY=VALUE", std::string("KEY is ") + kPathRule);
  }
  Override o{text.substr(0, eq), text.substr(eq + 1), origin};
  parse_override_path(o.key, o.origin);  // refuse a malformed key now, before any file is read
  if (o.value.empty()) throw ScenarioError(origin, 0, o.key, "the value is empty", "a TOML value: 7.5, true, \"bdf\"");
  return o;
}

Override number_override(const std::string& key, double value, const std::string& origin) {
  if (!std::isfinite(value)) throw ScenarioError(origin, 0, key, "the value is not finite", "a finite number");
  return {key, fmt::format("{:.17g}", value), origin};
}

}  // namespace emff::io
