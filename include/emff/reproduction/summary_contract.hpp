#pragma once
/// summary.json's contract: python/emff_report/summary.schema.json (JSON Schema draft-07), embedded at build time.
/// emff checks every summary.json it writes against it, and the renderer checks every one it reads; a summary that
/// does not conform is a bug in emff, reported as an internal error before the file is written.
#include <string>

namespace emff::reproduction {

/// The text that will be written as summary.json (`json::dump` output), checked as a reader will see it (NaN is
/// written as null, so the check runs on the parsed text, not on the in-memory document). Throws std::runtime_error
/// naming each non-conforming place by its JSON path. Returns the text unchanged.
const std::string& check_summary_text(const std::string& text);

}  // namespace emff::reproduction
