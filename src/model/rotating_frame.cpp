#include "emff/model/rotating_frame.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "emff/model/autodiff.hpp"

namespace emff::model {

using physics::Matrix3;
using physics::Vector3;

namespace {

template <class S>
using Vector4 = Eigen::Matrix<S, 4, 1>;

/// Hamilton product of scalar-first quaternions: C(a ⊗ b) = C(a) C(b).
template <class S>
Vector4<S> quaternion_product(const Vector4<S>& a, const Vector4<S>& b) {
  return Vector4<S>(
      a(0) * b(0) - a(1) * b(1) - a(2) * b(2) - a(3) * b(3), a(0) * b(1) + a(1) * b(0) + a(2) * b(3) - a(3) * b(2),
      a(0) * b(2) - a(1) * b(3) + a(2) * b(0) + a(3) * b(1), a(0) * b(3) + a(1) * b(2) - a(2) * b(1) + a(3) * b(0));
}

/// The Cayley chart's quaternion [1, θ/2] (unnormalized; dcm_from_quaternion normalizes).
template <class S>
Vector4<S> cayley_quaternion(const Vector3<S>& theta) {
  return Vector4<S>(S(1), S(0.5) * theta(0), S(0.5) * theta(1), S(0.5) * theta(2));
}

double value_of(double x) { return x; }
template <class Derivatives>
double value_of(const Eigen::AutoDiffScalar<Derivatives>& x) {
  return x.value();
}

/// θ of a rotation R = Cayley(θ): with R's quaternion (w, v), R − Rᵀ = 4w[v]× and 1 + tr R = 4w², so
/// θ = 2v/w = 2 vee(R − Rᵀ)/(1 + tr R). Smooth wherever the rotation angle is below π.
template <class S>
Vector3<S> cayley_coordinates(const Matrix3<S>& R) {
  const S denominator = S(1) + R.trace();
  if (!(value_of(denominator) > 1e-12)) {
    throw std::domain_error("RotatingFrameChart: an attitude error of π (or more) is outside the tangent-space chart");
  }
  const S scale = S(2) / denominator;
  return Vector3<S>(scale * (R(2, 1) - R(1, 2)), scale * (R(0, 2) - R(2, 0)), scale * (R(1, 0) - R(0, 1)));
}

/// Rotation from G to the inertial frame at time t (spin about axis 3).
Eigen::Matrix3d inertial_from_rotating(double spin_rate, double time_s) { return physics::R3(spin_rate * time_s); }

}  // namespace

RotatingFrameChart::RotatingFrameChart(NCraftModel model, Eigen::VectorXd nominal_state, double spin_rate_rad_s)
    : model_(std::move(model)), spin_rate_(spin_rate_rad_s) {
  if (nominal_state.size() != model_.state_size()) {
    throw std::invalid_argument(fmt::format("RotatingFrameChart: nominal state has {} entries, the model needs {}",
                                            nominal_state.size(), model_.state_size()));
  }
  if (!(std::isfinite(spin_rate_) && spin_rate_ != 0.0)) {
    throw std::invalid_argument("RotatingFrameChart: spin_rate_rad_s must be finite and nonzero");
  }
  for (int i = 0; i < model_.craft_count(); ++i) {
    nominal_.push_back(craft_kinematics<double>(nominal_state, i));
    nominal_quaternion_.push_back(
        nominal_state.segment<4>(CraftStateLayout::start(i) + CraftStateLayout::kQuaternion).normalized());
    offsets_.push_back(size_);
    size_ += 12;
    for (int k = 0; k < 3; ++k) size_ += model_.craft()[static_cast<std::size_t>(i)].wheel_stores_momentum(k) ? 1 : 0;
  }
}

Eigen::VectorXd RotatingFrameChart::natural_scales(double length_m) const {
  const double spin = std::abs(spin_rate_);
  Eigen::VectorXd scale = Eigen::VectorXd::Constant(size_, spin);
  for (int i = 0; i < model_.craft_count(); ++i) {
    const int o = craft_offset(i);
    scale.segment<3>(o).setConstant(length_m);
    scale.segment<3>(o + 3).setConstant(spin * length_m);
    scale.segment<3>(o + 6).setConstant(1.0);
  }
  return scale;
}

double RotatingFrameChart::nominal_reach_m() const {
  double reach_m = 1.0;
  for (const auto& k : nominal_) reach_m = std::max(reach_m, k.position_N_m.norm());
  return reach_m;
}

std::string RotatingFrameChart::coordinate_name(int index) const {
  static const char* const kNames[12] = {"drho_x",  "drho_y",  "drho_z",  "drho_dot_x", "drho_dot_y", "drho_dot_z",
                                         "theta_1", "theta_2", "theta_3", "domega_1",   "domega_2",   "domega_3"};
  for (int i = model_.craft_count() - 1; i >= 0; --i) {
    const int local = index - craft_offset(i);
    if (local < 0) continue;
    if (local < 12) return fmt::format("sc{}.{}", i + 1, kNames[local]);
    int wheel = 12;
    for (int k = 0; k < 3; ++k) {
      if (!model_.craft()[static_cast<std::size_t>(i)].wheel_stores_momentum(k)) continue;
      if (wheel++ == local) return fmt::format("sc{}.dwheel_{}", i + 1, k + 1);
    }
  }
  throw std::out_of_range(fmt::format("RotatingFrameChart: no coordinate {}", index));
}

template <class S>
Eigen::Matrix<S, Eigen::Dynamic, 1> RotatingFrameChart::deviation(const std::vector<CraftKinematics<S>>& craft,
                                                                  double time_s) const {
  const Matrix3<S> C_GN = inertial_from_rotating(spin_rate_, time_s).transpose().cast<S>();
  const Vector3<S> spin_G(S(0), S(0), S(spin_rate_));
  Eigen::Matrix<S, Eigen::Dynamic, 1> z(size_);
  for (int i = 0; i < model_.craft_count(); ++i) {
    const CraftKinematics<S>& k = craft[static_cast<std::size_t>(i)];
    const CraftKinematics<double>& nominal = nominal_[static_cast<std::size_t>(i)];
    const int o = craft_offset(i);
    const Vector3<S> rho = C_GN * k.position_N_m;
    z.template segment<3>(o) = rho - nominal.position_N_m.cast<S>();
    z.template segment<3>(o + 3) = C_GN * k.velocity_N_m_s - spin_G.cross(rho);
    const Matrix3<S> error = nominal.C_NB.transpose().cast<S>() * C_GN * k.C_NB;  // C_GB,nomᵀ C_GB
    z.template segment<3>(o + 6) = cayley_coordinates<S>(error);
    z.template segment<3>(o + 9) = k.body_rate_B_rad_s - nominal.body_rate_B_rad_s.cast<S>();
    int w = o + 12;
    for (int axis = 0; axis < 3; ++axis) {
      if (!model_.craft()[static_cast<std::size_t>(i)].wheel_stores_momentum(axis)) continue;
      z(w++) = k.wheel_rate_rad_s(axis) - S(nominal.wheel_rate_rad_s(axis));
    }
  }
  return z;
}

Eigen::VectorXd RotatingFrameChart::deviation(const Eigen::VectorXd& n_craft_state, double time_s) const {
  std::vector<CraftKinematics<double>> craft;
  for (int i = 0; i < model_.craft_count(); ++i) craft.push_back(craft_kinematics<double>(n_craft_state, i));
  return deviation<double>(craft, time_s);
}

template <class S>
Eigen::Matrix<S, Eigen::Dynamic, 1> RotatingFrameChart::state(const Eigen::Matrix<S, Eigen::Dynamic, 1>& z,
                                                              double time_s) const {
  using std::cos;
  using std::sin;
  const Matrix3<S> C_NG = inertial_from_rotating(spin_rate_, time_s).cast<S>();
  const Vector3<S> spin_G(S(0), S(0), S(spin_rate_));
  const double half_angle = 0.5 * spin_rate_ * time_s;
  const Vector4<S> q_NG(S(cos(half_angle)), S(0), S(0), S(sin(half_angle)));
  Eigen::Matrix<S, Eigen::Dynamic, 1> x(model_.state_size());
  for (int i = 0; i < model_.craft_count(); ++i) {
    const CraftKinematics<double>& nominal = nominal_[static_cast<std::size_t>(i)];
    const int o = craft_offset(i);
    const int s = CraftStateLayout::start(i);
    const Vector3<S> rho = nominal.position_N_m.cast<S>() + z.template segment<3>(o);
    const Vector3<S> rho_dot = z.template segment<3>(o + 3);
    x.template segment<3>(s) = C_NG * rho;
    x.template segment<3>(s + CraftStateLayout::kVelocity) = C_NG * (rho_dot + spin_G.cross(rho));
    const Vector4<S> q_GB = quaternion_product<S>(nominal_quaternion_[static_cast<std::size_t>(i)].cast<S>(),
                                                  cayley_quaternion<S>(z.template segment<3>(o + 6)));
    const Vector4<S> q = quaternion_product<S>(q_NG, q_GB);
    x.template segment<4>(s + CraftStateLayout::kQuaternion) = q / S(sqrt(q.squaredNorm()));
    x.template segment<3>(s + CraftStateLayout::kBodyRate) =
        nominal.body_rate_B_rad_s.cast<S>() + z.template segment<3>(o + 9);
    int w = o + 12;
    for (int axis = 0; axis < 3; ++axis) {
      const bool stores = model_.craft()[static_cast<std::size_t>(i)].wheel_stores_momentum(axis);
      x(s + CraftStateLayout::kWheelRate + axis) = S(nominal.wheel_rate_rad_s(axis)) + (stores ? S(z(w++)) : S(0));
    }
  }
  return x;
}

template <class S>
Eigen::Matrix<S, Eigen::Dynamic, 1> RotatingFrameChart::deviation_derivative(
    const Eigen::Matrix<S, Eigen::Dynamic, 1>& z, const Eigen::Matrix<S, Eigen::Dynamic, 1>& u, double time_s) const {
  const Eigen::Matrix<S, Eigen::Dynamic, 1> x = state<S>(z, time_s);
  Eigen::Matrix<S, Eigen::Dynamic, 1> xdot;
  model_.state_derivative<S>(x, u, xdot);
  const Matrix3<S> C_GN = inertial_from_rotating(spin_rate_, time_s).transpose().cast<S>();
  const Vector3<S> spin_G(S(0), S(0), S(spin_rate_));
  Eigen::Matrix<S, Eigen::Dynamic, 1> zdot(size_);
  for (int i = 0; i < model_.craft_count(); ++i) {
    const CraftKinematics<double>& nominal = nominal_[static_cast<std::size_t>(i)];
    const int o = craft_offset(i);
    const int s = CraftStateLayout::start(i);
    const Vector3<S> rho = nominal.position_N_m.cast<S>() + z.template segment<3>(o);
    const Vector3<S> rho_dot = z.template segment<3>(o + 3);
    const Vector3<S> acceleration_G = C_GN * Vector3<S>(xdot.template segment<3>(s + CraftStateLayout::kVelocity));
    zdot.template segment<3>(o) = rho_dot;
    zdot.template segment<3>(o + 3) =
        acceleration_G - S(2) * spin_G.cross(rho_dot) - spin_G.cross(Vector3<S>(spin_G.cross(rho)));
    const Vector3<S> theta = z.template segment<3>(o + 6);
    const Matrix3<S> C_GB = nominal.C_NB.cast<S>() * dcm_from_quaternion<S>(cayley_quaternion<S>(theta));
    const Vector3<S> omega = nominal.body_rate_B_rad_s.cast<S>() + z.template segment<3>(o + 9);
    const Vector3<S> omega_rel = omega - C_GB.transpose() * spin_G;
    zdot.template segment<3>(o + 6) =
        omega_rel + S(0.5) * theta.cross(omega_rel) + S(0.25) * theta * S(theta.dot(omega_rel));
    zdot.template segment<3>(o + 9) = xdot.template segment<3>(s + CraftStateLayout::kBodyRate);
    int w = o + 12;
    for (int axis = 0; axis < 3; ++axis) {
      if (!model_.craft()[static_cast<std::size_t>(i)].wheel_stores_momentum(axis)) continue;
      zdot(w++) = xdot(s + CraftStateLayout::kWheelRate + axis);
    }
  }
  return zdot;
}

#define EMFF_ROTATING_FRAME_INSTANTIATE(S)                                                  \
  template Eigen::Matrix<S, Eigen::Dynamic, 1> RotatingFrameChart::deviation<S>(            \
      const std::vector<CraftKinematics<S>>&, double) const;                                \
  template Eigen::Matrix<S, Eigen::Dynamic, 1> RotatingFrameChart::state<S>(                \
      const Eigen::Matrix<S, Eigen::Dynamic, 1>&, double) const;                            \
  template Eigen::Matrix<S, Eigen::Dynamic, 1> RotatingFrameChart::deviation_derivative<S>( \
      const Eigen::Matrix<S, Eigen::Dynamic, 1>&, const Eigen::Matrix<S, Eigen::Dynamic, 1>&, double) const;
EMFF_ROTATING_FRAME_INSTANTIATE(double)
EMFF_ROTATING_FRAME_INSTANTIATE(AutoDiffDirectional)

}  // namespace emff::model
