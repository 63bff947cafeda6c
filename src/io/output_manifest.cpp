#include "emff/io/output_manifest.hpp"

#include "emff/io/digest.hpp"

namespace emff::io {

nlohmann::json manifest_entry(const std::string& file_name, std::string_view content) {
  return {{"file", file_name}, {"bytes", content.size()}, {"sha256", sha256_hex(content)}};
}

}  // namespace emff::io
