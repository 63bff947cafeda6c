#pragma once
/// N free spacecraft in inertial coordinates: each a gyrostat with three reaction wheels on its body axes
/// and three orthogonal body-fixed electromagnets, attitude as a unit quaternion. Pairwise far-field dipole forces and
/// torques (the same physics functions as the paper's model), or with with_near_field the exact loads between each
/// pair's coils (physics/coil_triad.hpp, as TwoCraftModel::with_near_field); no assumption of identical craft or a
/// fixed centre of mass. Templated on the scalar type like TwoCraftModel.
///
/// State per craft (16): r_N (3, m), v_N (3, m/s), q_BN (4, scalar first, body→inertial rotation), ω_B (3, rad/s,
/// body components), Ω_w (3, rad/s, wheel rates relative to the body). Inputs per craft (6): dipole_B (3, A·m²),
/// motor torque on each wheel (3, N·m; the body receives the opposite).
///
/// A wheel of zero axial inertia is a pure torque source (the paper's RW-1 and RW-2, Sec. I): its motor torque still
/// acts on the body, but the wheel stores no momentum and its rate state stays constant. Its reaction is not
/// modelled, so such a motor torque is an external torque on the array: dH/dt = −Σ C_NB T_m over those wheels.
#include <Eigen/Core>
#include <array>
#include <memory>
#include <optional>
#include <vector>

#include "emff/model/autodiff.hpp"
#include "emff/model/parameters.hpp"
#include "emff/physics/gauss_legendre.hpp"
#include "emff/physics/rotations.hpp"

namespace emff::model {

/// Where each quantity of one craft stands in the N-craft state vector: craft i's entries start at start(i). Every
/// file that reads or writes a state by index uses these names (the order is documented in the header comment).
struct CraftStateLayout {
  static constexpr int kPosition = 0;    ///< r_N (3, m)
  static constexpr int kVelocity = 3;    ///< v_N (3, m/s)
  static constexpr int kQuaternion = 6;  ///< q_BN (4, scalar first)
  static constexpr int kBodyRate = 10;   ///< ω_B (3, rad/s, body components)
  static constexpr int kWheelRate = 13;  ///< Ω_w (3, rad/s, relative to the body)
  static constexpr int kSize = 16;
  static constexpr int start(int craft) { return kSize * craft; }
};
static_assert(CraftStateLayout::kVelocity == CraftStateLayout::kPosition + 3 &&
                  CraftStateLayout::kQuaternion == CraftStateLayout::kVelocity + 3 &&
                  CraftStateLayout::kBodyRate == CraftStateLayout::kQuaternion + 4 &&
                  CraftStateLayout::kWheelRate == CraftStateLayout::kBodyRate + 3 &&
                  CraftStateLayout::kSize == CraftStateLayout::kWheelRate + 3,
              "the craft state layout is contiguous, in the order of the header comment");

/// The same for the input vector: craft i's body-fixed dipole, then the motor torques on its three wheels.
struct CraftInputLayout {
  static constexpr int kDipole = 0;       ///< μ_B (3, A·m²)
  static constexpr int kMotorTorque = 3;  ///< T_m (3, N·m, on each wheel; the body receives the opposite)
  static constexpr int kSize = 6;
  static constexpr int start(int craft) { return kSize * craft; }
};
static_assert(CraftInputLayout::kMotorTorque == CraftInputLayout::kDipole + 3 &&
                  CraftInputLayout::kSize == CraftInputLayout::kMotorTorque + 3,
              "the craft input layout is contiguous, dipole first");

inline constexpr int kCraftStates = CraftStateLayout::kSize;
inline constexpr int kCraftInputs = CraftInputLayout::kSize;

/// One craft of the N-craft model.
struct FreeCraftParameters {
  double mass_kg = 608.9;  ///< total translating mass (body and wheels)
  std::array<double, 3> inertia_kg_m2 = {
      7.08, 7.08,
      10.0};  ///< principal inertia of the body with the wheels' transverse inertias, without their axial ones
  /// Axial inertia of the wheel on each body axis; 0 makes that wheel a pure torque source (header comment).
  std::array<double, 3> wheel_axial_inertia_kg_m2 = {0.1, 0.1, 0.1};

  /// True when the wheel on body axis k stores momentum (axial inertia > 0), false for a pure torque source.
  [[nodiscard]] bool wheel_stores_momentum(int k) const {
    return wheel_axial_inertia_kg_m2[static_cast<std::size_t>(k)] > 0;
  }
  bool operator==(const FreeCraftParameters&) const = default;
};

class NCraftModel;

/// Scratch space of NCraftModel's evaluations in scalar S, sized once for a model (Pinocchio's Model/Data split):
/// with it, state_derivative allocates nothing. One per thread.
template <class S>
struct NCraftWorkspace {
  explicit NCraftWorkspace(const NCraftModel& model);
  std::vector<physics::Matrix3<S>> C_NB;      ///< body → inertial, per craft
  std::vector<physics::Vector3<S>> dipole_N;  ///< inertial components, per craft
  std::vector<physics::Vector3<S>> force_N, torque_N;
};

/// The same for the exact Jacobian: the AutoDiff copies of x and u and the AutoDiff workspace.
struct NCraftJacobianWorkspace {
  explicit NCraftJacobianWorkspace(const NCraftModel& model);
  Eigen::Matrix<AutoDiffDirectional, Eigen::Dynamic, 1> x, u, xdot;
  NCraftWorkspace<AutoDiffDirectional> scalar;
};

class NCraftModel {
 public:
  /// Throws std::invalid_argument for fewer than two craft or non-physical parameters.
  explicit NCraftModel(std::vector<FreeCraftParameters> craft);

