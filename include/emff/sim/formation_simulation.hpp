#pragma once
/// Open-loop runs of the N-spacecraft inertial model: constant body-fixed dipoles and constant wheel motor
/// torques, integrated with CVODE BDF (the exact AutoDiff Jacobian). Alongside the trajectory it records, at every
/// output time, the quantities the physics conserves (total linear momentum P, angular momentum H about the inertial
/// origin, energy E, each quaternion's norm) and summarizes how far each drifted: the integrator's accuracy check.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "emff/model/n_craft_model.hpp"
#include "emff/sim/cvode_integrator.hpp"

namespace emff::sim {

/// CVODE absolute tolerances per kind of state; an unset kind gets rtol × its default scale
/// (formation_absolute_tolerances, docs/scenarios.md).
struct FormationAbsoluteTolerances {
  std::optional<double> position_m;
  std::optional<double> velocity_m_s;
  std::optional<double> quaternion;
  std::optional<double> body_rate_rad_s;
  std::optional<double> wheel_rate_rad_s;
};

/// The formation runs' solver settings: BDF with Newton and the model's exact AutoDiff Jacobian
/// (NCraftModel::state_jacobian), rtol 1e-10, at most 500 000 steps between two output times. Adams (method kAdams,
/// with its default fixed-point iteration) suits free formations better: they are not stiff, and Adams' higher
/// orders take far fewer steps through the wheels' nutation.
IntegratorOptions formation_integrator_defaults();

struct FormationSimulationOptions {
  double horizon_s = 3600.0;        ///< end time
  double output_interval_s = 10.0;  ///< spacing of the output times; the last one is the horizon itself
  /// CVODE settings; absolute_tolerance is replaced by the per-kind tolerances below, root_action by kStop.
  IntegratorOptions integrator = formation_integrator_defaults();
  FormationAbsoluteTolerances absolute_tolerances;
  /// The run stops, as a result and not a failure, when two craft come this close (m): the far-field dipole model
  /// does not hold at a few coil radii, and the force diverges at contact. 0 turns the check off. Must be below the
  /// initial separation of every pair.
  double close_approach_m = 1.0;
};

/// The absolute tolerance actually used for each kind of state.
struct ResolvedAbsoluteTolerances {
  double position_m = 0, velocity_m_s = 0, quaternion = 0, body_rate_rad_s = 0, wheel_rate_rad_s = 0;
};

/// Fills the unset kinds with rtol × scale, the scales taken from the initial state x0 so that a state near zero
/// still gets a meaningful absolute floor:
///   position:   L, the largest initial separation of two craft;
///   velocity:   max(largest |v_i|, L / horizon);
///   quaternion: 1;
///   body rate:  max(largest |ω_i|, 2π / horizon);
///   wheel rate: max(largest |Ω_i|, the body-rate scale).
ResolvedAbsoluteTolerances formation_absolute_tolerances(const model::NCraftModel& model, const Eigen::VectorXd& x0,
                                                         const FormationSimulationOptions& options);

/// Largest change of a conserved quantity over the run, and the scale it is measured against.
struct ConservationDrift {
  double max_change = 0.0;  ///< max over output times of |I(t) − I(0)| (vector norm for P and H)
  double scale = 0.0;       ///< max over output times of the sum of the magnitudes of I's individual terms
  double relative = 0.0;    ///< max_change / scale (NaN when scale is 0: nothing moves)
};

/// Which laws the inputs leave intact: motor torques on momentum wheels do work (E changes); a motor torque on a
/// zero-inertia (torque-source) wheel is an external torque (H changes). P is always conserved.
struct ExpectedConservation {
  bool linear_momentum = true;
  bool angular_momentum = true;
  bool energy = true;
};

/// Two craft reaching FormationSimulationOptions::close_approach_m (a CVODE root of |r_a − r_b|² − d²).
struct CloseApproach {
  double time_s = 0.0;
  int craft_a = 0, craft_b = 0;  ///< indices, a < b
};

struct FormationSimulationResult {
  FormationSimulationOptions options;
  ResolvedAbsoluteTolerances absolute_tolerances;
  std::vector<double> times_s;               ///< output times reached
  Eigen::MatrixXd states;                    ///< 16N × k, column j is x(times_s[j])
  Eigen::MatrixXd linear_momentum_Ns;        ///< 3 × k, inertial components
  Eigen::MatrixXd angular_momentum_kg_m2_s;  ///< 3 × k, about the inertial origin
  /// k: kinetic (orbits, bodies, wheels) + Σ_{i<j} −μ_i·B_j(r_i), or for a near-field model the coils' interaction
  /// energy from the vector potential (NCraftModel::energy)
  Eigen::VectorXd energy_J;
  Eigen::MatrixXd quaternion_norms;  ///< N × k
  ConservationDrift linear_momentum_drift, angular_momentum_drift, energy_drift;
  double max_quaternion_norm_error = 0.0;  ///< max over craft and times of | |q| − 1 |
  ExpectedConservation expected;
  std::optional<CloseApproach> close_approach;  ///< set when the run stopped there; the series end before it
  bool solver_failed = false;                   ///< CVODE gave up; the series stop at the last output time reached
  std::string solver_flag;                      ///< e.g. "CV_TOO_MUCH_WORK"
  std::string solver_message;
  double final_time_s = 0.0;  ///< where CVODE stopped (the horizon on success)
  IntegratorStatistics statistics;
  double wall_time_s = 0.0;
};

/// Output times 0, Δ, 2Δ, … and the horizon itself as the last one.
std::vector<double> formation_output_times(double horizon_s, double output_interval_s);

/// Integrates the model from x0 (size 16N) with constant inputs u (size 6N). Throws std::invalid_argument for bad
/// sizes or options; a solver failure is returned (solver_failed), never thrown.
FormationSimulationResult simulate_formation(const model::NCraftModel& model, const Eigen::VectorXd& x0,
                                             const Eigen::VectorXd& u, const FormationSimulationOptions& options);

}  // namespace emff::sim
