#include "emff/model/two_craft_mapping.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

#include "emff/physics/euler_kinematics.hpp"
#include "emff/physics/rotations.hpp"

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
  const double r = x(kR), phi = x(kPhi), psi = x(kPsi);
  const double r_dot = x(kNumCoordinates + kR), phi_dot = x(kNumCoordinates + kPhi), psi_dot = x(kNumCoordinates + kPsi);
  const Eigen::Matrix3d C_GS = physics::dcm_spherical(phi, psi);
  const Eigen::Vector3d r_A = r * C_GS.col(0);
  const Eigen::Vector3d v_A = C_GS * Eigen::Vector3d(r_dot, r * phi_dot * std::cos(psi), r * psi_dot);
  Eigen::VectorXd out = Eigen::VectorXd::Zero(2 * kCraftStates);
  const int first_angle[2] = {kAlpha1, kBeta1};
  const int wheel[2] = {kDelta3, kEpsilon3};
  for (int craft = 0; craft < 2; ++craft) {
    const int o = kCraftStates * craft;
    const double sign = craft == 0 ? 1.0 : -1.0;  // B at −r_A, moving with −v_A
    out.segment<3>(o) = sign * r_A;
    out.segment<3>(o + 3) = sign * v_A;
    const Eigen::Vector3d angles = x.segment<3>(first_angle[craft]);
    const Eigen::Vector3d rates = x.segment<3>(kNumCoordinates + first_angle[craft]);
    const Eigen::Quaterniond q(Eigen::Matrix3d(physics::dcm_321(angles)));
    out.segment<4>(o + 6) = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
    out.segment<3>(o + 10) = physics::body_rates_from_euler_rates(angles, rates);
    out(o + 15) = x(kNumCoordinates + wheel[craft]);
  }
  return out;
}

Eigen::VectorXd to_n_craft_input(const InputVector<double>& u) {
  Eigen::VectorXd out(2 * kCraftInputs);
  out << u.segment<3>(kMuA1), u.segment<3>(kTAm1), u.segment<3>(kMuB1), u.segment<3>(kTBm1);
  return out;
}

}  // namespace emff::model
