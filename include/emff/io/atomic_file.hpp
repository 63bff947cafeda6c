#pragma once
/// Atomic output: write to a temporary file in the target's directory, flush and sync, then rename over the
/// target, so an interrupted run leaves the previous file or none, never half a file.
#include <filesystem>
#include <string_view>

namespace emff::io {

/// Creates the parent directories if needed; throws io::OutputError naming the path on any failure (a full disk, a
/// folder that cannot be written).
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

}  // namespace emff::io
