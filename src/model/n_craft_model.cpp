#include "emff/model/n_craft_model.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <unsupported/Eigen/AutoDiff>

#include "emff/model/autodiff.hpp"
#include "emff/physics/dipole.hpp"

namespace emff::model {

using physics::Matrix3;
using physics::Vector3;

template <class S>
Matrix3<S> dcm_from_quaternion(const Eigen::Matrix<S, 4, 1>& q_raw) {
  using std::sqrt;
  const S norm = sqrt(q_raw.squaredNorm());
  const S w = q_raw(0) / norm, x = q_raw(1) / norm, y = q_raw(2) / norm, z = q_raw(3) / norm;
  Matrix3<S> C;
  C << S(1) - S(2) * (y * y + z * z), S(2) * (x * y - w * z), S(2) * (x * z + w * y),  //
      S(2) * (x * y + w * z), S(1) - S(2) * (x * x + z * z), S(2) * (y * z - w * x),   //
      S(2) * (x * z - w * y), S(2) * (y * z + w * x), S(1) - S(2) * (x * x + y * y);
  return C;
}

NCraftModel::NCraftModel(std::vector<FreeCraftParameters> craft) : craft_(std::move(craft)) {
  if (craft_.size() < 2) throw std::invalid_argument("NCraftModel needs at least two spacecraft");
  for (std::size_t i = 0; i < craft_.size(); ++i) {
    const auto& c = craft_[i];
    auto bad = [&](const std::string& what) { throw std::invalid_argument(fmt::format("spacecraft {}: {}", i, what)); };
    if (!(std::isfinite(c.mass_kg) && c.mass_kg > 0)) bad("mass_kg must be finite and > 0");
    for (int k = 0; k < 3; ++k) {
      if (!(std::isfinite(c.inertia_kg_m2[k]) && c.inertia_kg_m2[k] > 0)) bad("inertia_kg_m2 must be finite and > 0");
      if (!(std::isfinite(c.wheel_axial_inertia_kg_m2[k]) && c.wheel_axial_inertia_kg_m2[k] >= 0)) {
        bad("wheel_axial_inertia_kg_m2 must be finite and >= 0 (0: a pure torque source)");
      }
    }
  }
}

namespace {

template <class S>
struct CraftView {
  Vector3<S> r, v, w, wheel;
  Eigen::Matrix<S, 4, 1> q;
  Matrix3<S> C;  // body → inertial
};

template <class S>
CraftView<S> view(const Eigen::Matrix<S, Eigen::Dynamic, 1>& x, int i) {
  CraftView<S> c;
  using L = CraftStateLayout;
  const int o = L::start(i);
  c.r = x.template segment<3>(o + L::kPosition);
  c.v = x.template segment<3>(o + L::kVelocity);
  c.q = x.template segment<4>(o + L::kQuaternion);
  c.w = x.template segment<3>(o + L::kBodyRate);
  c.wheel = x.template segment<3>(o + L::kWheelRate);
  c.C = dcm_from_quaternion(c.q);
  return c;
}

template <class S>
Vector3<S> dipole_inertial(const Eigen::Matrix<S, Eigen::Dynamic, 1>& u, const CraftView<S>& c, int i) {
  return c.C * Vector3<S>(u.template segment<3>(CraftInputLayout::start(i) + CraftInputLayout::kDipole));
}

template <class S>
Vector3<S> body_momentum(const FreeCraftParameters& p, const CraftView<S>& c) {
  Vector3<S> H;
  for (int k = 0; k < 3; ++k) {
    H(k) = S(p.inertia_kg_m2[k]) * c.w(k) + S(p.wheel_axial_inertia_kg_m2[k]) * (c.w(k) + c.wheel(k));
  }
  return H;
}

}  // namespace

template <class S>
void NCraftModel::state_derivative(const Eigen::Matrix<S, Eigen::Dynamic, 1>& x,
                                   const Eigen::Matrix<S, Eigen::Dynamic, 1>& u,
                                   Eigen::Matrix<S, Eigen::Dynamic, 1>& xdot) const {
  const int n = craft_count();
  xdot.resize(state_size());
  for (int i = 0; i < n; ++i) {
    const CraftView<S> ci = view(x, i);
    const Vector3<S> mu_i = dipole_inertial(u, ci, i);
    Vector3<S> force = Vector3<S>::Zero(), torque_N = Vector3<S>::Zero();
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      const CraftView<S> cj = view(x, j);
      const Vector3<S> mu_j = dipole_inertial(u, cj, j);
      const Vector3<S> offset = ci.r - cj.r;
      force += physics::far_field_force(mu_i, mu_j, offset);
      torque_N += physics::far_field_torque(mu_i, mu_j, offset);
    }
    const FreeCraftParameters& p = craft_[static_cast<std::size_t>(i)];
    using L = CraftStateLayout;
    const int o = L::start(i);
    xdot.template segment<3>(o + L::kPosition) = ci.v;
    xdot.template segment<3>(o + L::kVelocity) = force / S(p.mass_kg);
    // q̇ = ½ q ⊗ (0, ω), plus a pull toward |q| = 1.
    const Eigen::Matrix<S, 4, 1>& q = ci.q;
    const Vector3<S>& w = ci.w;
    Eigen::Matrix<S, 4, 1> qdot;
    qdot << -q(1) * w(0) - q(2) * w(1) - q(3) * w(2), q(0) * w(0) + q(2) * w(2) - q(3) * w(1),
        q(0) * w(1) - q(1) * w(2) + q(3) * w(0), q(0) * w(2) + q(1) * w(1) - q(2) * w(0);
    qdot *= S(0.5);
    qdot += S(quaternion_stabilization_per_s) * (S(1) - q.squaredNorm()) * q;
    xdot.template segment<4>(o + L::kQuaternion) = qdot;
    // Gyrostat: J ω̇ = T − T_m − ω × H, and each wheel's axial law I_w (ω̇_k + Ω̇_k) = T_m,k; a torque-source wheel
    // (I_w = 0) has no axial law and keeps its rate.
    const Vector3<S> torque_B = ci.C.transpose() * torque_N;
    const Vector3<S> motor = u.template segment<3>(CraftInputLayout::start(i) + CraftInputLayout::kMotorTorque);
    const Vector3<S> rhs = torque_B - motor - w.cross(body_momentum(p, ci));
    Vector3<S> w_dot, wheel_dot;
    for (int k = 0; k < 3; ++k) {
      w_dot(k) = rhs(k) / S(p.inertia_kg_m2[k]);
      wheel_dot(k) = p.wheel_stores_momentum(k) ? S(motor(k) / S(p.wheel_axial_inertia_kg_m2[k]) - w_dot(k)) : S(0);
    }
    xdot.template segment<3>(o + L::kBodyRate) = w_dot;
    xdot.template segment<3>(o + L::kWheelRate) = wheel_dot;
  }
}

