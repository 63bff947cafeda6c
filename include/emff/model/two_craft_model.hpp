#pragma once
/// The paper's two-spacecraft model (Sec. III.A): nonlinear equations of motion in mass-matrix form
/// M(q) q̈ = f(q, q̇, u), written once and templated on the scalar type (double and forward autodiff).
///
/// Coordinates q = [r φ ψ α1 α2 α3 β1 β2 β3 δ3 ε3] (m, rad): spacecraft A at (r, φ, ψ) in spherical
/// coordinates, B at (r, φ+π, −ψ) (dependent, identical craft, centre of mass fixed), α and β the 3-2-1 Euler
/// angles of A and B, δ3 and ε3 the RW-3 wheel angles. State x = [q; q̇] (22). Inputs (Eq. 52)
/// u = [μA1 μA2 μA3 μB1 μB2 μB3 TAm1 TAm2 TAm3 TBm1 TBm2 TBm3]: body-frame dipoles (A·m²) and wheel motor
/// torques (N·m); the body receives −T_m, RW-3 receives +T_m3.
///
/// Rows of M q̈ = f (the paper's row scaling, docs/derivation.md §3):
///  r, φ, ψ: Lagrange's equations of A's translation divided by m (Eqs. 27, 32, 35);
///  α1, α2: the gyrostat's total angular momentum balance (Eqs. 28-29); α3: the body alone (Eq. 30);
///  δ3: the wheel's axial balance (Eq. 31); the same for B with β, ε3.
#include <Eigen/Core>
#include <memory>
#include <optional>

#include "emff/model/autodiff.hpp"
#include "emff/model/parameters.hpp"
#include "emff/physics/gauss_legendre.hpp"
#include "emff/physics/rotations.hpp"

namespace emff::model {

inline constexpr int kNumCoordinates = 11;  ///< size of q
inline constexpr int kNumStates = 22;       ///< size of x = [q; q̇]
inline constexpr int kNumInputs = 12;       ///< size of u (Eq. 52)

/// Index of each generalized coordinate in q.
enum Coordinate : int { kR = 0, kPhi, kPsi, kAlpha1, kAlpha2, kAlpha3, kBeta1, kBeta2, kBeta3, kDelta3, kEpsilon3 };
/// Index of each input in u (Eq. 52).
enum Input : int { kMuA1 = 0, kMuA2, kMuA3, kMuB1, kMuB2, kMuB3, kTAm1, kTAm2, kTAm3, kTBm1, kTBm2, kTBm3 };

/// Names of q's entries ("r", "phi", ...), of x's entries ("r", ..., "r_dot", ...) and of u's entries.
const char* coordinate_name(int index);
const char* input_name(int index);

template <class S>
using CoordinateVector = Eigen::Matrix<S, kNumCoordinates, 1>;
template <class S>
using StateVector = Eigen::Matrix<S, kNumStates, 1>;
template <class S>
using InputVector = Eigen::Matrix<S, kNumInputs, 1>;
template <class S>
using MassMatrix = Eigen::Matrix<S, kNumCoordinates, kNumCoordinates>;

/// Electromagnetic loads of Eqs. 33-38 for one configuration.
template <class S>
struct ElectromagneticLoads {
  physics::Vector3<S> force_on_A_spherical_N;  ///< F_AB in [e_r e_φ e_ψ] components (Eq. 35)
  physics::Vector3<S> torque_on_A_body_Nm;     ///< T_AB in A's body frame (Eq. 37)
  physics::Vector3<S> torque_on_B_body_Nm;     ///< T_BA in B's body frame (Eq. 38)
};

/// The nonlinear two-craft model. Holds only constants (validated parameters); every method is const and
/// allocation-free for fixed-size scalars.
class TwoCraftModel {
 public:
  /// Validates the parameters (throws std::invalid_argument listing every violation).
  explicit TwoCraftModel(const TwoCraftParameters& parameters);

  [[nodiscard]] const TwoCraftParameters& parameters() const { return parameters_; }

  /// The same model with its electromagnetic loads from the coils' exact fields (physics/coil_triad.hpp)
  /// instead of the point dipoles. The inputs stay the coils' dipoles μ = N I π R². The steady spin, the
  /// linearization and the controller are still those of the far field (they use parameters(), not the coils): a
  /// near-field plant is what a far-field design meets in practice. Throws std::invalid_argument for a radius not in
  /// (0, r0) or an order not in [2, 512].
  [[nodiscard]] TwoCraftModel with_near_field(const CoilGeometry& coils) const;
  /// The point-dipole model of the same array (the design model: no near field, no coil offsets).
  [[nodiscard]] TwoCraftModel far_field() const { return TwoCraftModel(parameters_); }
  /// The same model with each craft's coils centred at an offset from its centre of mass (body components; A's,
  /// then B's): the loads act between the coils' centres, and each craft's torque about its centre of mass gains the
  /// lever arm's moment of its force. Throws std::invalid_argument for a non-finite offset.
  [[nodiscard]] TwoCraftModel with_coil_offsets(const Eigen::Vector3d& offset_A_m,
                                                const Eigen::Vector3d& offset_B_m) const;
  [[nodiscard]] bool has_coil_offsets() const { return has_coil_offsets_; }
  [[nodiscard]] ForceModel force_model() const { return coils_ ? ForceModel::kNearField : ForceModel::kFarField; }
  /// The coils of a near-field model (unset for the far field).
  [[nodiscard]] const std::optional<CoilGeometry>& coils() const { return coils_; }

