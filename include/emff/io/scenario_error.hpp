#pragma once
/// A scenario refused: where (file, line; 0 when unknown), which key, what is allowed (docs/scenarios.md).
#include <stdexcept>
#include <string>

namespace emff::io {

class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(std::string source, int line, std::string key, std::string problem, std::string allowed);
  [[nodiscard]] const std::string& source() const { return source_; }
  [[nodiscard]] int line() const { return line_; }
  [[nodiscard]] const std::string& key() const { return key_; }
  [[nodiscard]] const std::string& allowed() const { return allowed_; }

 private:
  std::string source_, key_, allowed_;
  int line_;
};

}  // namespace emff::io
