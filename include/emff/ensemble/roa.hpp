#pragma once
/// Region-of-attraction maps: a grid of one or two initial deviations, each point one closed-loop run summarised as a
/// record. Shared by `emff roa` and the Python module, so that both give the same records (docs/ensembles.md).
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/ensemble/grid_axis.hpp"
#include "emff/sim/closed_loop_simulation.hpp"

namespace emff::ensemble {

/// An axis NAME:LO:HI:N over an initial deviation: a known name (sim::initial_deviation_names), not also set by
/// `fixed` (the caller's own start), and strictly inside its divergence bound. Throws std::invalid_argument naming
/// `option`.
GridAxis roa_axis(const std::string& spec, const std::string& option, const std::optional<sim::InitialDeviation>& fixed,
                  const sim::SimulationOptions& options, double r0);

/// The points of a map, x fastest: point `index` is (x.values()[index % x.points], y.values()[index / x.points]).
struct RoaGrid {
  GridAxis x;
  std::optional<GridAxis> y;
  [[nodiscard]] long size() const { return x.points * (y ? y->points : 1); }
};

/// Runs point `index` from `base` (its initial deviation with the axes' entries set) and returns run_record's keys
/// with the axes' values under their names.
nlohmann::json roa_point_record(const ClosedLoopCase& c, const sim::SimulationOptions& base, const RoaGrid& grid,
                                long index);

}  // namespace emff::ensemble
