#pragma once
/// What every closed-loop analysis needs of a plant under its feedback law, and nothing more (docs/engine.md). The
/// run (run_closed_loop), the boundary scan, the region-of-attraction maps, the sweeps, the Monte Carlo samples, the
/// records and the writers are written once against this interface, as Drake's systems/analysis is written against
/// its System; two plants implement it:
/// - PairPlant (sim/pair_plant.hpp): the paper's two craft in the paper's coordinates (TwoCraftModel) under the
///   paper's law, the oracle the N-craft path is checked against;
/// - FormationPlant (sim/formation_plant.hpp): N free craft in inertial coordinates (NCraftModel) under the
///   formation LQR, read in the rotating-frame chart.
///
/// Three vectors describe a run:
/// - the **state** x (state_size()): what the integrator carries;
/// - the **deviation** z (deviation_names()): x read in the chart the design was made in, zero on the nominal; the
///   law is u = u0 − K z (before saturation), the linear loop is ż = A_cl z, and the bounds and the scaled deviation
///   of the verdict are measured on it;
/// - the **start** (start_size()): the deviation at t = 0 that a run starts from; built from named values
///   (start_axes(): what --initial, [simulation.initial] and a map's axes name), and the space in which the seeded
///   perturbation, a scaled start and the expansion live.
///
/// Every method is const and safe to call from several threads at once (ensembles share one plant).
#include <Eigen/Core>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "emff/linear/modal_analysis.hpp"
#include "emff/model/parameters.hpp"
#include "emff/sim/actuator_limits.hpp"
#include "emff/sim/cvode_integrator.hpp"
#include "emff/sim/run_options.hpp"

