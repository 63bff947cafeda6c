// Rotation matrices (Eq. 5) and the 3-2-1 kinematics of Table 1, checked against independent facts:
// orthogonality, the definition of angular velocity (Ṙ = R [ω]×), and the forward/inverse maps.
#include "emff/physics/rotations.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>
#include <unsupported/Eigen/AutoDiff>

#include "emff/physics/euler_kinematics.hpp"

namespace emff::physics {
namespace {

/// Double rounding in a product of three 3×3 rotations.
constexpr double kRounding = 1e-14;

TEST(Rotations, ElementaryRotationsAreProperOrthogonal) {
  for (double theta : {-2.0, -0.3, 0.0, 0.7, 3.0}) {
    for (const Matrix3<double>& R : {R1(theta), R2(theta), R3(theta)}) {
      EXPECT_LE((R * R.transpose() - Matrix3<double>::Identity()).norm(), kRounding);
      EXPECT_NEAR(R.determinant(), 1.0, kRounding);
    }
  }
}

TEST(Rotations, RightHandedAboutTheirAxes) {
  // A positive rotation about 3 takes e1 to e2 (and cyclically).
  const double quarter = std::numbers::pi / 2;
  EXPECT_LE((R3(quarter) * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), kRounding);
  EXPECT_LE((R1(quarter) * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), kRounding);
  EXPECT_LE((R2(quarter) * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), kRounding);
}

TEST(Rotations, SphericalFrameColumnsMatchEq15) {
  const double phi = 0.8, psi = -0.3;
  const Matrix3<double> C = dcm_spherical(phi, psi);
  const Eigen::Vector3d e_r(std::cos(psi) * std::cos(phi), std::cos(psi) * std::sin(phi), std::sin(psi));
  EXPECT_LE((C.col(0) - e_r).norm(), kRounding);
  EXPECT_LE((C.col(1) - Eigen::Vector3d(-std::sin(phi), std::cos(phi), 0)).norm(), kRounding);
}

TEST(EulerKinematics, BodyRatesSatisfyTheDefinitionOfAngularVelocity) {
  // With R(t) = dcm_321(a(t)), the body rate is the vee of Rᵀ Ṙ; Ṙ by AutoDiff along ȧ, not via Table 1.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-1.2, 1.2), rate(-0.1, 0.1);
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d a(angle(rng), angle(rng), angle(rng)), a_dot(rate(rng), rate(rng), rate(rng));
    Vector3<AD> a_ad;
    for (int i = 0; i < 3; ++i) a_ad(i) = AD(a(i), Eigen::Matrix<double, 1, 1>(a_dot(i)));
    const Matrix3<AD> R_ad = dcm_321(a_ad);
    Matrix3<double> R, R_dot;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        R(i, j) = R_ad(i, j).value();
        R_dot(i, j) = R_ad(i, j).derivatives()(0);
      }
    const Matrix3<double> skew = R.transpose() * R_dot;
    const Eigen::Vector3d w_definition(skew(2, 1), skew(0, 2), skew(1, 0));
    EXPECT_LE((body_rates_from_euler_rates(a, a_dot) - w_definition).norm(), 1e-14);
    EXPECT_LE((euler_rate_matrix(a) * a_dot - w_definition).norm(), 1e-14);
  }
}

TEST(EulerKinematics, InverseMapUndoesForwardMap) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-1.4, 1.4), rate(-0.1, 0.1);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d a(angle(rng), angle(rng), angle(rng)), w(rate(rng), rate(rng), rate(rng));
    const Eigen::Vector3d a_dot = euler_rates_from_body_rates(a, w);
    // The inverse is conditioned like 1/cos a2 (gimbal lock at ±π/2).
    EXPECT_LE((body_rates_from_euler_rates(a, a_dot) - w).norm(), 1e-15 / std::cos(a(1)));
  }
}

TEST(EulerKinematics, VelocityTermsAreTheTimeDerivativeAtZeroAngularAcceleration) {
  // d/dt [E(a(t)) ȧ] with ä = 0 equals Ė ȧ: differentiate Table 1 along a(t) = a + ȧ t with AutoDiff.
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> angle(-1.2, 1.2), rate(-0.2, 0.2);
  using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d a(angle(rng), angle(rng), angle(rng)), a_dot(rate(rng), rate(rng), rate(rng));
    Vector3<AD> a_ad;
    for (int i = 0; i < 3; ++i) a_ad(i) = AD(a(i), Eigen::Matrix<double, 1, 1>(a_dot(i)));
    const Vector3<AD> w = body_rates_from_euler_rates<AD>(a_ad, a_dot.cast<AD>());
    const Eigen::Vector3d expected(w(0).derivatives()(0), w(1).derivatives()(0), w(2).derivatives()(0));
    EXPECT_LE((body_rate_velocity_terms(a, a_dot) - expected).norm(), 1e-15);
  }
}

}  // namespace
}  // namespace emff::physics