  /// Dipole forces and torques (Eqs. 21-26, 33-38) at coordinates q for inputs u.
  template <class S>
  ElectromagneticLoads<S> electromagnetic_loads(const CoordinateVector<S>& q, const InputVector<S>& u) const;

  /// M(q) of M q̈ = f, in the paper's row scaling (header comment).
  template <class S>
  MassMatrix<S> mass_matrix(const CoordinateVector<S>& q) const;

  /// f(q, q̇, u) of M q̈ = f: generalized loads minus velocity-product terms.
  template <class S>
  CoordinateVector<S> forcing(const CoordinateVector<S>& q, const CoordinateVector<S>& qdot,
                              const InputVector<S>& u) const;

  /// q̈ = M⁻¹ f, by the block structure of M (diagonal translation, lower-triangular gyrostats).
  template <class S>
  CoordinateVector<S> accelerations(const CoordinateVector<S>& q, const CoordinateVector<S>& qdot,
                                    const InputVector<S>& u) const;

  /// ẋ = [q̇; q̈] for x = [q; q̇].
  template <class S>
  StateVector<S> state_derivative(const StateVector<S>& x, const InputVector<S>& u) const;

  /// Residual M(q) q̈ − f(q, q̇, u): zero on any solution of the equations of motion.
  template <class S>
  CoordinateVector<S> residual(const CoordinateVector<S>& q, const CoordinateVector<S>& qdot,
                               const CoordinateVector<S>& qddot, const InputVector<S>& u) const;

  /// Total angular momentum about the centre of mass, global components (kg·m²/s): orbital motion of both
  /// craft, both bodies, both wheels. Conserved when only internal torques act (RW-3 motors, dipoles).
  template <class S>
  physics::Vector3<S> total_angular_momentum(const StateVector<S>& x) const;

  /// Absolute axial momenta of the two RW-3 wheels, h = I3D (ω3 + δ̇3) (Table 1, Eq. 55), [A, B] in N·m·s; zero when
  /// the wheel stores no momentum. ḣ = T_m3 exactly (Eq. 31), so a run's final h is ∫ of the RW-3 motor torque.
  [[nodiscard]] Eigen::Vector2d wheel_momenta_Nms(const StateVector<double>& x) const;

  /// The torque from outside the modelled array, global components (N·m): the reactions −C_GA T_Am − C_GB T_Bm of the
  /// motors whose wheels are not modelled (RW-1 and RW-2, and RW-3 too when it stores no momentum). So
  /// dH/dt = external_torque_Nm exactly, for total_angular_momentum H.
  [[nodiscard]] Eigen::Vector3d external_torque_Nm(const StateVector<double>& x, const InputVector<double>& u) const;

  /// Kinetic energy of both craft and wheels plus the dipole interaction energy −μA·B_B (J); conserved with
  /// constant body-fixed dipoles and zero motor torques. For a near-field model the interaction energy is the coils'
  /// −Σ (NI)(NI) M from the vector potential (double only: throws std::logic_error for AutoDiff scalars).
  template <class S>
  S total_energy(const StateVector<S>& x, const InputVector<S>& u) const;

 private:
  TwoCraftParameters parameters_;
  std::optional<CoilGeometry> coils_;  // set: near field
  Eigen::Vector3d coil_offset_A_m_ = Eigen::Vector3d::Zero(), coil_offset_B_m_ = Eigen::Vector3d::Zero();
  bool has_coil_offsets_ = false;
  std::shared_ptr<const physics::CircleQuadrature> rule_;  // the coils' quadrature, shared by copies
};

#define EMFF_TWO_CRAFT_MODEL_EXTERN(S)                                                                            \
  extern template ElectromagneticLoads<S> TwoCraftModel::electromagnetic_loads<S>(const CoordinateVector<S>&,     \
                                                                                  const InputVector<S>&) const;   \
  extern template MassMatrix<S> TwoCraftModel::mass_matrix<S>(const CoordinateVector<S>&) const;                  \
  extern template CoordinateVector<S> TwoCraftModel::forcing<S>(                                                  \
      const CoordinateVector<S>&, const CoordinateVector<S>&, const InputVector<S>&) const;                       \
  extern template CoordinateVector<S> TwoCraftModel::accelerations<S>(                                            \
      const CoordinateVector<S>&, const CoordinateVector<S>&, const InputVector<S>&) const;                       \
  extern template StateVector<S> TwoCraftModel::state_derivative<S>(const StateVector<S>&, const InputVector<S>&) \
      const;                                                                                                      \
  extern template CoordinateVector<S> TwoCraftModel::residual<S>(                                                 \
      const CoordinateVector<S>&, const CoordinateVector<S>&, const CoordinateVector<S>&, const InputVector<S>&)  \
      const;                                                                                                      \
  extern template physics::Vector3<S> TwoCraftModel::total_angular_momentum<S>(const StateVector<S>&) const;      \
  extern template S TwoCraftModel::total_energy<S>(const StateVector<S>&, const InputVector<S>&) const;

EMFF_TWO_CRAFT_MODEL_EXTERN(double)
EMFF_TWO_CRAFT_MODEL_EXTERN(AutoDiffState)
EMFF_TWO_CRAFT_MODEL_EXTERN(AutoDiffStateInput)
#undef EMFF_TWO_CRAFT_MODEL_EXTERN

}  // namespace emff::model
