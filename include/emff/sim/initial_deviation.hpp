#pragma once
/// Where a run of the paper's pair starts: any deviation from the steady spin (Eqs. 39-42) in the paper's 18 states
/// plus the two RW-3 rates (sim::PairPlant's start coordinates, docs/simulation.md).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "emff/linear/linearize.hpp"
#include "emff/model/steady_spin.hpp"
#include "emff/sim/run_options.hpp"

namespace emff::sim {

/// 18 paper states (Eq. 69) and the two RW-3 rates relative to their bodies (Δδ̇3, Δε̇3).
inline constexpr int kInitialDeviations = linear::kPaperStates + 2;
inline constexpr int kWheelRateA = linear::kPaperStates;      ///< index of Δδ̇3 (RW-3 of A, rad/s)
inline constexpr int kWheelRateB = linear::kPaperStates + 1;  ///< index of Δε̇3 (RW-3 of B, rad/s)

/// A deviation from the steady spin at t = 0, in SI units: m, rad, m/s, rad/s.
struct InitialDeviation {
  /// Paper order: r φ ψ α1 α2 α3 β1 β2 β3, their rates, then δ̇3 and ε̇3 (initial_deviation_names()).
  Eigen::Matrix<double, kInitialDeviations, 1> values = Eigen::Matrix<double, kInitialDeviations, 1>::Zero();

  /// Only Δr = offset_m (the paper's runs, Sec. V).
  static InitialDeviation radial(double offset_m);
  /// The 18 paper states.
  [[nodiscard]] Eigen::Matrix<double, linear::kPaperStates, 1> paper_states() const {
    return values.head<linear::kPaperStates>();
  }
  bool operator==(const InitialDeviation&) const = default;
};

/// "r", "phi", …, "beta3", "r_dot", …, "beta3_dot", "delta3_dot", "epsilon3_dot": the names of --initial NAME=VALUE
/// and of a scenario's [simulation.initial] table.
const std::array<std::string_view, kInitialDeviations>& initial_deviation_names();
/// The same names as one comma-separated list, for error messages.
std::string initial_deviation_name_list();
/// The index of a name, or nullopt.
std::optional<int> initial_deviation_index(std::string_view name);
/// The SI unit of each entry ("m", "rad", "m/s", "rad/s").
std::string_view initial_deviation_unit(int index);

/// An RW-3 rate deviation beyond this (about 9500 rpm) is faster than any reaction wheel.
inline constexpr double kMaxWheelRateDeviation_rad_s = 1000.0;

/// The largest |value| of each entry under bounds of these sizes (r: separation_fraction · r0; angles: angle_rad;
/// ṙ: rate_per_s · r0; angle rates: rate_per_s), and kMaxWheelRateDeviation_rad_s for the wheel rates: the pair's
/// deviation limits, and (but for r, whose divergence bounds differ inward and outward) its divergence bounds.
Eigen::Matrix<double, kInitialDeviations, 1> initial_deviation_bounds(double separation_fraction, double angle_rad,
                                                                      double rate_per_s, double r0);
/// The range Δr(0) may start in (exclusive): above the collision bound −separation_fraction · r0, below the escape
/// bound escape_fraction · r0.
struct RadialRange {
  double low_m = 0.0, high_m = 0.0;
};
RadialRange radial_start_range(const DivergenceBounds& bounds, double r0);

/// The model state x0(0) + deviation (22 states; the wheel angles start at 0).
model::StateVector<double> initial_state(const model::SteadySpin& trim, const InitialDeviation& deviation);
/// The deviation of a model state from x0(t) (the inverse of initial_state at t = 0).
InitialDeviation deviation_of(const model::SteadySpin& trim, double time_s, const model::StateVector<double>& x);

/// The natural size of each entry: the paper states' physical scales (r0, 1 rad, r0 |φ̇0|, |φ̇0|) and, for the wheel
/// rates, the larger of |δ̇3,0| and |φ̇0|.
Eigen::Matrix<double, kInitialDeviations, 1> initial_deviation_scales(const model::SteadySpin& trim);

}  // namespace emff::sim
