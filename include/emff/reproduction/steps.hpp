#pragma once
/// The paper, section by section: each step of `emff reproduce` is a function that returns a typed result (the
/// numbers, and the rows it compares with the paper). The report folder is written from these results
/// (report_data.hpp); nothing here touches a file. A step that cannot do part of its work records a StepFailure
/// naming the cost level and offset, and completes the rest.
#include <Eigen/Core>
#include <array>
#include <complex>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "emff/control/steady_spin_lqr.hpp"
#include "emff/ensemble/grid_axis.hpp"
#include "emff/io/pair_scenario.hpp"
#include "emff/linear/open_loop.hpp"
#include "emff/reproduction/comparison.hpp"
#include "emff/sim/actuator_limits.hpp"
#include "emff/sim/boundary_scan.hpp"
#include "emff/sim/closed_loop_run.hpp"
#include "emff/sim/initial_deviation.hpp"
#include "emff/sim/pair_plant.hpp"
#include "emff/sizing/coil_design.hpp"
#include "emff/sizing/near_field_error.hpp"

namespace emff::reproduction {

/// What every step reads: the scenario, its model, and the report's simulation options.
struct Context {
  const io::PairScenario& scenario;
  model::TwoCraftModel model;
  sim::RunOptions base;  ///< the scenario's [simulation] with the report's overrides (horizon, caps)
  double boundary_precision_percent = 0.5;
  long roa_points_r = 9, roa_points_attitude = 5;  ///< the region-of-attraction grid (coarse by default)
  int threads = 0;                                 ///< for the region of attraction (0: all cores)
};

/// Part of a step that could not be done, and why.
struct StepFailure {
  std::string step;        ///< the step's name, e.g. "stability boundary"
  std::string cost_level;  ///< empty when not about one design
  std::optional<double> offset_percent;
  std::string start;  ///< "radial" or "attitude" for a run; empty otherwise
  std::string cause;  ///< the exception's message
};

/// The cost level whose runs the paper's own figures resemble ("reasonable" when the scenario has it).
std::string paper_level(const io::PairScenario& scenario);
/// Whether the scenario's [simulation] offsets_percent holds this offset (the paper's rows need 10, 35 and 40 %).
bool has_offset(const io::PairScenario& scenario, double percent);

/// The scenario's plant under a design's gain (its limits and force model), as every closed-loop step runs it.
std::shared_ptr<const sim::PairPlant> pair_plant(const Context& context, const model::TwoCraftModel& model,
                                                 const linear::Linearization& linearization,
                                                 const sim::PairClosedLoop::Gain& gain);
/// The same with other actuator limits in place of the scenario's (the saturation step's hardware).
std::shared_ptr<const sim::PairPlant> pair_plant(const Context& context, const model::TwoCraftModel& model,
                                                 const linear::Linearization& linearization,
                                                 const sim::PairClosedLoop::Gain& gain,
                                                 const sim::ActuatorLimits& limits);

// --- Parameters (Tables 2-4, the offsets of Sec. V) ----------------------------------------------------------------
struct ParametersStep {
  std::vector<Comparison> comparisons;
};
ParametersStep parameters_step(const Context& context);

// --- Trim, open-loop spectrum, controllability (Sec. III.B-IV.B) ---------------------------------------------------
struct SpectrumStep {
  linear::OpenLoopAnalysis open_loop;
  double eq73 = 0.0, eq74 = 0.0;  ///< the closed forms, also compared with the N-craft model's spectrum
  std::vector<Comparison> comparisons;
};
SpectrumStep spectrum_step(const Context& context);

// --- LQR designs (Sec. IV.C-D)
// ----------------------------------------------------------------------------------------
struct DesignsStep {
  std::map<std::string, control::SteadySpinLqr> designs;
  std::vector<StepFailure> failures;
  std::vector<Comparison> comparisons;
};
DesignsStep designs_step(const Context& context, const linear::Linearization& linearization);

// --- Closed-loop runs (Sec. V, Figs. 6-11 and 6t-11t) -------------------------------------------------------------
/// The attitude error of the report's second series of Figs. 6-11 and of the stiffening comparison: a 0.01 rad roll
/// of A about the line of centres and a −0.01 rad pitch of B out of the orbital plane, so that the out-of-plane
/// attitudes (and with them the stiffening) are excited and the start is no longer symmetric in A and B.
sim::InitialDeviation report_attitude_error();

struct RunRecord {
  std::string cost_level;
  double offset_percent = 0.0;
  std::string start;  ///< "radial" or "attitude"
  std::shared_ptr<const sim::PairPlant> plant;
  sim::RunResult result;
};
struct RunsStep {
  std::vector<RunRecord> runs;
  std::vector<StepFailure> failures;
  std::vector<Comparison> comparisons;
  [[nodiscard]] const RunRecord* find(const std::string& level, double offset, const std::string& start) const;
};
RunsStep runs_step(const Context& context, const linear::Linearization& linearization,
                   const std::map<std::string, control::SteadySpinLqr>& designs);

// --- Saturation (Sec. V's runs against the hardware the paper names) ------------------------------------------------
/// The hardware by which the paper judges its actuator signals "of reasonable magnitude" (Sec. V, after Fig. 7):
/// coils of 600 turns carrying 100 A with a 0.75 m radius (Eq. 19: N I π R² = 1.06e5 A·m²), and wheel motors of
/// 140 mN·m (the low-mass reaction wheels of its Ref. 5). The paper does not say which wheel; the same motor is on
/// every wheel, RW-1, RW-2 and RW-3 of both craft.
struct PaperHardware {
  sizing::CoilDesign coil;
  double motor_torque_Nm = 0.14;
};
PaperHardware paper_hardware();

struct SaturationStep {
  sim::ActuatorLimits limits;   ///< the paper's hardware as actuator limits (they replace the scenario's own)
  std::string dipole_formula;   ///< how the coil limit follows from the coil (Eq. 19)
  std::vector<RunRecord> runs;  ///< radial starts: every design from every offset of the scenario, on those limits
  std::vector<StepFailure> failures;
  std::vector<Comparison> comparisons;  ///< the paper level's 10 % run on this hardware
};
SaturationStep saturation_step(const Context& context, const linear::Linearization& linearization,
                               const std::map<std::string, control::SteadySpinLqr>& designs);

// --- Gyroscopic stiffening (not a figure of the paper; its subject) ------------------------------------------------
struct StiffeningRun {
  std::string momentum;  ///< "stored" (RW-3 stores momentum) or "lumped" (RW-3 part of the body)
  std::string loop;      ///< "open" (K = 0, u = u0) or "closed"
  std::shared_ptr<const sim::PairPlant> plant;
  sim::RunResult result;
  double fastest_open_loop_frequency_rad_s = 0.0;       ///< largest |Im λ| of the model's open-loop linearization
  std::complex<double> fastest_closed_loop_eigenvalue;  ///< of its design, largest |Im λ|
};
struct StiffeningStep {
  std::string cost_level;
  sim::InitialDeviation initial;
  std::vector<StiffeningRun> runs;
  std::vector<StepFailure> failures;  ///< runs the solver could not finish (kept in runs too)
};
StiffeningStep stiffening_step(const Context& context, const linear::Linearization& linearization,
                               const control::SteadySpinLqr& design);

// --- The independent N-craft model (docs/n-craft-model.md) ---------------------------------------------------------
struct NCraftStep {
  int states = 0;
  Eigen::VectorXcd eigenvalues;  ///< of the rotating-frame linearization, physically scaled
  double equilibrium_residual = 0.0;
  struct Run {
    double relative_tolerance = 0.0;
    bool ok = false;
    double max_scaled_difference = 0.0, max_dependent_b_offset_m = 0.0, wall_time_s = 0.0;
    long steps = 0;
  };
  std::vector<Run> runs;  ///< the 10 % run at rtol and rtol/100 (when the paper's level exists)
  std::vector<Comparison> comparisons;
  std::vector<StepFailure> failures;  ///< the 10 % run when the solver could not finish it
};
NCraftStep n_craft_step(const Context& context, const SpectrumStep& spectrum, const control::SteadySpinLqr* design);

// --- Stability boundary (Sec. V) -----------------------------------------------------------------------------------
struct BoundaryStep {
  std::map<std::string, sim::BoundaryScan> scans;
  std::map<std::string, std::shared_ptr<const sim::PairPlant>> plants;  ///< the plant each scan ran on
  std::vector<StepFailure> failures;
  std::vector<Comparison> comparisons;
};
BoundaryStep boundary_step(const Context& context, const linear::Linearization& linearization,
                           const std::map<std::string, control::SteadySpinLqr>& designs);

// --- Coil sizing (Sec. VI) -----------------------------------------------------------------------------------------
struct SizingStep {
  std::vector<double> mass_radius_kg_m;    ///< coil designs M_c R_c of the curves
  std::vector<double> technology_factors;  ///< today's wire (1) and 3× better wire
  std::vector<double> separations_m;
  Eigen::MatrixXd force_N;  ///< separations × (factors · designs), column (f, m) at f · designs + m
  double technology_A_m_per_kg = 0.0;
  double example_force_N = 0.0, example_mass_radius_kg_m = 0.0, separation_today_m = 0.0, separation_3x_m = 0.0;
  /// The far field's error against the paper's coils (R = 0.75 m; docs/near-field.md): axial (the trim's
  /// arrangement) and equatorial, over d/R, and the separations where each reaches 1 %, 10 % and 50 %.
  double near_field_coil_radius_m = 0.75;
  std::vector<sizing::FarFieldError> near_field_axial, near_field_equatorial;
  std::array<double, 3> axial_crossings_over_radius{}, equatorial_crossings_over_radius{};
  std::vector<Comparison> comparisons;
};
inline constexpr std::array<double, 3> kFarFieldErrorFractions = {0.01, 0.10, 0.50};
SizingStep sizing_step();

// --- Region of attraction (not in the paper: emff roa over Δr and an out-of-plane attitude) -------------------------
/// The out-of-plane attitude DOF of the report's map: α1, A's roll about the line of centres, which tilts its spin
/// axis out of the orbital plane (the DOF the gyroscopic stiffening holds).
inline constexpr const char* kRoaAttitudeDof = "alpha1";
struct RoaMap {
  std::string cost_level;
  /// Δr(0) in m over ±2/3 of the divergence bound (±60 % of r0 in the paper's scenario); Δα1(0) in rad over ±0.3
  /// of its bound (±0.3 rad).
  ensemble::GridAxis r, attitude;
  std::vector<nlohmann::json> points;  ///< io::run_record of each point, index = j · r.points + i
  double r0_m = 0.0;
};
struct RoaStep {
  std::vector<RoaMap> maps;
  std::vector<StepFailure> failures;
};
RoaStep roa_step(const Context& context, const linear::Linearization& linearization,
                 const std::map<std::string, control::SteadySpinLqr>& designs);

// --- Robustness (not in the paper: emff montecarlo of the paper's design on dispersed spacecraft) ------------------
/// The scenario's [montecarlo] dispersions run as `emff montecarlo` runs them (the nominal design of `level` on each
/// sample's spacecraft, its samples and seed, the report's horizon), on all cores: the summary is that command's.
struct RobustnessStep {
  std::string cost_level;
  nlohmann::json summary;  ///< ensemble::montecarlo_summary; null when the scenario declares no dispersions
  std::vector<StepFailure> failures;
};
RobustnessStep robustness_step(const Context& context, const std::string& level);

}  // namespace emff::reproduction