  [[nodiscard]] int craft_count() const { return static_cast<int>(craft_.size()); }
  [[nodiscard]] int state_size() const { return kCraftStates * craft_count(); }
  [[nodiscard]] int input_size() const { return kCraftInputs * craft_count(); }
  [[nodiscard]] const std::vector<FreeCraftParameters>& craft() const { return craft_; }

  /// The same craft with the loads between every pair from their coils' exact fields
  /// (physics/coil_triad.hpp) instead of the point dipoles: each craft carries three orthogonal, co-centred circular
  /// coils of radius R on its body axes, centred on its centre of mass. The inputs stay the coils' dipoles
  /// μ = N I π R² (body components). Each craft's force and torque (about its centre) are integrated over its own
  /// wires in the other's field, so Newton's third law and the balance of angular momentum hold only to the
  /// quadrature's accuracy. Copies share the quadrature rule. Throws std::invalid_argument for a radius that is not
  /// finite and > 0, or an order not in [2, 512].
  [[nodiscard]] NCraftModel with_near_field(const CoilGeometry& coils) const;
  /// The point-dipole model of the same craft.
  [[nodiscard]] NCraftModel far_field() const;
  /// The same model with each craft's coils centred at `offsets_m` (body components, one per craft) from its centre of
  /// mass, not at it: the loads act between the coils' centres, and each craft's torque about its centre of mass gains
  /// the lever arm's moment of its force. Internal loads still: the total angular momentum is conserved (far field).
  /// Throws std::invalid_argument for another count or a non-finite offset. far_field() keeps the offsets.
  [[nodiscard]] NCraftModel with_coil_offsets(const std::vector<Eigen::Vector3d>& offsets_m) const;
  /// The coils' offsets from the centres of mass (empty: at them).
  [[nodiscard]] const std::vector<Eigen::Vector3d>& coil_offsets_m() const { return coil_offsets_m_; }
  [[nodiscard]] ForceModel force_model() const { return coils_ ? ForceModel::kNearField : ForceModel::kFarField; }
  /// The coils of a near-field model (unset for the far field).
  [[nodiscard]] const std::optional<CoilGeometry>& coils() const { return coils_; }

  /// ẋ for state x and inputs u (sizes state_size(), input_size()); the quaternion derivative includes a term that
  /// pulls |q| back to 1 (rate `quaternion_stabilization_per_s`), so integration keeps it normalized. In the far field
  /// each pair's force is computed once and applied to both craft (±), so Σ F = 0 to rounding of the sum alone; in the
  /// near field each craft's loads are computed separately (with_near_field). With a workspace it allocates nothing
  /// (tests/sim/no_allocation_test.cpp); `xdot` must have state_size() entries.
  template <class S>
  void state_derivative(Eigen::Ref<const Eigen::Matrix<S, Eigen::Dynamic, 1>> x,
                        Eigen::Ref<const Eigen::Matrix<S, Eigen::Dynamic, 1>> u,
                        Eigen::Ref<Eigen::Matrix<S, Eigen::Dynamic, 1>> xdot, NCraftWorkspace<S>& workspace) const;
  /// The same, resizing xdot and with a workspace of its own (allocates: for tests and one-off calls).
  template <class S>
  void state_derivative(const Eigen::Matrix<S, Eigen::Dynamic, 1>& x, const Eigen::Matrix<S, Eigen::Dynamic, 1>& u,
                        Eigen::Matrix<S, Eigen::Dynamic, 1>& xdot) const;
  /// ∂ẋ/∂x (state_size() square) at (x, u), exactly: one forward AutoDiff pass per state, no allocation.
  void state_jacobian(Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<const Eigen::VectorXd> u,
                      Eigen::Ref<Eigen::MatrixXd> jacobian, NCraftJacobianWorkspace& workspace) const;

  /// Σ m v (N·s).
  template <class S>
  physics::Vector3<S> linear_momentum(const Eigen::Matrix<S, Eigen::Dynamic, 1>& x) const;
  /// Σ (m r × v + C_NB (J ω + I_w (ω + Ω))) about the inertial origin (kg·m²/s).
  template <class S>
  physics::Vector3<S> angular_momentum(const Eigen::Matrix<S, Eigen::Dynamic, 1>& x) const;
  /// Kinetic energy (translation, bodies, wheels) plus Σ_{i<j} −μ_i·B_j(r_i) (J). For a near-field model the
  /// interaction energy is the coils' Σ_{i<j} −Σ (NI)(NI) M from the vector potential
  /// (physics::coil_triad_interaction_energy; double only: throws std::logic_error for AutoDiff scalars).
  template <class S>
  S energy(const Eigen::Matrix<S, Eigen::Dynamic, 1>& x, const Eigen::Matrix<S, Eigen::Dynamic, 1>& u) const;

  double quaternion_stabilization_per_s = 1e-3;

 private:
  std::vector<FreeCraftParameters> craft_;
  std::optional<CoilGeometry> coils_;                      // set: near field
  std::vector<Eigen::Vector3d> coil_offsets_m_;            // empty: the coils at the centres of mass
  std::shared_ptr<const physics::CircleQuadrature> rule_;  // the coils' quadrature, shared by copies
};

/// Body→inertial DCM of a (not necessarily unit) quaternion [w x y z]; normalized inside.
template <class S>
physics::Matrix3<S> dcm_from_quaternion(const Eigen::Matrix<S, 4, 1>& q);

}  // namespace emff::model
