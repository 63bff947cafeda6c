#pragma once
/// The limit on how many output times a run writes, shared by every kind of run: a grid larger than this is refused
/// before anything is integrated or allocated, naming the limit (a tiny interval or a huge horizon would otherwise
/// overflow a count, exhaust memory, or silently stop short of the horizon it reports).
#include <string>

namespace emff::sim {

/// At most this many output times (about 150 MB of CSV for a closed-loop run).
inline constexpr long kMaxOutputTimes = 100'000;

/// Throws std::invalid_argument when `count` (computed in floating point, so it cannot overflow) is not finite or
/// exceeds kMaxOutputTimes; `grid` describes the options that produced it.
void require_output_count(double count, const std::string& grid);

}  // namespace emff::sim
