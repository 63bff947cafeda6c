#pragma once
/// Deviation coordinates of the N-craft model about a relative equilibrium spinning at a constant rate about the
/// inertial axis 3, expressed in the frame G that spins with it (docs/n-craft-model.md §4). In G the
/// steady spin is a fixed point, so the linearization is time invariant, as the paper's is (Sec. III.B).
///
/// Per craft, in this order:
///   δρ (3, m)     G-components of the position minus the nominal's,
///   δρ̇ (3, m/s)   G-components of the velocity relative to G (zero on the nominal),
///   θ (3, rad)    attitude error in the tangent space: C_GB = C_GB,nom · Cayley(θ), the rotation of the quaternion
///                 [1, θ/2] normalized. It agrees with the rotation vector to first order and, unlike quaternion
///                 components, has exactly three coordinates,
///   δω (3, rad/s) body rate minus the nominal's (body components),
///   δΩ_k (rad/s)  rate of each momentum-storing wheel minus the nominal's (torque-source wheels have no state).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "emff/model/craft_kinematics.hpp"
#include "emff/model/n_craft_model.hpp"

namespace emff::model {

class RotatingFrameChart {
 public:
  /// `nominal_state` is the N-craft state at t = 0, when G and the inertial frame coincide; the spin is about the
  /// inertial axis 3 at `spin_rate_rad_s` (nonzero). Throws std::invalid_argument on a size mismatch.
  RotatingFrameChart(NCraftModel model, Eigen::VectorXd nominal_state, double spin_rate_rad_s);

  [[nodiscard]] int size() const { return size_; }
  [[nodiscard]] const NCraftModel& model() const { return model_; }
  [[nodiscard]] double spin_rate_rad_s() const { return spin_rate_; }
  /// Name of deviation coordinate i, e.g. "sc1.drho_x", "sc2.theta_3", "sc1.dwheel_3".
  [[nodiscard]] std::string coordinate_name(int i) const;
  /// Index of the first coordinate of craft i.
  [[nodiscard]] int craft_offset(int i) const { return offsets_[static_cast<std::size_t>(i)]; }
  /// Natural size of each coordinate on the steady spin, for scaling: `length_m` for positions, Ω·length for
  /// velocities, 1 rad for attitudes, |Ω| for body and wheel rates. Their rates of change are |Ω| times these.
  [[nodiscard]] Eigen::VectorXd natural_scales(double length_m) const;
  /// The largest nominal distance from the origin, at least 1 m: the default length for natural_scales.
  [[nodiscard]] double nominal_reach_m() const;

  /// z = Z(kinematics, t): the deviation of the craft (one CraftKinematics each) at time t. The chart covers attitude
  /// errors below π (θ grows without bound as the error approaches π); std::domain_error beyond.
  template <class S>
  Eigen::Matrix<S, Eigen::Dynamic, 1> deviation(const std::vector<CraftKinematics<S>>& craft, double time_s) const;
  /// The same from an N-craft state vector.
  Eigen::VectorXd deviation(const Eigen::VectorXd& n_craft_state, double time_s) const;

  /// X(z, t): the N-craft state (quaternions, torque-source wheels at their nominal rates) of deviation z.
  template <class S>
  Eigen::Matrix<S, Eigen::Dynamic, 1> state(const Eigen::Matrix<S, Eigen::Dynamic, 1>& z, double time_s) const;

  /// ż = g(z, u): the exact nonlinear dynamics in these coordinates. The model's ẋ, with
  ///   d(δρ̇)/dt = C_GN a − 2 Ω×ρ̇ − Ω×(Ω×ρ) (Coriolis and centrifugal terms of G),
  ///   θ̇ = ω_rel + ½ θ×ω_rel + ¼ θ (θ·ω_rel), ω_rel = ω − C_BG Ω_G (the Cayley chart's kinematics).
  /// g does not depend on t, because the model is invariant under rotations about axis 3; `time_s` is kept so
  /// tests can show it.
  template <class S>
  Eigen::Matrix<S, Eigen::Dynamic, 1> deviation_derivative(const Eigen::Matrix<S, Eigen::Dynamic, 1>& z,
                                                           const Eigen::Matrix<S, Eigen::Dynamic, 1>& u,
                                                           double time_s = 0.0) const;

 private:
  NCraftModel model_;
  double spin_rate_;
  std::vector<CraftKinematics<double>> nominal_;  // at t = 0
  std::vector<Eigen::Vector4d> nominal_quaternion_;
  std::vector<int> offsets_;
  int size_ = 0;
};

}  // namespace emff::model