namespace emff::sim {

/// The start axis every plant has: the array expanded about its centre of mass by this many per cent.
inline constexpr const char* kExpansionAxis = "expansion_percent";
/// An equilibrium is strictly stable when every Re λ < −this × the spectral radius (of the physically scaled matrix):
/// far above the rounding of the eigenvalue problem (~1e-15), far below the designs' slowest poles (−6.4e-3 1/s
/// against a radius of 9.1 1/s for the paper's reasonable design: 7e-4 of it).
inline constexpr double kEquilibriumStabilityTolerance = 1e-9;

/// What an input channel commands.
enum class ActuatorKind { kDipole, kMotorTorque };

/// One entry of the law's input vector u.
struct InputChannel {
  std::string name;  ///< "mu_A1", "T_Bm3" (pair); "<craft>.mu_1", "<craft>.T_m3" (formation)
  ActuatorKind kind = ActuatorKind::kDipole;
  int craft = 0;                ///< index into craft_names()
  int axis = 0;                 ///< body axis 0, 1, 2 of the coil or the wheel motor
  std::optional<double> limit;  ///< |u| is clamped to this (A·m² or N·m); unset: no saturation
  [[nodiscard]] const char* unit() const { return kind == ActuatorKind::kDipole ? "A·m²" : "N·m"; }
};

/// A momentum-storing wheel: its axial momentum is a monitored signal, its speed relative to the body may have a
/// checked limit.
struct WheelChannel {
  std::string name;   ///< "A", "B" (the pair's RW-3 of each craft); "<craft>.wheel_3" (formation)
  std::string label;  ///< for people: "RW-3 A", "<craft> wheel 3"
  int craft = 0, axis = 2;
  std::optional<double> speed_limit_rad_s;  ///< checked, not enforced
};

/// What a bound measures: a separation (too close is a collision, too far an escape), an attitude, or a rate.
enum class BoundKind { kSeparation, kAttitude, kRate };
const char* to_string(BoundKind kind);  ///< "separation", "attitude", "rate"

/// A bound on the Euclidean norm of w = view[entries] − view[subtracted] + offset, where view is the bound view
/// (ClosedLoopPlant::bound_view): |w| must stay below `limit` and, where `lower` is set, above it. The divergence
/// bounds (ClosedLoopPlant::divergence_bounds) end a run; the deviation limits (ClosedLoopPlant::deviation_limits)
/// are reported. For a deviation limit w is a deviation (the pair: one per deviation; a formation: four per craft,
/// its position, attitude, body rate and velocity relative to the centre of mass); for a separation bound it is the
/// vector between two craft, their nominal separation included.
struct DivergenceBound {
  std::string name;  ///< "r", "alpha3_dot" (pair); "<craft>.position", "<craft>.attitude", "<a>-<b>" (formation)
  BoundKind kind = BoundKind::kRate;
  std::vector<int> entries;     ///< indices into the bound view
  std::vector<int> subtracted;  ///< empty, or one view index per entry, subtracted from it (a relative position)
  std::vector<double> offset;   ///< empty, or one constant per entry (the nominal relative position)
  std::optional<double> lower;  ///< |w| must stay above this (a collision below it)
  double limit = 0.0;           ///< |w| must stay below this, in `unit`
  std::string unit;  ///< "m", "rad", "m/s", "rad/s"; for a formation's attitude the chart's Cayley vector, ""
};
/// |w| of a bound at a bound view (no allocation).
double bound_norm(const DivergenceBound& bound, Eigen::Ref<const Eigen::VectorXd> view);

/// A named coordinate of a start: what --initial NAME=VALUE, a scenario's [simulation.initial] and a map's axis set.
struct StartAxis {
  std::string name;  ///< "r", "alpha1_dot", "expansion_percent" (pair); "<craft>.offset_x_m", ... (formation)
  std::string unit;  ///< "m", "rad", "m/s", "rad/s", "%"
  /// The axes a map over this one replaces in its base start (the expansion replaces every position offset), by
  /// index into start_axes().
  std::vector<int> replaces;
};
/// Values by start-axis name, in the order given.
using NamedValues = std::vector<std::pair<std::string, double>>;

/// Closed-loop stability of the plant linearized at an equilibrium, under the designed law.
struct EquilibriumStability {
  /// The momentum-storing wheels' axial momenta there (wheel_channels() order), N·m·s.
  Eigen::VectorXd wheel_momenta_Nms;
  Eigen::VectorXcd closed_loop_eigenvalues;  ///< [1/s]
  double max_real_part = 0.0;                ///< largest Re λ [1/s]
  /// All Re λ < −1e-9 · spectral radius (of the physically scaled matrix): strictly stable, not merely marginal.
  bool stable = false;
  std::vector<linear::Mode> unstable_modes;  ///< the modes that are not strictly stable, with their dominant DOFs
};
/// The dominant DOFs of the modes that are not strictly stable, each once, in order (e.g. "alpha1 beta1 alpha2").
std::string unstable_dofs(const EquilibriumStability& equilibrium);

/// Where conservation says a run from a start ends, and the loop there (ClosedLoopPlant::predicted_equilibrium).
struct EquilibriumPrediction {
  Eigen::VectorXd wheel_momenta_Nms;         ///< predicted final momenta of the storing wheels
  std::optional<double> total_Nms;           ///< their sum where a conservation law fixes it
  Eigen::VectorXd linear_wheel_momenta_Nms;  ///< the linear closed loop's own prediction, for comparison
  EquilibriumStability equilibrium;          ///< the closed loop at the predicted momenta
};

/// What the plant is made of, for the records (the summary's "plant").
struct PlantDescription {
  std::string kind;                                              ///< "pair" or "formation"
  model::ForceModel force_model = model::ForceModel::kFarField;  ///< of the plant; the design is always far field
  std::optional<model::CoilGeometry> coils;                      ///< for a near-field plant
  ActuatorLimits limits;                                         ///< as the plant applies them
};

class ClosedLoopPlant {
 public:
  virtual ~ClosedLoopPlant() = default;

  // --- What the plant is, in the scenario's names ----------------------------------------------------------------
  [[nodiscard]] virtual const PlantDescription& description() const = 0;
  [[nodiscard]] virtual const std::vector<std::string>& craft_names() const = 0;
  [[nodiscard]] virtual const std::vector<InputChannel>& input_channels() const = 0;
  [[nodiscard]] virtual const std::vector<WheelChannel>& wheel_channels() const = 0;
  [[nodiscard]] virtual const std::vector<std::string>& deviation_names() const = 0;
  [[nodiscard]] virtual const std::vector<std::string>& deviation_units() const = 0;
  [[nodiscard]] virtual const std::vector<StartAxis>& start_axes() const = 0;
  /// The start axes' names for a message: every name, or their pattern where there are many.
  [[nodiscard]] virtual std::string start_axis_summary() const = 0;
  /// The name of each start coordinate (for the records of a start and its perturbation).
  [[nodiscard]] virtual const std::vector<std::string>& start_names() const = 0;

