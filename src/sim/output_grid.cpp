#include "emff/sim/output_grid.hpp"

#include <fmt/format.h>

#include <stdexcept>

namespace emff::sim {

void require_output_count(double count, const std::string& grid) {
  if (!(count <= static_cast<double>(kMaxOutputTimes))) {
    throw std::invalid_argument(
        fmt::format("the output grid would have {:.3g} points ({}); at most {} are written: "
                    "lengthen the output interval or shorten the horizon",
                    count, grid, kMaxOutputTimes));
  }
}

}  // namespace emff::sim
