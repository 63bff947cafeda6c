#include "emff/model/n_craft_model.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <type_traits>
#include <unsupported/Eigen/AutoDiff>

#include "emff/model/autodiff.hpp"
#include "emff/physics/coil_triad.hpp"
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

NCraftModel NCraftModel::with_near_field(const CoilGeometry& coils) const {
  if (!(std::isfinite(coils.radius_m) && coils.radius_m > 0.0)) {
    throw std::invalid_argument(
        fmt::format("near-field coils: the radius must be finite and > 0 m, not {:g}", coils.radius_m));
  }
  if (coils.quadrature_nodes < 2 || coils.quadrature_nodes > 512) {
    throw std::invalid_argument(
        fmt::format("near-field coils: the quadrature order must be in [2, 512], not {}", coils.quadrature_nodes));
  }
  NCraftModel near(*this);
  near.coils_ = coils;
  near.rule_ = std::make_shared<const physics::CircleQuadrature>(
      coils.rule == CoilQuadratureRule::kTrapezoid ? physics::circle_trapezoid(coils.quadrature_nodes)
                                                   : physics::circle_gauss_legendre(coils.quadrature_nodes));
  return near;
}

NCraftModel NCraftModel::with_coil_offsets(const std::vector<Eigen::Vector3d>& offsets_m) const {
  if (static_cast<int>(offsets_m.size()) != craft_count()) {
    throw std::invalid_argument(fmt::format("coil offsets: {} for {} craft", offsets_m.size(), craft_count()));
  }
  for (const Eigen::Vector3d& d : offsets_m) {
    if (!d.allFinite()) throw std::invalid_argument("coil offsets: every offset must be finite");
  }
  NCraftModel moved(*this);
  moved.coil_offsets_m_ = offsets_m;
  return moved;
}

NCraftModel NCraftModel::far_field() const {
  NCraftModel far(*this);
  far.coils_.reset();
  far.rule_.reset();
  return far;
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

/// H = J ω + I_w∘(ω + Ω) in body components: the gyrostat's angular momentum.
template <class S>
Vector3<S> body_momentum(const FreeCraftParameters& p, const Vector3<S>& w, const Vector3<S>& wheel) {
  Vector3<S> H;
  for (int k = 0; k < 3; ++k) {
    H(k) = S(p.inertia_kg_m2[k]) * w(k) + S(p.wheel_axial_inertia_kg_m2[k]) * (w(k) + wheel(k));
  }
  return H;
}

}  // namespace

template <class S>
NCraftWorkspace<S>::NCraftWorkspace(const NCraftModel& model)
    : C_NB(static_cast<std::size_t>(model.craft_count())),
      dipole_N(static_cast<std::size_t>(model.craft_count())),
      force_N(static_cast<std::size_t>(model.craft_count())),
      torque_N(static_cast<std::size_t>(model.craft_count())) {}

NCraftJacobianWorkspace::NCraftJacobianWorkspace(const NCraftModel& model)
    : x(model.state_size()), u(model.input_size()), xdot(model.state_size()), scalar(model) {}

