#pragma once
/// The paper's law on a second plant: the same feedback law (PairClosedLoop) closed around the independent
/// N-craft model of the same two spacecraft (docs/n-craft-model.md §5). The law reads the free model's state
/// through model::to_paper_state, so the controller is unchanged and any difference is a difference of plants. The
/// law reads angles on the 2π branch nearest the nominal, so the two loops see the same deviations while every angle
/// deviation stays below π (the simulator's divergence bound is 1 rad).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "emff/model/n_craft_model.hpp"
#include "emff/sim/cvode_integrator.hpp"
#include "emff/sim/pair_closed_loop.hpp"

namespace emff::sim {

/// A paper-model trajectory beside the N-craft model's under the same law, from the same initial state.
struct FormulationComparison {
  bool ok = false;                  ///< the N-craft run reached every output time
  std::string message;              ///< CVODE's message, or the coordinate singularity reached, when it did not
  std::vector<double> times_s;      ///< output times reached
  Eigen::MatrixXd free_state_seen;  ///< 22 × k: the N-craft states in the paper's coordinates
  /// max over time and states of |Δ| / scale (scales: r0, 1 rad, r0 |φ̇0|, |φ̇0|, linear::physical_scales) on the
  /// paper's 18 states, and of the RW-3 rates relative to their nominal.
  double max_scaled_difference = 0.0;
  double max_dependent_b_offset_m = 0.0;  ///< max |r_A + r_B| of the free model (0 in the paper's model)
  IntegratorStatistics statistics;
  double wall_time_s = 0.0;
};

/// Integrates the N-craft closed loop from paper_states.col(0) (CVODE BDF, difference-quotient Jacobian, absolute
/// tolerances rtol × each state's natural size) to `times_s` and compares with `paper_states` (22 × times, e.g.
/// RunResult::states). `max_wall_time_s` caps the run as IntegratorOptions::max_wall_time_s does (0:
/// no cap); a run stopped by it is not ok, with the message. Throws std::invalid_argument on size mismatches.
FormulationComparison compare_with_n_craft_model(const PairClosedLoop& loop, const std::vector<double>& times_s,
                                                 const Eigen::MatrixXd& paper_states, double relative_tolerance,
                                                 double max_wall_time_s = 0.0);

}  // namespace emff::sim
