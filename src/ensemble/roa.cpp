#include "emff/ensemble/roa.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <stdexcept>

#include "emff/ensemble/ensemble_records.hpp"
#include "emff/io/json.hpp"
#include "emff/io/run_output.hpp"
#include "emff/sim/closed_loop_run.hpp"
#include "emff/version.hpp"

namespace emff::ensemble {
namespace {

sim::NamedValues point_values(const RoaGrid& grid, long index) {
  sim::NamedValues values = grid.base;
  values.emplace_back(grid.x.name, grid.x.values()[static_cast<std::size_t>(index % grid.x.points)]);
  if (grid.y) values.emplace_back(grid.y->name, grid.y->values()[static_cast<std::size_t>(index / grid.x.points)]);
  return values;
}

}  // namespace

RoaGrid roa_grid(const ClosedLoopCase& c, const sim::RunOptions& options, const std::string& x_spec,
                 const std::string& y_spec, const sim::NamedValues& base, bool from_command_line) {
  const sim::ClosedLoopPlant& plant = *c.plant;
  const auto& axes = plant.start_axes();
  RoaGrid grid;
  auto axis_of = [&](const std::string& spec, const std::string& option, int& index) {
    GridAxis axis = parse_grid_axis(spec, option);
    index = sim::start_axis_index(plant, axis.name);
    if (index < 0) {
      throw std::invalid_argument(fmt::format("{} {}: unknown start coordinate \"{}\"; use {}", option, spec, axis.name,
                                              plant.start_axis_summary()));
    }
    return axis;
  };
  grid.x = axis_of(x_spec, "--x", grid.x_axis);
  if (!y_spec.empty()) {
    grid.y = axis_of(y_spec, "--y", grid.y_axis);
    if (grid.y->name == grid.x.name) throw std::invalid_argument(fmt::format("--x and --y both map {}", grid.x.name));
    for (const auto& [a, b] : {std::pair{grid.x_axis, grid.y_axis}, std::pair{grid.y_axis, grid.x_axis}}) {
      const auto& replaced = axes[static_cast<std::size_t>(a)].replaces;
      if (std::find(replaced.begin(), replaced.end(), b) != replaced.end()) {
        throw std::invalid_argument(fmt::format("--x {} and --y {}: {} sets {} too, so they cannot be mapped together",
                                                grid.x.name, grid.y->name, axes[static_cast<std::size_t>(a)].name,
                                                axes[static_cast<std::size_t>(b)].name));
      }
    }
  }
  // The base without the axes and what they replace.
  std::vector<std::string> taken;
  for (const int a : {grid.x_axis, grid.y_axis}) {
    if (a < 0) continue;
    taken.push_back(axes[static_cast<std::size_t>(a)].name);
    for (const int r : axes[static_cast<std::size_t>(a)].replaces)
      taken.push_back(axes[static_cast<std::size_t>(r)].name);
  }
  for (const auto& [name, value] : base) {
    const bool is_taken = std::find(taken.begin(), taken.end(), name) != taken.end();
    if (is_taken && from_command_line && value != 0.0) {
      throw std::invalid_argument(fmt::format("--initial {}: the map sets {} itself", name, name));
    }
    if (!is_taken) grid.base.emplace_back(name, value);
  }
  // The corners: every bound is convex in the axes, so inside at the corners is inside everywhere.
  const std::vector<sim::DivergenceBound> bounds = plant.divergence_bounds(options.bounds);
  const std::vector<double> ys = grid.y ? std::vector<double>{grid.y->low, grid.y->high} : std::vector<double>{0.0};
  for (const double xv : {grid.x.low, grid.x.high}) {
    for (const double yv : ys) {
      const std::string corner =
          fmt::format("{} = {:g}{}", grid.x.name, xv, grid.y ? fmt::format(", {} = {:g}", grid.y->name, yv) : "");
      sim::NamedValues values = grid.base;
      values.emplace_back(grid.x.name, xv);
      if (grid.y) values.emplace_back(grid.y->name, yv);
      Eigen::VectorXd start;
      try {
        start = plant.start(values);
        (void)plant.initial_state(start);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(fmt::format("the map's corner {}: {}", corner, e.what()));
      }
      const sim::BoundReach reach = sim::bound_reach(plant, bounds, Eigen::VectorXd(), start);
      // Every run adds a perturbation of about 1e-6 of each scale: keep the corners a little inside.
      if (!(reach.positive > 1.0 + 1e-3)) {
        throw std::invalid_argument(
            fmt::format("the map's corner {} starts {} the divergence bound on {}; narrow the range", corner,
                        reach.positive <= 1.0 ? "beyond" : "at", reach.positive_bound));
      }
    }
  }
  return grid;
}

Eigen::VectorXd roa_start(const ClosedLoopCase& c, const RoaGrid& grid, long index) {
  return c.plant->start(point_values(grid, index));
}

nlohmann::json roa_point_record(const ClosedLoopCase& c, const sim::RunOptions& options, const RoaGrid& grid,
                                long index) {
  sim::RunOptions run = options;
  run.linear = false;
  run.start = roa_start(c, grid, index);
  nlohmann::json record = io::run_record(sim::summarize(sim::run_closed_loop(*c.plant, run)));
  record[grid.x.name] = grid.x.values()[static_cast<std::size_t>(index % grid.x.points)];
  if (grid.y) record[grid.y->name] = grid.y->values()[static_cast<std::size_t>(index / grid.x.points)];
  return record;
}

nlohmann::json axis_to_json(const GridAxis& a, const std::string& unit) {
  return {{"name", a.name},           {"low", a.low}, {"high", a.high},      {"points", a.points},
          {"geometric", a.geometric}, {"unit", unit}, {"values", a.values()}};
}

nlohmann::json roa_header(const ClosedLoopCase& c, const sim::RunOptions& options, const RoaGrid& grid) {
  const auto& axes = c.plant->start_axes();
  sim::RunOptions identity = options;
  identity.start = c.plant->start(grid.base);
  nlohmann::json base = nlohmann::json::object();
  for (const auto& [name, value] : grid.base) base[name] = value;
  nlohmann::json header = ensemble_header("roa", c, c.level);
  header.update(nlohmann::json{
      {"x", axis_to_json(grid.x, axes[static_cast<std::size_t>(grid.x_axis)].unit)},
      {"y", grid.y ? axis_to_json(*grid.y, axes[static_cast<std::size_t>(grid.y_axis)].unit) : nlohmann::json()},
      {"base_start", base},
      // The pair's r0, so that a map over r can also be read in % of r0 (the boundary's unit).
      {"r0_m", c.pair ? nlohmann::json(c.pair->linearization.trim.radius_m) : nlohmann::json()},
      {"simulation", io::run_options_identity(*c.plant, identity)}});
  return header;
}

nlohmann::json roa_summary(const ClosedLoopCase& c, nlohmann::json header, const std::vector<nlohmann::json>& records) {
  nlohmann::json summary = ensemble_summary(c.scenario, std::move(header));
  const OutcomeCounts counts = count_outcomes(records);
  summary["points"] = records;
  summary["points_count"] = static_cast<long>(records.size());
  summary["converged_count"] = counts.converged;
  summary["outcome_counts"] = counts.by_outcome;
  return summary;
}

std::string roa_csv(const RoaGrid& grid, const std::vector<nlohmann::json>& records) {
  std::vector<std::string> columns{grid.x.name};
  if (grid.y) columns.push_back(grid.y->name);
  for (const char* key :
       {"converged", "outcome", "class", "cause/kind", "diverged_at_s", "first_failing_bound", "first_failing_dof",
        "unstable_mode_dofs", "settling_time_s", "initial_scaled_deviation", "final_scaled_deviation",
        "final_spectral_abscissa", "final_time_s", "peak_dipole_Am2", "peak_torque_Nm", "steps"})
    columns.emplace_back(key);
  return records_csv(records, columns);
}

}  // namespace emff::ensemble
