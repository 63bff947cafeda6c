#pragma once
/// A run's outputs are committed together: each data file is written first (atomically), and the summary JSON,
/// written last, carries a manifest of them, {name: {file, bytes, sha256}}. A reader that finds a file whose size or
/// digest differs from its summary's manifest knows the run was interrupted between the two writes.
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace emff::io {

/// {file: file_name, bytes: content.size(), sha256: hex digest of content}.
nlohmann::json manifest_entry(const std::string& file_name, std::string_view content);

}  // namespace emff::io