template <class S>
void NCraftModel::state_derivative(Eigen::Ref<const Eigen::Matrix<S, Eigen::Dynamic, 1>> x,
                                   Eigen::Ref<const Eigen::Matrix<S, Eigen::Dynamic, 1>> u,
                                   Eigen::Ref<Eigen::Matrix<S, Eigen::Dynamic, 1>> xdot, NCraftWorkspace<S>& ws) const {
  using L = CraftStateLayout;
  using I = CraftInputLayout;
  const int n = craft_count();
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    ws.C_NB[k] = dcm_from_quaternion<S>(Eigen::Matrix<S, 4, 1>(x.template segment<4>(L::start(i) + L::kQuaternion)));
    ws.dipole_N[k] = ws.C_NB[k] * Vector3<S>(u.template segment<3>(I::start(i) + I::kDipole));
    ws.force_N[k].setZero();
    ws.torque_N[k].setZero();
  }
  const bool offsets = !coil_offsets_m_.empty();
  // Where craft i's coils are (inertial): its centre of mass, moved by its coils' offset.
  auto centre = [&](int i) -> Vector3<S> {
    const Vector3<S> r = x.template segment<3>(L::start(i) + L::kPosition);
    if (!offsets) return r;
    return r + ws.C_NB[static_cast<std::size_t>(i)] * coil_offsets_m_[static_cast<std::size_t>(i)].template cast<S>();
  };
  if (coils_) {
    // The coils' exact loads: each craft's own wires in the other's field, both computed (their forces cancel and
    // their torques balance only to the quadrature's accuracy, tests/physics/coil_triad_test.cpp).
    for (int i = 0; i < n; ++i) {
      const auto a = static_cast<std::size_t>(i);
      const physics::CoilTriadPose<S> pose_i{
          ws.C_NB[a], centre(i), Vector3<S>(u.template segment<3>(I::start(i) + I::kDipole)), coils_->radius_m};
      for (int j = i + 1; j < n; ++j) {
        const auto b = static_cast<std::size_t>(j);
        const physics::CoilTriadPose<S> pose_j{
            ws.C_NB[b], centre(j), Vector3<S>(u.template segment<3>(I::start(j) + I::kDipole)), coils_->radius_m};
        const physics::CoilLoads<S> on_i = physics::coil_triad_loads(pose_i, pose_j, *rule_);
        const physics::CoilLoads<S> on_j = physics::coil_triad_loads(pose_j, pose_i, *rule_);
        ws.force_N[a] += on_i.force_G_N;
        ws.force_N[b] += on_j.force_G_N;
        ws.torque_N[a] += on_i.torque_G_Nm;
        ws.torque_N[b] += on_j.torque_G_Nm;
      }
    }
  } else {
    // Every pair once: the force on i and its reaction on j, and each one's torque from the other's field.
    for (int i = 0; i < n; ++i) {
      const auto a = static_cast<std::size_t>(i);
      for (int j = i + 1; j < n; ++j) {
        const auto b = static_cast<std::size_t>(j);
        const Vector3<S> offset = centre(i) - centre(j);
        const Vector3<S> force = physics::far_field_force<S>(ws.dipole_N[a], ws.dipole_N[b], offset);
        ws.force_N[a] += force;
        ws.force_N[b] -= force;
        ws.torque_N[a] += physics::far_field_torque<S>(ws.dipole_N[a], ws.dipole_N[b], offset);
        ws.torque_N[b] += physics::far_field_torque<S>(ws.dipole_N[b], ws.dipole_N[a], Vector3<S>(-offset));
      }
    }
  }
  if (offsets) {
    // Each force acts at the coils' centre: about the centre of mass it has the lever arm's moment.
    for (int i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const Vector3<S> lever = ws.C_NB[k] * coil_offsets_m_[k].template cast<S>();
      ws.torque_N[k] += lever.cross(ws.force_N[k]);
    }
  }
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const FreeCraftParameters& p = craft_[k];
    const int o = L::start(i);
    xdot.template segment<3>(o + L::kPosition) = x.template segment<3>(o + L::kVelocity);
    xdot.template segment<3>(o + L::kVelocity) = ws.force_N[k] / S(p.mass_kg);
    // q̇ = ½ q ⊗ (0, ω), plus a pull toward |q| = 1.
    const Eigen::Matrix<S, 4, 1> q = x.template segment<4>(o + L::kQuaternion);
    const Vector3<S> w = x.template segment<3>(o + L::kBodyRate);
    const Vector3<S> wheel = x.template segment<3>(o + L::kWheelRate);
    Eigen::Matrix<S, 4, 1> qdot;
    qdot << -q(1) * w(0) - q(2) * w(1) - q(3) * w(2), q(0) * w(0) + q(2) * w(2) - q(3) * w(1),
        q(0) * w(1) - q(1) * w(2) + q(3) * w(0), q(0) * w(2) + q(1) * w(1) - q(2) * w(0);
    qdot *= S(0.5);
    qdot += S(quaternion_stabilization_per_s) * (S(1) - q.squaredNorm()) * q;
    xdot.template segment<4>(o + L::kQuaternion) = qdot;
    // Gyrostat: J ω̇ = T − T_m − ω × H, and each wheel's axial law I_w (ω̇_k + Ω̇_k) = T_m,k; a torque-source wheel
    // (I_w = 0) has no axial law and keeps its rate.
    const Vector3<S> H = body_momentum<S>(p, w, wheel);
    const Vector3<S> torque_B = ws.C_NB[k].transpose() * ws.torque_N[k];
    const Vector3<S> motor = u.template segment<3>(I::start(i) + I::kMotorTorque);
    const Vector3<S> rhs = torque_B - motor - w.cross(H);
    for (int a = 0; a < 3; ++a) {
      const S w_dot = rhs(a) / S(p.inertia_kg_m2[a]);
      xdot(o + L::kBodyRate + a) = w_dot;
      xdot(o + L::kWheelRate + a) =
          p.wheel_stores_momentum(a) ? S(motor(a) / S(p.wheel_axial_inertia_kg_m2[a]) - w_dot) : S(0);
    }
  }
}

template <class S>
void NCraftModel::state_derivative(const Eigen::Matrix<S, Eigen::Dynamic, 1>& x,
                                   const Eigen::Matrix<S, Eigen::Dynamic, 1>& u,
                                   Eigen::Matrix<S, Eigen::Dynamic, 1>& xdot) const {
  if (x.size() != state_size() || u.size() != input_size()) {
    throw std::invalid_argument(fmt::format("NCraftModel: {} states and {} inputs given, the model has {} and {}",
                                            x.size(), u.size(), state_size(), input_size()));
  }
  NCraftWorkspace<S> workspace(*this);
  xdot.resize(state_size());
  state_derivative<S>(x, u, xdot, workspace);
}

