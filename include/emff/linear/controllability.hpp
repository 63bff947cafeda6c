#pragma once
// Controllability and observability of a linear time-invariant system ẋ = A x + B u, y = C x
// (paper Section IV.B, Eq. 75: rank [B AB … A^{n−1}B] = n), tested in physically scaled coordinates.
//
// Units: A in 1/s, B in (state unit)/(s · input unit), C in (output unit)/(state unit). The scale vectors carry
// the typical magnitude of each state, input or output in its own unit (e.g. 1 m, 1e-3 rad/s, 1e4 A·m²); they
// only change the numerical conditioning of the tests, never the mathematical answer.

#include <Eigen/Dense>
#include <complex>
#include <vector>

namespace emff::linear {

/// Controllability matrix [B AB A²B … A^{n−1}B] (python-control `ctrb`). A: n×n, B: n×m → result n×(n·m).
/// Throws std::invalid_argument on mismatched sizes.
Eigen::MatrixXd ctrb(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);

/// Observability matrix [C; CA; CA²; …; CA^{n−1}] (python-control `obsv`). A: n×n, C: p×n → result (n·p)×n.
/// Throws std::invalid_argument on mismatched sizes.
Eigen::MatrixXd obsv(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C);

/// Popov–Belevitch–Hautus rank test at one eigenvalue λ of A: is rank [Â − λI, B̂] = n?
/// (In an ObservabilityReport the same test is applied to [Âᵀ − λ̄I, Ĉᵀ], and `controllable` means "observable".)
struct PbhEigenvalueTest {
  std::complex<double> eigenvalue;  ///< λ, an eigenvalue of A [1/s] (scaling is a similarity, so λ is unscaled)
  double smallest_singular_value;   ///< n-th singular value of [Â − λI, B̂] in scaled units [1/s]
  double relative_margin;           ///< smallest_singular_value / ‖[Â, B̂]‖₂ [-]
  bool controllable;                ///< relative_margin > pbh_relative_tolerance
};

/// How analyze_controllability decides. The two agree on what they decide (tests/linear/staircase_test.cpp); they
/// differ in what they cost and in what else they report.
enum class ControllabilityTest {
  /// A PBH test at every eigenvalue (one complex SVD of n × (n + m) each: O(n⁴) in all) and the Kalman rank: every
  /// eigenvalue's margin, which the modal reports and the choice of the most controllable trim read.
  kEveryEigenvalue,
  /// The orthogonal staircase form (SLICOT AB01ND, O(n³), backward stable): the controllable subspace's dimension as
  /// `rank`, the uncontrollable part's eigenvalues, and PBH tests at those eigenvalues only.
  kStaircase,
  /// kEveryEigenvalue up to kEveryEigenvalueStateLimit states, kStaircase beyond.
  kAutomatic,
};

/// Above this many states kAutomatic takes the staircase: at 100 states the PBH tests take about 0.1 s and grow
/// like n⁴ (a 16-craft formation's 186 states: 3.5 s; 64 craft's 762: about 16 minutes, by n⁴).
inline constexpr int kEveryEigenvalueStateLimit = 100;

/// The staircase reports PBH margins at up to this many uncontrollable eigenvalues (each an SVD); beyond, 0.
inline constexpr Eigen::Index kStaircaseMarginsComputed = 32;

/// Result of analyze_controllability: the SVD rank of the Kalman matrix and one PBH test per eigenvalue (or, by the
/// staircase, the controllable subspace's dimension and the PBH tests at the uncontrollable eigenvalues).
struct ControllabilityReport {
  ControllabilityTest test = ControllabilityTest::kEveryEigenvalue;  ///< which test decided (never kAutomatic)
  int state_dimension = 0;                                           ///< n
  /// SVD rank of the scaled, column-normalised ctrb(Â, B̂) (σᵢ > tol · σ₁); by the staircase, the dimension of the
  /// controllable subspace (the same number, found without forming ctrb).
  int rank = 0;
  /// Of the scaled, column-normalised ctrb(Â, B̂), descending, size n [-]; empty by the staircase.
  Eigen::VectorXd singular_values;
  double rank_relative_tolerance = 0.0;  ///< rank threshold relative to the largest singular value [-]
  /// One per eigenvalue of A (repeated eigenvalues repeated), size n; by the staircase one per uncontrollable
  /// eigenvalue.
  std::vector<PbhEigenvalueTest> pbh;
  /// Eigenvalues whose PBH test failed [1/s]; by the staircase, the eigenvalues of the uncontrollable part.
  std::vector<std::complex<double>> uncontrollable_eigenvalues;
  /// Every PBH test passed. PBH is the decisive test: the Kalman matrix's conditioning degrades like
  /// cond(Â)^{n−1}, so `rank` can under-report for large n; it is kept as the paper's cross-check (Eq. 76).
  bool controllable = false;
  /// Every PBH failure is strictly stable: Re(λ) < −stability_tolerance.
  bool stabilizable = false;
  double pbh_relative_tolerance = 0.0;  ///< PBH threshold on relative_margin [-]
  /// Absolute stability margin used for `stabilizable`: stability_relative_tolerance · max(‖Â‖₂, tiny) [1/s].
  /// An uncontrollable eigenvalue with Re(λ) ≥ −stability_tolerance (including the imaginary axis, where
  /// rounding decides the sign) counts as not stabilizable.
  double stability_tolerance = 0.0;
};

/// Controllability of (A, B) in scaled coordinates x = diag(state_scale) x̂, u = diag(input_scale) û:
/// Â = S_x⁻¹ A S_x, B̂ = S_x⁻¹ B S_u; PBH test of [Â − λI, B̂] for each eigenvalue λ of A and SVD rank of the
/// column-normalised ctrb(Â, B̂); or (`test`) the staircase form of (Â, B̂), whose rank decisions take
/// pbh_relative_tolerance as the smallest reciprocal condition number of a full-rank block.
/// A: n×n [1/s]; B: n×m; state_scale: n, input_scale: m, entries positive and finite (empty = all ones);
/// tolerances: relative, > 0. Throws std::invalid_argument on bad sizes, non-finite data or bad scales/tolerances.
ControllabilityReport analyze_controllability(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                              const Eigen::VectorXd& state_scale, const Eigen::VectorXd& input_scale,
                                              double pbh_relative_tolerance = 1e-10,
                                              double rank_relative_tolerance = 1e-10,
                                              double stability_relative_tolerance = 1e-8,
                                              ControllabilityTest test = ControllabilityTest::kAutomatic);

/// Result of analyze_observability: the dual of ControllabilityReport (observable ⇔ (Aᵀ, Cᵀ) controllable).
struct ObservabilityReport {
  ControllabilityTest test = ControllabilityTest::kEveryEigenvalue;  ///< which test decided (never kAutomatic)
  int state_dimension = 0;                                           ///< n
  int rank = 0;                          ///< SVD rank of the scaled, row-normalised obsv(Â, Ĉ)
  Eigen::VectorXd singular_values;       ///< of the scaled, row-normalised obsv(Â, Ĉ), descending, size n [-]
  double rank_relative_tolerance = 0.0;  ///< rank threshold relative to the largest singular value [-]
  std::vector<PbhEigenvalueTest> pbh;    ///< one per eigenvalue of A; `controllable` there means "observable"
  std::vector<std::complex<double>> unobservable_eigenvalues;  ///< eigenvalues whose PBH test failed [1/s]
  bool observable = false;                                     ///< every PBH test passed
  bool detectable = false;              ///< every PBH failure has Re(λ) < −stability_tolerance
  double pbh_relative_tolerance = 0.0;  ///< PBH threshold on relative_margin [-]
  double stability_tolerance = 0.0;     ///< absolute stability margin used for `detectable` [1/s]
};

/// Observability of (C, A) in scaled coordinates x = diag(state_scale) x̂, y = diag(output_scale) ŷ:
/// Â = S_x⁻¹ A S_x, Ĉ = S_y⁻¹ C S_x; PBH test of [Â − λI; Ĉ] per eigenvalue and SVD rank of obsv(Â, Ĉ).
/// A: n×n [1/s]; C: p×n; state_scale: n, output_scale: p (empty = all ones). Used for (Q^{1/2}, A)
/// detectability in the Riccati solver. Throws std::invalid_argument like analyze_controllability.
ObservabilityReport analyze_observability(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C,
                                          const Eigen::VectorXd& state_scale, const Eigen::VectorXd& output_scale,
                                          double pbh_relative_tolerance = 1e-10, double rank_relative_tolerance = 1e-10,
                                          double stability_relative_tolerance = 1e-8,
                                          ControllabilityTest test = ControllabilityTest::kAutomatic);

/// "every_eigenvalue", "staircase" or "automatic".
const char* to_string(ControllabilityTest test);

}  // namespace emff::linear
