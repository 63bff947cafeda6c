#pragma once
/// Region-of-attraction maps of a formation's closed loop (issue 14; docs/ensembles.md): a grid of one or two start
/// coordinates, each point one run summarised as a record, as `emff roa` does for the paper's pair.
///
/// A map axis is either
/// - `expansion_percent`: the array expanded about its centre of mass by p % (sim::formation_expansion): it replaces
///   every craft's position offset (and so cannot be mapped against one), and keeps the rest of the scenario's start;
///   or
/// - `<craft>.<quantity>_<axis>`, one component of a craft's start, replacing the scenario's: `offset_{x,y,z}_m`
///   (G axes), `velocity_{x,y,z}_m_s` (relative to G), `attitude_{x,y,z}_rad` (rotation vector, body axes),
///   `rate_{x,y,z}_rad_s` (body axes) — the scenario keys initial_offset_m, initial_velocity_offset_m_s,
///   initial_attitude_error_rad and initial_rate_offset_rad_s.
/// Every divergence bound is a norm of a start that is affine in the axes (the attitude's through the monotone
/// 2 tan(|φ|/2)), so a map whose four corners start inside the bounds starts inside them everywhere: the corners are
/// checked before any run.
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "emff/ensemble/grid_axis.hpp"
#include "emff/io/formation_scenario.hpp"
#include "emff/sim/designed_formation.hpp"

namespace emff::ensemble {

/// A closed-loop formation scenario designed at one cost level.
struct FormationCase {
  io::FormationScenario scenario;
  std::shared_ptr<const sim::DesignedFormation> formation;
  sim::FormationClosedLoopOptions options;  ///< the run's settings; initial_deviation is set per point
};

/// What a map axis sets.
struct FormationStartCoordinate {
  enum class Kind { kExpansion, kOffset, kVelocity, kAttitude, kRate };
  Kind kind = Kind::kExpansion;
  int craft = -1;                          ///< for all but kExpansion
  int component = 0;                       ///< x, y, z
  [[nodiscard]] const char* unit() const;  ///< "%", "m", "m/s", "rad", "rad/s"
};

/// The names a map can take, for messages: "expansion_percent, <craft>.offset_x_m, …" with the scenario's craft.
std::string formation_start_name_list(const io::FormationScenario& scenario);
/// Parses a name; nullopt for an unknown one.
std::optional<FormationStartCoordinate> formation_start_coordinate(const io::FormationScenario& scenario,
                                                                   const std::string& name);

struct FormationRoaGrid {
  GridAxis x;
  std::optional<GridAxis> y;
  FormationStartCoordinate x_coordinate, y_coordinate;
  [[nodiscard]] long size() const { return x.points * (y ? y->points : 1); }
};

/// Parses --x (and --y, may be empty) NAME:LO:HI:N over the case's start coordinates and checks the corners against
/// the divergence bounds. Throws std::invalid_argument naming the option for an unknown name, the same name twice or
/// a corner outside the bounds (naming the bound).
FormationRoaGrid formation_roa_grid(const FormationCase& c, const std::string& x_spec, const std::string& y_spec);

/// The chart deviation of grid point `index` (x fastest): the scenario's start with the axes' coordinates replaced.
Eigen::VectorXd formation_roa_start(const FormationCase& c, const FormationRoaGrid& grid, long index);

/// Runs the closed loop (no linear response) from `start` and returns its record: converged, outcome, class,
/// diverged_at_s, first_failing_bound (craft named as in the scenario), initial_ and final_scaled_deviation,
/// final_spectral_abscissa (null for a run that stopped early), final_time_s, peak_dipole_Am2 (over the output
/// samples, every craft), steps, solver_message. Only numbers the computation determines, so that records are
/// the same for any number of threads or ranks.
nlohmann::json formation_run_record(const FormationCase& c, const Eigen::VectorXd& start);

/// formation_run_record of point `index`, with the axes' values under their names.
nlohmann::json formation_roa_point_record(const FormationCase& c, const FormationRoaGrid& grid, long index);

}  // namespace emff::ensemble