void NCraftModel::state_jacobian(Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<const Eigen::VectorXd> u,
                                 Eigen::Ref<Eigen::MatrixXd> jacobian, NCraftJacobianWorkspace& ws) const {
  const int n = state_size();
  for (int i = 0; i < n; ++i) ws.x(i) = AutoDiffDirectional(x(i), Eigen::Matrix<double, 1, 1>(0.0));
  for (int i = 0; i < input_size(); ++i) ws.u(i) = AutoDiffDirectional(u(i), Eigen::Matrix<double, 1, 1>(0.0));
  for (int k = 0; k < n; ++k) {
    ws.x(k).derivatives()(0) = 1.0;
    state_derivative<AutoDiffDirectional>(ws.x, ws.u, ws.xdot, ws.scalar);
    for (int i = 0; i < n; ++i) jacobian(i, k) = ws.xdot(i).derivatives()(0);
    ws.x(k).derivatives()(0) = 0.0;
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
    H += S(p.mass_kg) * c.r.cross(c.v) + c.C * body_momentum<S>(p, c.w, c.wheel);
  }
  return H;
}

template <class S>
S NCraftModel::energy(const Eigen::Matrix<S, Eigen::Dynamic, 1>& x,
                      const Eigen::Matrix<S, Eigen::Dynamic, 1>& u) const {
  // Where craft i's coils are: its centre of mass, moved by their offset (with_coil_offsets).
  auto coil_centre = [this](const CraftView<S>& c, int i) -> Vector3<S> {
    if (coil_offsets_m_.empty()) return c.r;
    return c.r + c.C * coil_offsets_m_[static_cast<std::size_t>(i)].template cast<S>();
  };
  if (coils_ && !std::is_same_v<S, double>) {
    throw std::logic_error("NCraftModel::energy: the near-field energy is computed in double only");
  }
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
      if constexpr (std::is_same_v<S, double>) {
        if (coils_) {
          // From the vector potential's flux, not from the field (physics::coil_triad_interaction_energy).
          const physics::CoilTriadPose<double> pose_i{
              c.C, coil_centre(c, i),
              Vector3<double>(u.template segment<3>(CraftInputLayout::start(i) + CraftInputLayout::kDipole)),
              coils_->radius_m};
          const physics::CoilTriadPose<double> pose_j{
              cj.C, coil_centre(cj, j),
              Vector3<double>(u.template segment<3>(CraftInputLayout::start(j) + CraftInputLayout::kDipole)),
              coils_->radius_m};
          E += physics::coil_triad_interaction_energy(pose_i, pose_j, *rule_);
          continue;
        }
      }
      E += physics::interaction_energy(dipole_inertial(u, c, i), dipole_inertial(u, cj, j),
                                       Vector3<S>(coil_centre(c, i) - coil_centre(cj, j)));
    }
  }
  return E;
}

#define EMFF_N_CRAFT_INSTANTIATE(S)                                                                                 \
  template struct NCraftWorkspace<S>;                                                                               \
  template void NCraftModel::state_derivative<S>(                                                                   \
      Eigen::Ref<const Eigen::Matrix<S, Eigen::Dynamic, 1>>, Eigen::Ref<const Eigen::Matrix<S, Eigen::Dynamic, 1>>, \
      Eigen::Ref<Eigen::Matrix<S, Eigen::Dynamic, 1>>, NCraftWorkspace<S>&) const;                                  \
  template Matrix3<S> dcm_from_quaternion<S>(const Eigen::Matrix<S, 4, 1>&);                                        \
  template void NCraftModel::state_derivative<S>(const Eigen::Matrix<S, Eigen::Dynamic, 1>&,                        \
                                                 const Eigen::Matrix<S, Eigen::Dynamic, 1>&,                        \
                                                 Eigen::Matrix<S, Eigen::Dynamic, 1>&) const;                       \
  template Vector3<S> NCraftModel::linear_momentum<S>(const Eigen::Matrix<S, Eigen::Dynamic, 1>&) const;            \
  template Vector3<S> NCraftModel::angular_momentum<S>(const Eigen::Matrix<S, Eigen::Dynamic, 1>&) const;           \
  template S NCraftModel::energy<S>(const Eigen::Matrix<S, Eigen::Dynamic, 1>&,                                     \
                                    const Eigen::Matrix<S, Eigen::Dynamic, 1>&) const;
EMFF_N_CRAFT_INSTANTIATE(double)
EMFF_N_CRAFT_INSTANTIATE(AutoDiffDirectional)

}  // namespace emff::model