  // --- States and starts ------------------------------------------------------------------------------------------
  [[nodiscard]] virtual int state_size() const = 0;
  [[nodiscard]] int start_size() const { return static_cast<int>(start_names().size()); }
  [[nodiscard]] int deviation_size() const { return static_cast<int>(deviation_names().size()); }
  /// The start of named values (start_axes() names, their units); axes not named are 0. Throws
  /// std::invalid_argument naming an unknown or repeated name, an axis given beside one it replaces, or a value the
  /// chart cannot hold.
  [[nodiscard]] virtual Eigen::VectorXd start(const NamedValues& values) const = 0;
  /// The start that expands the array about its centre of mass by `percent` % of each craft's distance from it,
  /// nothing else moving (for the pair: Δr = percent % of r0, the paper's radial offset).
  [[nodiscard]] virtual Eigen::VectorXd expansion(double percent) const = 0;
  /// The seeded perturbation, in start coordinates (size · natural scale · seeded_unit_draws). Throws
  /// std::invalid_argument for a size outside [0, kMaxPerturbationSize].
  [[nodiscard]] virtual Eigen::VectorXd perturbation(const Perturbation& perturbation) const = 0;
  /// The state at t = 0 of a start. Throws std::invalid_argument for a start the plant cannot begin from.
  [[nodiscard]] virtual Eigen::VectorXd initial_state(const Eigen::VectorXd& start) const = 0;
  /// The deviation z at t = 0 of a start (what the linear loop starts from).
  [[nodiscard]] virtual Eigen::VectorXd start_deviation(const Eigen::VectorXd& start) const = 0;
  /// The natural size of each state: the run's absolute tolerances are rtol times these.
  [[nodiscard]] virtual Eigen::VectorXd state_scales() const = 0;

  // --- The closed loop --------------------------------------------------------------------------------------------
  /// ẋ under the law (saturation included) with its exact Jacobian; no roots, no observer. Refers to the plant,
  /// which must outlive it.
  [[nodiscard]] virtual OdeSystem system() const = 0;
  /// z of x at time t; NaN entries where x lies outside the chart (a formation's attitude error of π).
  virtual void deviation(double time_s, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> z) const = 0;
  /// The law's demand u0 − K z for a deviation z, before any clamp. Virtual only so that a plant can evaluate it in
  /// the fixed-size arithmetic of its own right-hand side (the pair), bit for bit what the integrated loop applies.
  virtual void demand_of_deviation(Eigen::Ref<const Eigen::VectorXd> z, Eigen::Ref<Eigen::VectorXd> u) const;
  /// u clamped at each input channel's limit: the saturation the right-hand side applies after the law.
  void clamp_at_limits(Eigen::Ref<Eigen::VectorXd> u) const;
  /// The inputs applied at (t, x): the demand of z(t, x), clamped at the channels' limits.
  void input(double time_s, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> u) const;
  /// The law's demand at (t, x) before any clamp.
  void demand(double time_s, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> u) const;
  /// The storing wheels' axial momenta (N·m·s) and speeds relative to their bodies (rad/s), wheel_channels() order.
  virtual void wheel_momenta(Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> h) const = 0;
  virtual void wheel_speeds(Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> speeds) const = 0;
  /// The largest scaled deviation of z, the quantity the verdict and the settling time measure (the pair: every
  /// paper state over its physical scale; a formation: every reduced coordinate, relative to the centre of mass).
  [[nodiscard]] virtual double scaled_deviation(Eigen::Ref<const Eigen::VectorXd> z) const = 0;

  // --- Divergence and limits -------------------------------------------------------------------------------------
  /// The bounds whose crossing ends a run as diverged: the separations of every two craft (collision, escape), the
  /// attitudes, and the runaway rates.
  [[nodiscard]] virtual std::vector<DivergenceBound> divergence_bounds(const DivergenceBounds& settings) const = 0;
  /// The bounds a run is measured against (RunResult::limits_exceeded), one per deviation or craft quantity.
  [[nodiscard]] virtual std::vector<DivergenceBound> deviation_limits(const DeviationLimits& settings) const = 0;
  [[nodiscard]] virtual int bound_view_size() const = 0;
  /// What the bounds measure, a linear function of z (the pair: z itself; a formation: z relative to the centre of
  /// mass, which internal forces cannot move).
  virtual void bound_view(Eigen::Ref<const Eigen::VectorXd> z, Eigen::Ref<Eigen::VectorXd> view) const = 0;

