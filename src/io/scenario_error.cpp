#include "emff/io/scenario_error.hpp"

#include <fmt/format.h>

namespace emff::io {

namespace {

/// Control characters from a hostile file (newlines, terminal escapes) shown as \n, \x1b, ...: an error message is
/// one line and never drives the user's terminal.
std::string printable(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (byte < 0x20 || byte == 0x7f) {
      out += fmt::format("\\x{:02x}", byte);
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

ScenarioError::ScenarioError(std::string source, int line, std::string key, std::string problem, std::string allowed)
    : std::runtime_error(fmt::format("{}{}: {}: {} (allowed: {})", printable(source),
                                     line > 0 ? fmt::format(":{}", line) : "", printable(key), printable(problem),
                                     allowed)),
      source_(std::move(source)),
      key_(std::move(key)),
      allowed_(std::move(allowed)),
      line_(line) {}

}  // namespace emff::io
