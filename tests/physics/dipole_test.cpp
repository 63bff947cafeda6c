// Far-field dipole model (Eqs. 21-26) checked against independent facts: Newton's third law, angular
// momentum balance, the force as minus the gradient of the energy, and the textbook coaxial/broadside forms.
#include "emff/physics/dipole.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>
#include <unsupported/Eigen/AutoDiff>

namespace emff::physics {
namespace {

using Vec = Vector3<double>;

/// Rounding of sums of ~6 products of order 1e8 A²·m² terms (relative).
constexpr double kRoundingRelative = 1e-13;

struct DipolePair {
  Vec dipole_A, dipole_B, offset_AB;
};

std::vector<DipolePair> random_pairs(int count) {
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<DipolePair> pairs;
  for (int i = 0; i < count; ++i) {
    DipolePair p;
    p.dipole_A = 2e4 * Vec(unit(rng), unit(rng), unit(rng));
    p.dipole_B = 2e4 * Vec(unit(rng), unit(rng), unit(rng));
    p.offset_AB = 15.0 * Vec(unit(rng), unit(rng), unit(rng));
    pairs.push_back(p);
  }
  return pairs;
}

TEST(DipoleForce, NewtonsThirdLaw) {
  for (const auto& p : random_pairs(50)) {
    const Vec F_AB = far_field_force(p.dipole_A, p.dipole_B, p.offset_AB);
    const Vec F_BA = far_field_force(p.dipole_B, p.dipole_A, Vec(-p.offset_AB));
    EXPECT_LE((F_AB + F_BA).norm(), kRoundingRelative * F_AB.norm() * 10);
  }
}

TEST(DipoleTorque, TotalAngularMomentumBalance) {
  // The pair exerts no net torque on itself: T_AB + T_BA + r_AB × F_AB = 0 (about B's position).
  for (const auto& p : random_pairs(50)) {
    const Vec F_AB = far_field_force(p.dipole_A, p.dipole_B, p.offset_AB);
    const Vec T_AB = far_field_torque(p.dipole_A, p.dipole_B, p.offset_AB);
    const Vec T_BA = far_field_torque(p.dipole_B, p.dipole_A, Vec(-p.offset_AB));
    const double scale = T_AB.norm() + T_BA.norm() + p.offset_AB.norm() * F_AB.norm();
    EXPECT_LE((T_AB + T_BA + p.offset_AB.cross(F_AB)).norm(), 10 * kRoundingRelative * scale);
  }
}

TEST(DipoleForce, IsMinusGradientOfInteractionEnergy) {
  // Differentiate U = −μA·B_B(r_A) (Eq. 23 only) with AutoDiff: an independent route to Eq. 25.
  using AD = Eigen::AutoDiffScalar<Eigen::Vector3d>;
  for (const auto& p : random_pairs(30)) {
    Vector3<AD> offset;
    for (int i = 0; i < 3; ++i) offset(i) = AD(p.offset_AB(i), 3, i);
    const AD energy = interaction_energy<AD>(p.dipole_A.cast<AD>(), p.dipole_B.cast<AD>(), offset);
    const Vec F = far_field_force(p.dipole_A, p.dipole_B, p.offset_AB);
    EXPECT_LE((F + energy.derivatives()).norm(), 1e-12 * F.norm());
  }
}

TEST(DipoleTorque, IsMinusAngularGradientOfInteractionEnergy) {
  // Rotating μA by a small angle θ about axis n changes U by −(T·n) θ.
  for (const auto& p : random_pairs(30)) {
    const Vec T = far_field_torque(p.dipole_A, p.dipole_B, p.offset_AB);
    for (int axis = 0; axis < 3; ++axis) {
      using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
      const AD theta(0.0, 1, 0);
      Vector3<AD> rotated;
      const Matrix3<AD> R = axis == 0 ? R1(theta) : axis == 1 ? R2(theta) : R3(theta);
      rotated = R * p.dipole_A.cast<AD>();
      const AD energy = interaction_energy<AD>(rotated, p.dipole_B.cast<AD>(), p.offset_AB.cast<AD>());
      EXPECT_NEAR(-energy.derivatives()(0), T(axis), 1e-12 * T.norm());
    }
  }
}

TEST(DipoleForce, CoaxialClosedForm) {
  // Coaxial aligned dipoles attract with F = 3 μ0 μA μB / (2π d⁴) (e.g. Jackson; paper Eq. 47 with d = 2 r).
  const double muA = 1.7e4, muB = 1.1e4, d = 15.0;
  const Vec F = far_field_force(Vec(muA, 0, 0), Vec(muB, 0, 0), Vec(d, 0, 0));
  const double expected = 3.0 * kVacuumPermeability_T_m_per_A * muA * muB / (2.0 * std::numbers::pi * std::pow(d, 4));
  EXPECT_NEAR(F(0), -expected, kRoundingRelative * expected);
  EXPECT_EQ(F(1), 0.0);
  EXPECT_EQ(F(2), 0.0);
}

TEST(DipoleForce, BroadsideClosedForm) {
  // Side-by-side parallel dipoles (both ⟂ to the separation) repel with F = 3 μ0 μA μB / (4π d⁴).
  const double muA = 1.7e4, muB = 1.1e4, d = 15.0;
  const Vec F = far_field_force(Vec(0, 0, muA), Vec(0, 0, muB), Vec(d, 0, 0));
  const double expected = 3.0 * kVacuumPermeability_T_m_per_A * muA * muB / (4.0 * std::numbers::pi * std::pow(d, 4));
  EXPECT_NEAR(F(0), expected, kRoundingRelative * expected);
  EXPECT_NEAR(F.tail<2>().norm(), 0.0, kRoundingRelative * expected);
}

TEST(DipoleField, OnAxisAndEquatorialClosedForms) {
  // On the axis B = μ0 μ /(2π d³); on the equator B = −μ0 μ /(4π d³).
  const double mu = 1e4, d = 3.0;
  const double on_axis = kVacuumPermeability_T_m_per_A * mu / (2.0 * std::numbers::pi * d * d * d);
  EXPECT_NEAR(dipole_field(Vec(mu, 0, 0), Vec(d, 0, 0))(0), on_axis, kRoundingRelative * on_axis);
  EXPECT_NEAR(dipole_field(Vec(mu, 0, 0), Vec(0, d, 0))(0), -on_axis / 2.0, kRoundingRelative * on_axis);
}

}  // namespace
}  // namespace emff::physics
