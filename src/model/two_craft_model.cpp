#include "emff/model/two_craft_model.hpp"

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "emff/physics/coil_triad.hpp"
#include "emff/physics/dipole.hpp"
#include "emff/physics/euler_kinematics.hpp"

namespace emff::model {

using physics::Matrix3;
using physics::Vector3;

namespace {

constexpr const char* kCoordinateNames[kNumCoordinates] = {"r",     "phi",   "psi",   "alpha1", "alpha2",  "alpha3",
                                                           "beta1", "beta2", "beta3", "delta3", "epsilon3"};
constexpr const char* kInputNames[kNumInputs] = {"mu_A1", "mu_A2", "mu_A3", "mu_B1", "mu_B2", "mu_B3",
                                                 "T_Am1", "T_Am2", "T_Am3", "T_Bm1", "T_Bm2", "T_Bm3"};

/// Inertias entering one craft's rotational rows (docs/derivation.md §3.2).
struct GyrostatInertia {
  Eigen::Vector3d rows_kg_m2;  ///< J' = diag(I1A + I1D, I2A + I2D, I3A [+ I3D when the wheel is lumped])
  double wheel_axial_kg_m2;    ///< I3D
  bool stores_momentum;
};

GyrostatInertia gyrostat_inertia(const CraftParameters& c, bool stores_momentum) {
  const auto& body = c.body_inertia_kg_m2;
  const auto& wheel = c.wheel_inertia_kg_m2;
  return {Eigen::Vector3d(body[0] + wheel[0], body[1] + wheel[1], body[2] + (stores_momentum ? 0.0 : wheel[2])),
          wheel[2], stores_momentum};
}

/// Absolute axial momentum of RW-3, h = I3D (ω3 + δ̇3) (Table 1: ^Gω3^D = δ̇3 + ^Gω3^A); zero when lumped.
template <class S>
S wheel_momentum(const GyrostatInertia& inertia, const Vector3<S>& body_rates, const S& wheel_rate) {
  return inertia.stores_momentum ? S(inertia.wheel_axial_kg_m2 * (body_rates(2) + wheel_rate)) : S(0);
}

template <class S>
Vector3<S> gyrostat_momentum_body(const GyrostatInertia& inertia, const Vector3<S>& w, const S& h) {
  return Vector3<S>(inertia.rows_kg_m2(0) * w(0), inertia.rows_kg_m2(1) * w(1), inertia.rows_kg_m2(2) * w(2) + h);
}

/// Rotational forcing of one craft (rows α1..α3 and the wheel row), docs/derivation.md §3.2:
/// f_α = T_em − T_m − J' Ė ȧ − ω × H, f_δ = T_m3 − I3D (Ė ȧ)_3.
template <class S>
void gyrostat_forcing(const GyrostatInertia& inertia, const Vector3<S>& angles, const Vector3<S>& angle_rates,
                      const S& wheel_rate, const Vector3<S>& torque_em_body, const Vector3<S>& motor_torque,
                      Vector3<S>& forcing_angles, S& forcing_wheel) {
  const Vector3<S> w = physics::body_rates_from_euler_rates(angles, angle_rates);
  const Vector3<S> w_dot_velocity = physics::body_rate_velocity_terms(angles, angle_rates);
  const S h = wheel_momentum(inertia, w, wheel_rate);
  const Vector3<S> H = gyrostat_momentum_body(inertia, w, h);
  // The body receives −T_m on every axis (Eqs. 28-30); RW-3 receives +T_m3 (Eq. 31).
  forcing_angles =
      torque_em_body - motor_torque - inertia.rows_kg_m2.template cast<S>().cwiseProduct(w_dot_velocity) - w.cross(H);
  forcing_wheel = inertia.stores_momentum ? S(motor_torque(2) - inertia.wheel_axial_kg_m2 * w_dot_velocity(2)) : S(0);
}

/// Where each craft's Euler angles and wheel angle sit in q.
struct CraftSlots {
  int first_angle;
  int wheel;
};
constexpr CraftSlots kCraftSlots[2] = {{kAlpha1, kDelta3}, {kBeta1, kEpsilon3}};

std::array<GyrostatInertia, 2> gyrostat_inertias(const TwoCraftParameters& p) {
  return {gyrostat_inertia(p.craft_a, p.wheel_stores_momentum), gyrostat_inertia(p.craft_b, p.wheel_stores_momentum)};
}

template <class S>
Vector3<S> segment3(const CoordinateVector<S>& v, int start) {
  return v.template segment<3>(start);
}

}  // namespace

const char* coordinate_name(int index) { return kCoordinateNames[index]; }
const char* input_name(int index) { return kInputNames[index]; }

TwoCraftModel::TwoCraftModel(const TwoCraftParameters& parameters) : parameters_(validated(parameters)) {}

TwoCraftModel TwoCraftModel::with_coil_offsets(const Eigen::Vector3d& offset_A_m,
                                               const Eigen::Vector3d& offset_B_m) const {
  if (!offset_A_m.allFinite() || !offset_B_m.allFinite()) {
    throw std::invalid_argument("coil offsets: every offset must be finite");
  }
  TwoCraftModel moved(*this);
  moved.coil_offset_A_m_ = offset_A_m;
  moved.coil_offset_B_m_ = offset_B_m;
  moved.has_coil_offsets_ = !offset_A_m.isZero(0.0) || !offset_B_m.isZero(0.0);
  return moved;
}

TwoCraftModel TwoCraftModel::with_near_field(const CoilGeometry& coils) const {
  if (!(coils.radius_m > 0.0 && coils.radius_m < parameters_.radius_m))
    throw std::invalid_argument("near-field coils: the radius must be in (0, r0 = " +
                                std::to_string(parameters_.radius_m) + ") m, not " + std::to_string(coils.radius_m));
  if (coils.quadrature_nodes < 2 || coils.quadrature_nodes > 512)
    throw std::invalid_argument("near-field coils: the quadrature order must be in [2, 512], not " +
                                std::to_string(coils.quadrature_nodes));
  TwoCraftModel near(*this);
  near.coils_ = coils;
  near.rule_ = std::make_shared<const physics::CircleQuadrature>(
      coils.rule == CoilQuadratureRule::kTrapezoid ? physics::circle_trapezoid(coils.quadrature_nodes)
                                                   : physics::circle_gauss_legendre(coils.quadrature_nodes));
  return near;
}

template <class S>
ElectromagneticLoads<S> TwoCraftModel::electromagnetic_loads(const CoordinateVector<S>& q,
                                                             const InputVector<S>& u) const {
  const Matrix3<S> dcm_GS = physics::dcm_spherical(q(kPhi), q(kPsi));
  const Matrix3<S> dcm_GA = physics::dcm_321(segment3(q, kAlpha1));
  const Matrix3<S> dcm_GB = physics::dcm_321(segment3(q, kBeta1));
  // r_A = r e_r and r_B = −r_A (Sec. II.B), so the offset from B to A is 2 r e_r (Eq. 24); coils off the centres of
  // mass (with_coil_offsets) move it by their lever arms, and each force's moment about its centre of mass is added.
  const Vector3<S> lever_A_G = has_coil_offsets_ ? Vector3<S>(dcm_GA * coil_offset_A_m_.cast<S>()) : Vector3<S>::Zero();
  const Vector3<S> lever_B_G = has_coil_offsets_ ? Vector3<S>(dcm_GB * coil_offset_B_m_.cast<S>()) : Vector3<S>::Zero();
  const Vector3<S> offset_AB_G = has_coil_offsets_ ? Vector3<S>(S(2) * q(kR) * dcm_GS.col(0) + lever_A_G - lever_B_G)
                                                   : Vector3<S>(S(2) * q(kR) * dcm_GS.col(0));
  if (coils_) {
    // The coils' exact loads: each craft's own wires in the other's field, computed separately (their forces cancel
    // and their torques balance to the quadrature's accuracy, tests/physics/coil_triad_test.cpp).
    const Vector3<S> centre_A_G = q(kR) * dcm_GS.col(0);
    const physics::CoilTriadPose<S> a{dcm_GA, Vector3<S>(centre_A_G + lever_A_G), u.template segment<3>(kMuA1),
                                      coils_->radius_m};
    const physics::CoilTriadPose<S> b{dcm_GB, Vector3<S>(-centre_A_G + lever_B_G), u.template segment<3>(kMuB1),
                                      coils_->radius_m};
    const physics::CoilLoads<S> on_a = physics::coil_triad_loads(a, b, *rule_);
    const physics::CoilLoads<S> on_b = physics::coil_triad_loads(b, a, *rule_);
    if (!has_coil_offsets_) {
      return {dcm_GS.transpose() * on_a.force_G_N, dcm_GA.transpose() * on_a.torque_G_Nm,
              dcm_GB.transpose() * on_b.torque_G_Nm};
    }
    return {dcm_GS.transpose() * on_a.force_G_N,
            dcm_GA.transpose() * Vector3<S>(on_a.torque_G_Nm + lever_A_G.cross(on_a.force_G_N)),
            dcm_GB.transpose() * Vector3<S>(on_b.torque_G_Nm + lever_B_G.cross(on_b.force_G_N))};
  }
  const Vector3<S> dipole_A_G = dcm_GA * u.template segment<3>(kMuA1);  // Eq. 20
  const Vector3<S> dipole_B_G = dcm_GB * u.template segment<3>(kMuB1);
  const Vector3<S> force_AB_G = physics::far_field_force(dipole_A_G, dipole_B_G, offset_AB_G);
  const Vector3<S> torque_AB_G = physics::far_field_torque(dipole_A_G, dipole_B_G, offset_AB_G);
  const Vector3<S> torque_BA_G = physics::far_field_torque(dipole_B_G, dipole_A_G, Vector3<S>(-offset_AB_G));
  if (!has_coil_offsets_) {
    return {dcm_GS.transpose() * force_AB_G, dcm_GA.transpose() * torque_AB_G, dcm_GB.transpose() * torque_BA_G};
  }
  return {dcm_GS.transpose() * force_AB_G, dcm_GA.transpose() * Vector3<S>(torque_AB_G + lever_A_G.cross(force_AB_G)),
          dcm_GB.transpose() * Vector3<S>(torque_BA_G - lever_B_G.cross(force_AB_G))};
}

template <class S>
MassMatrix<S> TwoCraftModel::mass_matrix(const CoordinateVector<S>& q) const {
  using std::cos;
  MassMatrix<S> M = MassMatrix<S>::Zero();
  const S cos_psi = cos(q(kPsi));
  M(kR, kR) = S(1);
  M(kPhi, kPhi) = q(kR) * q(kR) * cos_psi * cos_psi;
  M(kPsi, kPsi) = q(kR) * q(kR);
  const bool stores = parameters_.wheel_stores_momentum;
  const auto inertia = gyrostat_inertias(parameters_);
  for (int craft = 0; craft < 2; ++craft) {
    const Matrix3<S> E = physics::euler_rate_matrix(segment3(q, kCraftSlots[craft].first_angle));
    // Rotational rows: J' ω̇ with ω̇ = E ä + Ė ȧ, so the q̈ coefficient is J' E.
    M.template block<3, 3>(kCraftSlots[craft].first_angle, kCraftSlots[craft].first_angle) =
        inertia[craft].rows_kg_m2.template cast<S>().asDiagonal() * E;
    if (stores) {
      // Wheel row: I3D (ω̇3 + δ̈3) = T_m3 (Eq. 31).
      M.template block<1, 3>(kCraftSlots[craft].wheel, kCraftSlots[craft].first_angle) =
          inertia[craft].wheel_axial_kg_m2 * E.row(2);
      M(kCraftSlots[craft].wheel, kCraftSlots[craft].wheel) = S(inertia[craft].wheel_axial_kg_m2);
    } else {
      M(kCraftSlots[craft].wheel, kCraftSlots[craft].wheel) =
          S(1);  // lumped wheel: δ̈3 = 0, the angle is a passive bookkeeping state
    }
  }
  return M;
}

template <class S>
CoordinateVector<S> TwoCraftModel::forcing(const CoordinateVector<S>& q, const CoordinateVector<S>& qdot,
                                           const InputVector<S>& u) const {
  using std::cos;
  using std::sin;
  const ElectromagneticLoads<S> loads = electromagnetic_loads(q, u);
  const double mass = parameters_.craft_a.total_mass_kg();
  const S r = q(kR), r_dot = qdot(kR), phi_dot = qdot(kPhi), psi_dot = qdot(kPsi);
  const S c = cos(q(kPsi)), s = sin(q(kPsi));
  const Vector3<S>& F = loads.force_on_A_spherical_N;

  CoordinateVector<S> f;
  // Translation: Lagrange's equations of m|ṙ_A|²/2 with generalized forces F·∂r_A/∂q, divided by m
  // (docs/derivation.md §3.1; the spherical acceleration of Eq. 32).
  f(kR) = r * psi_dot * psi_dot + r * phi_dot * phi_dot * c * c + F(0) / mass;
  f(kPhi) = S(-2) * r * r_dot * c * c * phi_dot + S(2) * r * r * c * s * psi_dot * phi_dot + r * c * F(1) / mass;
  f(kPsi) = S(-2) * r * r_dot * psi_dot - r * r * phi_dot * phi_dot * s * c + r * F(2) / mass;

  const auto inertia = gyrostat_inertias(parameters_);
  Vector3<S> rows;
  S wheel_row;
  gyrostat_forcing(inertia[0], segment3(q, kAlpha1), segment3(qdot, kAlpha1), qdot(kDelta3), loads.torque_on_A_body_Nm,
                   Vector3<S>(u.template segment<3>(kTAm1)), rows, wheel_row);
  f.template segment<3>(kAlpha1) = rows;
  f(kDelta3) = wheel_row;
  gyrostat_forcing(inertia[1], segment3(q, kBeta1), segment3(qdot, kBeta1), qdot(kEpsilon3), loads.torque_on_B_body_Nm,
                   Vector3<S>(u.template segment<3>(kTBm1)), rows, wheel_row);
  f.template segment<3>(kBeta1) = rows;
  f(kEpsilon3) = wheel_row;
  return f;
}

template <class S>
CoordinateVector<S> TwoCraftModel::accelerations(const CoordinateVector<S>& q, const CoordinateVector<S>& qdot,
                                                 const InputVector<S>& u) const {
  using std::cos;
  const CoordinateVector<S> f = forcing(q, qdot, u);
  CoordinateVector<S> qddot;
  const S c = cos(q(kPsi));
  qddot(kR) = f(kR);
  qddot(kPhi) = f(kPhi) / (q(kR) * q(kR) * c * c);
  qddot(kPsi) = f(kPsi) / (q(kR) * q(kR));
  const bool stores = parameters_.wheel_stores_momentum;
  const auto inertia = gyrostat_inertias(parameters_);
  for (int craft = 0; craft < 2; ++craft) {
    // J' E ä = f_α  =>  E ä = J'⁻¹ f_α, and ä = E⁻¹ (J'⁻¹ f_α) is the inverse kinematics of Table 1.
    const Vector3<S> body_rate_part = f.template segment<3>(kCraftSlots[craft].first_angle)
                                          .cwiseQuotient(inertia[craft].rows_kg_m2.template cast<S>());
    qddot.template segment<3>(kCraftSlots[craft].first_angle) =
        physics::euler_rates_from_body_rates(segment3(q, kCraftSlots[craft].first_angle), body_rate_part);
    // I3D ((E ä)_3 + δ̈) = f_δ.
    qddot(kCraftSlots[craft].wheel) =
        stores ? S(f(kCraftSlots[craft].wheel) / inertia[craft].wheel_axial_kg_m2 - body_rate_part(2))
               : S(f(kCraftSlots[craft].wheel));
  }
  return qddot;
}

template <class S>
StateVector<S> TwoCraftModel::state_derivative(const StateVector<S>& x, const InputVector<S>& u) const {
  const CoordinateVector<S> q = x.template head<kNumCoordinates>();
  const CoordinateVector<S> qdot = x.template tail<kNumCoordinates>();
  StateVector<S> xdot;
  xdot.template head<kNumCoordinates>() = qdot;
  xdot.template tail<kNumCoordinates>() = accelerations(q, qdot, u);
  return xdot;
}

template <class S>
CoordinateVector<S> TwoCraftModel::residual(const CoordinateVector<S>& q, const CoordinateVector<S>& qdot,
                                            const CoordinateVector<S>& qddot, const InputVector<S>& u) const {
  return mass_matrix(q) * qddot - forcing(q, qdot, u);
}

template <class S>
Vector3<S> TwoCraftModel::total_angular_momentum(const StateVector<S>& x) const {
  const CoordinateVector<S> q = x.template head<kNumCoordinates>();
  const CoordinateVector<S> qdot = x.template tail<kNumCoordinates>();
  const Matrix3<S> dcm_GS = physics::dcm_spherical(q(kPhi), q(kPsi));
  // Velocity of A in spherical components: [ṙ, r φ̇ cos ψ, r ψ̇]; B moves with −r_A, −v_A.
  using std::cos;
  const Vector3<S> velocity_S(qdot(kR), q(kR) * qdot(kPhi) * cos(q(kPsi)), q(kR) * qdot(kPsi));
  const Vector3<S> orbital_S = Vector3<S>(q(kR), S(0), S(0)).cross(velocity_S);
  const double mass = parameters_.craft_a.total_mass_kg();
  Vector3<S> total = S(2.0 * mass) * (dcm_GS * orbital_S);

  // Spin: each gyrostat's H = J_total ω + I3D δ̇3 e3 (body), which equals J' ω + h e3; lumped: J_total ω.
  const auto inertia = gyrostat_inertias(parameters_);
  for (int craft = 0; craft < 2; ++craft) {
    const Vector3<S> angles = segment3(q, kCraftSlots[craft].first_angle);
    const Vector3<S> w = physics::body_rates_from_euler_rates(angles, segment3(qdot, kCraftSlots[craft].first_angle));
    const S h = wheel_momentum(inertia[craft], w, qdot(kCraftSlots[craft].wheel));
    total += physics::dcm_321(angles) * gyrostat_momentum_body(inertia[craft], w, h);
  }
  return total;
}

Eigen::Vector2d TwoCraftModel::wheel_momenta_Nms(const StateVector<double>& x) const {
  const auto inertia = gyrostat_inertias(parameters_);
  const CoordinateVector<double> q = x.head<kNumCoordinates>();
  const CoordinateVector<double> qdot = x.tail<kNumCoordinates>();
  Eigen::Vector2d h;
  for (int craft = 0; craft < 2; ++craft) {
    const int first = kCraftSlots[craft].first_angle;
    const Vector3<double> w = physics::body_rates_from_euler_rates(segment3(q, first), segment3(qdot, first));
    h(craft) = wheel_momentum(inertia[craft], w, qdot(kCraftSlots[craft].wheel));
  }
  return h;
}

Eigen::Vector3d TwoCraftModel::external_torque_Nm(const StateVector<double>& x, const InputVector<double>& u) const {
  const double axial = parameters_.wheel_stores_momentum ? 0.0 : 1.0;  // a momentum-storing RW-3 is internal
  const int first_torque[2] = {kTAm1, kTBm1};
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  for (int craft = 0; craft < 2; ++craft) {
    const Vector3<double> angles = x.segment<3>(kCraftSlots[craft].first_angle);
    const Vector3<double> motor(u(first_torque[craft]), u(first_torque[craft] + 1), axial * u(first_torque[craft] + 2));
    total -= physics::dcm_321(angles) * motor;  // the body receives −T_m (Eqs. 28-30)
  }
  return total;
}

template <class S>
S TwoCraftModel::total_energy(const StateVector<S>& x, const InputVector<S>& u) const {
  using std::cos;
  const CoordinateVector<S> q = x.template head<kNumCoordinates>();
  const CoordinateVector<S> qdot = x.template tail<kNumCoordinates>();
  const double mass = parameters_.craft_a.total_mass_kg();
  const S c = cos(q(kPsi));
  const S speed_squared =
      qdot(kR) * qdot(kR) + q(kR) * q(kR) * (c * c * qdot(kPhi) * qdot(kPhi) + qdot(kPsi) * qdot(kPsi));
  S energy = S(mass) * speed_squared;  // two craft, each m v²/2

  const bool stores = parameters_.wheel_stores_momentum;
  const auto inertia = gyrostat_inertias(parameters_);
  for (int craft = 0; craft < 2; ++craft) {
    const Vector3<S> w = physics::body_rates_from_euler_rates(segment3(q, kCraftSlots[craft].first_angle),
                                                              segment3(qdot, kCraftSlots[craft].first_angle));
    const S h = wheel_momentum(inertia[craft], w, qdot(kCraftSlots[craft].wheel));
    // Body (with transverse wheel inertia) ½ Σ J'_i ω_i², plus the wheel's axial ½ h²/I3D.
    energy += S(0.5) * (w.cwiseProduct(w).dot(inertia[craft].rows_kg_m2.template cast<S>()));
    if (stores) energy += S(0.5) * h * h / inertia[craft].wheel_axial_kg_m2;
  }
  const Matrix3<S> dcm_GS = physics::dcm_spherical(q(kPhi), q(kPsi));
  if (coils_) {
    if constexpr (std::is_same_v<S, double>) {
      const Vector3<S> centre_A_G = q(kR) * dcm_GS.col(0);
      const physics::CoilTriadPose<S> a{physics::dcm_321(segment3(q, kAlpha1)), centre_A_G,
                                        u.template segment<3>(kMuA1), coils_->radius_m};
      const physics::CoilTriadPose<S> b{physics::dcm_321(segment3(q, kBeta1)), Vector3<S>(-centre_A_G),
                                        u.template segment<3>(kMuB1), coils_->radius_m};
      return energy + physics::coil_triad_interaction_energy(a, b, *rule_);
    } else {
      throw std::logic_error("TwoCraftModel::total_energy: the near-field energy is computed in double only");
    }
  }
  const Vector3<S> offset_AB_G = S(2) * q(kR) * dcm_GS.col(0);
  const Vector3<S> dipole_A_G = physics::dcm_321(segment3(q, kAlpha1)) * u.template segment<3>(kMuA1);
  const Vector3<S> dipole_B_G = physics::dcm_321(segment3(q, kBeta1)) * u.template segment<3>(kMuB1);
  return energy + physics::interaction_energy(dipole_A_G, dipole_B_G, offset_AB_G);
}

#define EMFF_TWO_CRAFT_MODEL_INSTANTIATE(S)                                                                            \
  template ElectromagneticLoads<S> TwoCraftModel::electromagnetic_loads<S>(const CoordinateVector<S>&,                 \
                                                                           const InputVector<S>&) const;               \
  template MassMatrix<S> TwoCraftModel::mass_matrix<S>(const CoordinateVector<S>&) const;                              \
  template CoordinateVector<S> TwoCraftModel::forcing<S>(const CoordinateVector<S>&, const CoordinateVector<S>&,       \
                                                         const InputVector<S>&) const;                                 \
  template CoordinateVector<S> TwoCraftModel::accelerations<S>(const CoordinateVector<S>&, const CoordinateVector<S>&, \
                                                               const InputVector<S>&) const;                           \
  template StateVector<S> TwoCraftModel::state_derivative<S>(const StateVector<S>&, const InputVector<S>&) const;      \
  template CoordinateVector<S> TwoCraftModel::residual<S>(const CoordinateVector<S>&, const CoordinateVector<S>&,      \
                                                          const CoordinateVector<S>&, const InputVector<S>&) const;    \
  template Vector3<S> TwoCraftModel::total_angular_momentum<S>(const StateVector<S>&) const;                           \
  template S TwoCraftModel::total_energy<S>(const StateVector<S>&, const InputVector<S>&) const;

EMFF_TWO_CRAFT_MODEL_INSTANTIATE(double)
EMFF_TWO_CRAFT_MODEL_INSTANTIATE(AutoDiffState)
EMFF_TWO_CRAFT_MODEL_INSTANTIATE(AutoDiffStateInput)

}  // namespace emff::model
