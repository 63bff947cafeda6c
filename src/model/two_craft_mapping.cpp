#include "emff/model/two_craft_mapping.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "emff/model/steady_spin.hpp"

namespace emff::model {

std::vector<FreeCraftParameters> n_craft_parameters(const TwoCraftParameters& p) {
  validated(p);
  if (!p.wheel_stores_momentum) {
    throw std::invalid_argument("the N-craft map reproduces the gyrostat model (wheel_stores_momentum = true)");
  }
  std::vector<FreeCraftParameters> out;
  for (const CraftParameters* c : {&p.craft_a, &p.craft_b}) {
    FreeCraftParameters f;
    f.mass_kg = c->total_mass_kg();
    f.inertia_kg_m2 = {c->body_inertia_kg_m2[0] + c->wheel_inertia_kg_m2[0],
                       c->body_inertia_kg_m2[1] + c->wheel_inertia_kg_m2[1], c->body_inertia_kg_m2[2]};
    f.wheel_axial_inertia_kg_m2 = {0.0, 0.0, c->wheel_inertia_kg_m2[2]};
    out.push_back(f);
  }
  return out;
}

Eigen::VectorXd to_n_craft_state(const StateVector<double>& x) {
  const auto craft = paper_craft_kinematics<double>(x);
  Eigen::VectorXd out = Eigen::VectorXd::Zero(2 * kCraftStates);
  for (int i = 0; i < 2; ++i) {
    const CraftKinematics<double>& k = craft[static_cast<std::size_t>(i)];
    using L = CraftStateLayout;
    const int o = L::start(i);
    out.segment<3>(o + L::kPosition) = k.position_N_m;
    out.segment<3>(o + L::kVelocity) = k.velocity_N_m_s;
    const Eigen::Quaterniond q(k.C_NB);
    out.segment<4>(o + L::kQuaternion) = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
    out.segment<3>(o + L::kBodyRate) = k.body_rate_B_rad_s;
    out.segment<3>(o + L::kWheelRate) = k.wheel_rate_rad_s;
  }
  return out;
}

Eigen::VectorXd to_n_craft_input(const InputVector<double>& u) {
  Eigen::VectorXd out(2 * kCraftInputs);
  out << u.segment<3>(kMuA1), u.segment<3>(kTAm1), u.segment<3>(kMuB1), u.segment<3>(kTBm1);
  return out;
}

namespace {

/// angle + 2πk nearest `reference`.
double nearest_branch(double angle, double reference) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  return angle + kTwoPi * std::round((reference - angle) / kTwoPi);
}

/// 3-2-1 angles of C = R3(a3) R2(a2) R1(a1): C(2,0) = −sin a2, C(2,1) = sin a1 cos a2, C(2,2) = cos a1 cos a2,
/// C(1,0) = sin a3 cos a2, C(0,0) = cos a3 cos a2 (valid away from gimbal lock, |a2| < π/2).
Eigen::Vector3d euler_321_from_dcm(const Eigen::Matrix3d& C) {
  return {std::atan2(C(2, 1), C(2, 2)), std::atan2(-C(2, 0), std::hypot(C(2, 1), C(2, 2))),
          std::atan2(C(1, 0), C(0, 0))};
}

}  // namespace

StateVector<double> to_paper_state(const Eigen::VectorXd& n_craft_state, const StateVector<double>& reference) {
  if (n_craft_state.size() != 2 * kCraftStates) {
    throw std::invalid_argument("to_paper_state needs a two-craft N-craft state (32 entries)");
  }
  StateVector<double> x = reference;
  const CraftKinematics<double> a = craft_kinematics<double>(n_craft_state, 0);
  const double r = a.position_N_m.norm();
  const double in_plane = std::hypot(a.position_N_m.x(), a.position_N_m.y());
  // The spherical rates divide by r cos ψ, the Euler rates by cos α2 (Table 1): refuse their singularities rather
  // than return infinities.
  constexpr double kSingular = 1e-9;
  if (!(in_plane > kSingular * std::max(r, 1.0))) {
    throw std::domain_error(
        "to_paper_state: spacecraft A is on the spin axis (ψ = ±π/2 or r = 0), where the paper's "
        "spherical coordinates are singular");
  }
  const double psi = std::atan2(a.position_N_m.z(), in_plane);
  const double phi = nearest_branch(std::atan2(a.position_N_m.y(), a.position_N_m.x()), reference(kPhi));
  // [ṙ, r φ̇ cos ψ, r ψ̇] are v's components on [e_r e_φ e_ψ] (Eq. 8).
  const Eigen::Vector3d v_S = physics::dcm_spherical<double>(phi, psi).transpose() * a.velocity_N_m_s;
  x(kR) = r;
  x(kPhi) = phi;
  x(kPsi) = psi;
  x(kNumCoordinates + kR) = v_S(0);
  x(kNumCoordinates + kPhi) = v_S(1) / (r * std::cos(psi));
  x(kNumCoordinates + kPsi) = v_S(2) / r;
  const int first_angle[2] = {kAlpha1, kBeta1};
  const int wheel[2] = {kDelta3, kEpsilon3};
  for (int craft = 0; craft < 2; ++craft) {
    const CraftKinematics<double> k = craft_kinematics<double>(n_craft_state, craft);
    Eigen::Vector3d angles = euler_321_from_dcm(k.C_NB);
    if (!(std::abs(std::cos(angles(1))) > kSingular)) {
      throw std::domain_error(
          "to_paper_state: a spacecraft is at gimbal lock (pitch ±π/2), where the paper's 3-2-1 "
          "angles are singular");
    }
    for (int axis : {0, 2}) angles(axis) = nearest_branch(angles(axis), reference(first_angle[craft] + axis));
    x.segment<3>(first_angle[craft]) = angles;
    x.segment<3>(kNumCoordinates + first_angle[craft]) =
        physics::euler_rates_from_body_rates<double>(angles, k.body_rate_B_rad_s);
    x(kNumCoordinates + wheel[craft]) = k.wheel_rate_rad_s(2);
  }
  return x;
}

RotatingFrameChart paper_steady_spin_chart(const TwoCraftParameters& parameters) {
  return RotatingFrameChart(NCraftModel(n_craft_parameters(parameters)),
                            to_n_craft_state(steady_spin(parameters).state(0.0)), parameters.spin_rate_rad_s);
}

double dependent_b_offset_m(const Eigen::VectorXd& n_craft_state) {
  return (n_craft_state.segment<3>(CraftStateLayout::start(0) + CraftStateLayout::kPosition) +
          n_craft_state.segment<3>(CraftStateLayout::start(1) + CraftStateLayout::kPosition))
      .norm();
}

}  // namespace emff::model
