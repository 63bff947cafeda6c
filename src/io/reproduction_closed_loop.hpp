#pragma once
// The closed-loop part of `emff reproduce` (paper Sec. V, internal to src/io): the paper's runs for every design,
// from radial offsets and with an attitude error, the boundary scans beside their predictions, and the response to a
// tilt with and without the RW-3 wheels' stored momentum (docs/reproduce.md, docs/simulation.md).
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "emff/control/steady_spin_lqr.hpp"
#include "emff/io/scenario.hpp"
#include "emff/sim/initial_deviation.hpp"
#include "reproduction_comparisons.hpp"

namespace emff::io::detail {

/// The attitude error of the report's second series of Figs. 6-11 and of the stiffening comparison: a 0.01 rad roll
/// of A about the line of centres and a −0.01 rad pitch of B out of the orbital plane, so that the out-of-plane
/// attitudes (and with them the stiffening) are excited and the start is no longer symmetric in A and B.
sim::InitialDeviation report_attitude_error();

/// What the closed-loop steps share.
struct ClosedLoopReproduction {
  const Scenario& scenario;
  const model::TwoCraftModel& model;
  const linear::Linearization& linearization;
  const std::map<std::string, control::SteadySpinLqr>& designs;
  sim::SimulationOptions base;  ///< the scenario's [simulation], with the report's horizon
  std::filesystem::path staging;
  std::vector<Comparison>& comparisons;
};

/// Every design from every offset, radial and with the attitude error: data/simulation_*.csv, the runs[] entries of
/// summary.json, and the Sec. V comparisons.
json reproduce_runs(const ClosedLoopReproduction& r);

/// The boundary scan of every design with its final-equilibrium prediction: data/boundary_<level>.csv, the boundary
/// object of summary.json, and the comparison of each design's critical offset with the paper's 35-40 % bracket.
json reproduce_boundaries(const ClosedLoopReproduction& r, double precision_percent);

/// The tilt start with and without stored momentum, controller off and on: data/stiffening_*.csv and the
/// stiffening object of summary.json (the linearizations' nutation frequencies beside the runs).
json reproduce_stiffening(const ClosedLoopReproduction& r);

}  // namespace emff::io::detail
