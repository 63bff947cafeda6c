#include "emff/ensemble/roa.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "emff/sim/initial_deviation.hpp"

namespace emff::ensemble {

GridAxis roa_axis(const std::string& spec, const std::string& option, const std::optional<sim::InitialDeviation>& fixed,
                  const sim::SimulationOptions& options, double r0) {
  GridAxis axis = parse_grid_axis(spec, option);
  const std::optional<int> index = sim::initial_deviation_index(axis.name);
  if (!index) {
    throw std::invalid_argument(fmt::format("{} {}: unknown initial deviation \"{}\"; use one of {}", option, spec,
                                            axis.name, sim::initial_deviation_name_list()));
  }
  if (fixed && fixed->values(*index) != 0.0) {
    throw std::invalid_argument(
        fmt::format("{} {}: the start also sets {}; the map sets it itself", option, spec, axis.name));
  }
  const double bound = sim::initial_deviation_bounds(options.bounds, r0)(*index);
  if (!(std::abs(axis.low) < bound && std::abs(axis.high) < bound)) {
    throw std::invalid_argument(
        fmt::format("{} {}: the range must lie strictly inside ±{:g} {} (the divergence bound "
                    "of {})",
                    option, spec, bound, sim::initial_deviation_unit(*index), axis.name));
  }
  return axis;
}

nlohmann::json roa_point_record(const ClosedLoopCase& c, const sim::SimulationOptions& base, const RoaGrid& grid,
                                long index) {
  sim::SimulationOptions run = base;
  const double xv = grid.x.values()[static_cast<std::size_t>(index % grid.x.points)];
  run.initial.values(*sim::initial_deviation_index(grid.x.name)) = xv;
  double yv = 0.0;
  if (grid.y) {
    yv = grid.y->values()[static_cast<std::size_t>(index / grid.x.points)];
    run.initial.values(*sim::initial_deviation_index(grid.y->name)) = yv;
  }
  nlohmann::json record = run_record(c, run);
  record[grid.x.name] = xv;
  if (grid.y) record[grid.y->name] = yv;
  return record;
}

}  // namespace emff::ensemble
