#pragma once
/// Failures of the environment rather than of the input or the numerics: a folder that cannot be created, a disk
/// that is full, a renderer that is missing or crashed. The CLI exits with its own code for them (README).
#include <stdexcept>
#include <string>

namespace emff::io {

class OutputError : public std::runtime_error {
 public:
  explicit OutputError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace emff::io