template <class S>
Vector3<S> NCraftModel::linear_momentum(const Eigen::Matrix<S, Eigen::Dynamic, 1>& x) const {
  Vector3<S> P = Vector3<S>::Zero();
  for (int i = 0; i < craft_count(); ++i) P += S(craft_[static_cast<std::size_t>(i)].mass_kg) * view(x, i).v;
  return P;
}

template <class S>
Vector3<S> NCraftModel::angular_momentum(const Eigen::Matrix<S, Eigen::Dynamic, 1>& x) const {
  Vector3<S> H = Vector3<S>::Zero();
  for (int i = 0; i < craft_count(); ++i) {
    const auto& p = craft_[static_cast<std::size_t>(i)];
    const CraftView<S> c = view(x, i);
    H += S(p.mass_kg) * c.r.cross(c.v) + c.C * body_momentum(p, c);
  }
  return H;
}

template <class S>
S NCraftModel::energy(const Eigen::Matrix<S, Eigen::Dynamic, 1>& x,
                      const Eigen::Matrix<S, Eigen::Dynamic, 1>& u) const {
  S E(0);
  for (int i = 0; i < craft_count(); ++i) {
    const auto& p = craft_[static_cast<std::size_t>(i)];
    const CraftView<S> c = view(x, i);
    E += S(0.5 * p.mass_kg) * c.v.squaredNorm();
    for (int k = 0; k < 3; ++k) {
      E += S(0.5 * p.inertia_kg_m2[k]) * c.w(k) * c.w(k) +
           S(0.5 * p.wheel_axial_inertia_kg_m2[k]) * (c.w(k) + c.wheel(k)) * (c.w(k) + c.wheel(k));
    }
    for (int j = i + 1; j < craft_count(); ++j) {
      const CraftView<S> cj = view(x, j);
      E += physics::interaction_energy(dipole_inertial(u, c, i), dipole_inertial(u, cj, j), Vector3<S>(c.r - cj.r));
    }
  }
  return E;
}

#define EMFF_N_CRAFT_INSTANTIATE(S)                                                                       \
  template Matrix3<S> dcm_from_quaternion<S>(const Eigen::Matrix<S, 4, 1>&);                              \
  template void NCraftModel::state_derivative<S>(const Eigen::Matrix<S, Eigen::Dynamic, 1>&,              \
                                                 const Eigen::Matrix<S, Eigen::Dynamic, 1>&,              \
                                                 Eigen::Matrix<S, Eigen::Dynamic, 1>&) const;             \
  template Vector3<S> NCraftModel::linear_momentum<S>(const Eigen::Matrix<S, Eigen::Dynamic, 1>&) const;  \
  template Vector3<S> NCraftModel::angular_momentum<S>(const Eigen::Matrix<S, Eigen::Dynamic, 1>&) const; \
  template S NCraftModel::energy<S>(const Eigen::Matrix<S, Eigen::Dynamic, 1>&,                           \
                                    const Eigen::Matrix<S, Eigen::Dynamic, 1>&) const;
EMFF_N_CRAFT_INSTANTIATE(double)
EMFF_N_CRAFT_INSTANTIATE(AutoDiffDirectional)

}  // namespace emff::model
