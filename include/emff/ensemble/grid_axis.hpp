#pragma once
/// An axis of a map or a sweep, given on the command line as NAME:LO:HI:N: N values from LO to HI, both included,
/// evenly spaced (or geometrically, for a sweep over several decades).
#include <string>
#include <string_view>
#include <vector>

namespace emff::ensemble {

inline constexpr long kMaxAxisPoints = 10000;

struct GridAxis {
  std::string name;
  double low = 0.0, high = 0.0;
  long points = 1;
  bool geometric = false;  ///< log spacing (LO and HI of one sign, non-zero)
  /// The values, low first; each is computed from its index alone (no accumulated rounding), the ends exact.
  [[nodiscard]] std::vector<double> values() const;
};

/// Parses NAME:LO:HI:N, splitting at the last three colons (a NAME may hold brackets, never a colon). Throws
/// std::invalid_argument naming `option` for a missing part, a non-finite bound, N outside [1, kMaxAxisPoints], LO >
/// HI, N = 1 with LO != HI, or a geometric axis through zero.
GridAxis parse_grid_axis(std::string_view spec, const std::string& option, bool geometric = false);

}  // namespace emff::ensemble