  // --- Conservation -----------------------------------------------------------------------------------------------
  /// Total angular momentum about the centre of mass (pair) or the inertial origin (formation), N·m·s.
  [[nodiscard]] virtual Eigen::Vector3d angular_momentum(Eigen::Ref<const Eigen::VectorXd> x) const = 0;
  /// The torque from outside the modelled array (the reactions of motors whose wheels are not modelled), so that
  /// dH/dt equals it exactly.
  [[nodiscard]] virtual Eigen::Vector3d external_torque(Eigen::Ref<const Eigen::VectorXd> x,
                                                        Eigen::Ref<const Eigen::VectorXd> u) const = 0;
  /// The angular momenta that move on the nominal, to judge the budget's residual against.
  [[nodiscard]] virtual double angular_momentum_scale() const = 0;
  /// Total linear momentum and the sum of its terms' sizes Σ m_i |v_i|, where the plant's state has one (a formation;
  /// the pair's centre of mass is fixed by its coordinates).
  struct LinearMomentum {
    Eigen::Vector3d momentum_Ns = Eigen::Vector3d::Zero();
    double scale_Ns = 0.0;
  };
  [[nodiscard]] virtual std::optional<LinearMomentum> linear_momentum(Eigen::Ref<const Eigen::VectorXd> x) const {
    (void)x;
    return std::nullopt;
  }

  // --- The linear closed loop -------------------------------------------------------------------------------------
  /// ż = A_cl z, the design's linearization under the law.
  [[nodiscard]] virtual const Eigen::MatrixXd& linear_closed_loop() const = 0;
  /// K on z: u = u0 − K z.
  [[nodiscard]] virtual const Eigen::MatrixXd& deviation_gain() const = 0;
  /// u0, the trim's inputs.
  [[nodiscard]] virtual const Eigen::VectorXd& nominal_input() const = 0;

  // --- The equilibrium a run ends on ------------------------------------------------------------------------------
  /// The plant's spacecraft are not the ones the law was designed for (the nominal controller on dispersed craft):
  /// its equilibria under the law are offset from the design's nominal, so a run that settles ends at a deviation of
  /// its own, and "converged" means it came to rest there (docs/simulation.md, "Verdicts").
  [[nodiscard]] virtual bool plant_differs_from_design() const { return false; }
  /// The loop linearized at the equilibrium the state x (at time t, where a run ended) lies on.
  [[nodiscard]] virtual EquilibriumStability final_equilibrium(double time_s,
                                                               Eigen::Ref<const Eigen::VectorXd> x) const = 0;
  /// Where a run from `start` ends by conservation, and the loop there; unset when the plant has no such prediction.
  [[nodiscard]] virtual std::optional<EquilibriumPrediction> predicted_equilibrium(const Eigen::VectorXd& start) const {
    (void)start;
    return std::nullopt;
  }
};

/// The bound view of z (ClosedLoopPlant::bound_view) into a new vector.
Eigen::VectorXd bound_view_of(const ClosedLoopPlant& plant, const Eigen::VectorXd& z);

/// The largest s ≥ 0 such that base + s · direction (start coordinates) lies strictly inside every bound (above its
/// lower limit, below its limit), and the bound met there; and the largest such |s| for s ≤ 0 (`negative`, a
/// magnitude). Infinite, with no bound, along a direction no bound sees.
struct BoundReach {
  double positive = 0.0, negative = 0.0;
  std::string positive_bound, negative_bound;
};
BoundReach bound_reach(const ClosedLoopPlant& plant, const std::vector<DivergenceBound>& bounds,
                       const Eigen::VectorXd& base, const Eigen::VectorXd& direction);

/// Throws std::invalid_argument naming the first bound the start lies on or beyond ("the start's r = 7 m is at or
/// beyond its bound ±6.75 m; start inside the bound or widen it").
void require_inside_bounds(const ClosedLoopPlant& plant, const std::vector<DivergenceBound>& bounds,
                           const Eigen::VectorXd& start);

/// The plant's start axis of this name, or -1.
int start_axis_index(const ClosedLoopPlant& plant, const std::string& name);

/// The start axes `values` name, by index into start_axes(), in their order: what the plants' start() builds on.
/// Throws std::invalid_argument for an unknown name (listing the plant's axes), a name given twice, a value that is
/// not finite, and an axis given beside one it replaces (the expansion and a position offset it sets).
std::vector<int> start_axis_indices(const ClosedLoopPlant& plant, const NamedValues& values);

}  // namespace emff::sim
