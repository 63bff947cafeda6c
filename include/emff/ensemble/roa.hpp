#pragma once
/// Region-of-attraction maps of any closed loop: a grid of one or two start axes (the plant's: the pair's r, alpha1,
/// ..., expansion_percent; a formation's expansion_percent, <craft>.offset_x_m, ...), each point one run summarised as
/// a record. Shared by `emff roa` and the Python module, so that both give the same records (docs/ensembles.md).
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/ensemble/grid_axis.hpp"
#include "emff/sim/run_options.hpp"

namespace emff::ensemble {

/// The points of a map, x fastest: point `index` is (x.values()[index % x.points], y.values()[index / x.points]).
struct RoaGrid {
  GridAxis x;
  std::optional<GridAxis> y;
  int x_axis = -1, y_axis = -1;  ///< indices into the plant's start_axes()
  /// The rest of every point's start: the map's base with the axes (and what they replace) taken out.
  sim::NamedValues base;
  [[nodiscard]] long size() const { return x.points * (y ? y->points : 1); }
};

/// Parses --x (and --y, may be empty) NAME:LO:HI:N over the case's plant's start axes. `base` is the map's start:
/// the command line's (`from_command_line`: an axis it also sets is refused) or the scenario's (the axes replace its
/// values; a map over the expansion replaces every position offset). Every corner is checked against the divergence
/// bounds (each bound is a norm of a start affine in the axes, convex, so inside at the corners is inside everywhere)
/// and the plant's own start rules before any run. Throws std::invalid_argument naming the option.
RoaGrid roa_grid(const ClosedLoopCase& c, const sim::RunOptions& options, const std::string& x_spec,
                 const std::string& y_spec, const sim::NamedValues& base, bool from_command_line);

/// The start of point `index`, in the plant's start coordinates.
Eigen::VectorXd roa_start(const ClosedLoopCase& c, const RoaGrid& grid, long index);

/// Runs point `index` (no linear response, no trajectory kept) and returns io::run_record's keys with the axes'
/// values under their names.
nlohmann::json roa_point_record(const ClosedLoopCase& c, const sim::RunOptions& options, const RoaGrid& grid,
                                long index);

/// What names a map in its journal and its outputs: the kind, the scenario's hash and name, the cost level, the axes
/// (name, range, unit, values) and the runs' settings with the map's base start (io::run_options_identity).
nlohmann::json roa_header(const ClosedLoopCase& c, const sim::RunOptions& options, const RoaGrid& grid);

/// The map's summary: its header (without the emff version, so that it depends on the numbers alone), the scenario,
/// the points (records by index) and their counts (converged, and per outcome).
nlohmann::json roa_summary(const ClosedLoopCase& c, nlohmann::json header, const std::vector<nlohmann::json>& records);

/// One row per point: index, the axes' values, then the record's keys.
std::string roa_csv(const RoaGrid& grid, const std::vector<nlohmann::json>& records);

/// The axis as JSON: name, low, high, points, geometric, unit, values.
nlohmann::json axis_to_json(const GridAxis& axis, const std::string& unit);

}  // namespace emff::ensemble
