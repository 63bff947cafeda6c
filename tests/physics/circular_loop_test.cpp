// The closed-form field of a circular loop (physics/circular_loop.hpp) against what does not share its formula: the
// on-axis field, the Biot–Savart integral summed directly over the wire, the point dipole's field far away (at the
// order the expansion predicts), and Maxwell's equations in free space (∇·B = 0, ∇×B = 0) by central differences.
#include "emff/physics/circular_loop.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "emff/physics/dipole.hpp"

namespace {

using emff::physics::circular_loop_field;
constexpr double kMu0 = 4.0e-7 * std::numbers::pi;
constexpr double kRadius = 1.0, kCurrent = 1.0e4;  // a coil of about the paper's size and ampere-turns

// Biot–Savart, dB = μ0 I / (4π) dl × (p − l) / |p − l|³, summed over n equally spaced points of the wire: the
// integrand is smooth and periodic, so the sum converges exponentially away from the wire.
Eigen::Vector3d biot_savart(const Eigen::Vector3d& p, int n = 20000) {
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  const double dphi = 2.0 * std::numbers::pi / n;
  for (int i = 0; i < n; ++i) {
    const double phi = i * dphi;
    const Eigen::Vector3d l(kRadius * std::cos(phi), kRadius * std::sin(phi), 0.0);
    const Eigen::Vector3d dl(-kRadius * std::sin(phi) * dphi, kRadius * std::cos(phi) * dphi, 0.0);
    const Eigen::Vector3d d = p - l;
    b += dl.cross(d) / std::pow(d.norm(), 3);
  }
  return kMu0 * kCurrent / (4.0 * std::numbers::pi) * b;
}

TEST(CircularLoop, OnTheAxisItIsTheTextbookField) {
  for (double z : {0.0, 0.3, -0.7, 2.0, 15.0}) {
    const Eigen::Vector3d b = circular_loop_field(kRadius, kCurrent, {0.0, 0.0, z});
    const double expected = kMu0 * kCurrent * kRadius * kRadius / (2.0 * std::pow(kRadius * kRadius + z * z, 1.5));
    EXPECT_NEAR(b.z(), expected, 1e-14 * std::abs(expected)) << z;
    EXPECT_EQ(b.head<2>().norm(), 0.0);
  }
}

TEST(CircularLoop, AgreesWithTheBiotSavartIntegralSummedOverTheWire) {
  // Off the axis, near the plane and far out; and either side of the switch to the expansion about the axis
  // (1e-4 a), where the radial field must be right to its own size, not only to the axial field's.
  const std::vector<Eigen::Vector3d> points = {{0.3, 0.2, 0.1},    {1.4, -0.5, 0.25}, {0.0, 0.9, -0.6},
                                               {-2.0, 1.0, 3.0},   {0.7, 0.7, 0.05},  {5.0, 0.0, 0.0},
                                               {0.5e-4, 0.0, 0.4}, {2e-4, 0.0, 0.4},  {0.0, 0.9e-4, -1.3}};
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d expected = biot_savart(p);
    const Eigen::Vector3d b = circular_loop_field(kRadius, kCurrent, p);
    EXPECT_LT((b - expected).norm(), 1e-11 * expected.norm()) << p.transpose();
    EXPECT_LT((b.head<2>() - expected.head<2>()).norm(), 1e-7 * expected.head<2>().norm() + 1e-300) << p.transpose();
  }
}

TEST(CircularLoop, FarAwayItIsThePointDipoleWithAnErrorFallingAsTheSquareOfRadiusOverDistance) {
  const Eigen::Vector3d dipole_Am2(0.0, 0.0, kCurrent * std::numbers::pi * kRadius * kRadius);
  const Eigen::Vector3d direction = Eigen::Vector3d(0.6, -0.3, 0.74).normalized();
  std::vector<double> errors;
  for (double d : {10.0, 20.0, 40.0}) {
    const Eigen::Vector3d dipole = emff::physics::dipole_field<double>(dipole_Am2, d * direction);
    errors.push_back((circular_loop_field(kRadius, kCurrent, d * direction) - dipole).norm() / dipole.norm());
  }
  EXPECT_LT(errors[0], 0.05);
  for (std::size_t i = 0; i + 1 < errors.size(); ++i) {
    const double order = std::log2(errors[i] / errors[i + 1]);
    EXPECT_NEAR(order, 2.0, 0.05) << "from " << 10 << "·2^" << i << " radii";
  }
}

TEST(CircularLoop, IsDivergenceFreeAndCurlFreeAwayFromTheWire) {
  const double h = 1e-4;
  for (const Eigen::Vector3d& p : std::vector<Eigen::Vector3d>{{0.3, 0.2, 0.1}, {1.5, -0.4, 0.3}, {-0.2, 0.1, 2.0}}) {
    Eigen::Matrix3d gradient;  // gradient(i, j) = ∂B_i / ∂x_j
    for (int j = 0; j < 3; ++j) {
      const Eigen::Vector3d step = h * Eigen::Vector3d::Unit(j);
      gradient.col(j) =
          (circular_loop_field(kRadius, kCurrent, p + step) - circular_loop_field(kRadius, kCurrent, p - step)) /
          (2.0 * h);
    }
    const double scale = circular_loop_field(kRadius, kCurrent, p).norm() / kRadius;
    EXPECT_LT(std::abs(gradient.trace()), 1e-6 * scale) << p.transpose();
    EXPECT_LT((gradient - gradient.transpose()).norm(), 1e-6 * scale) << p.transpose();
  }
}

TEST(CircularLoop, OnTheWireTheFieldIsRefused) {
  EXPECT_THROW(circular_loop_field(kRadius, kCurrent, {kRadius, 0.0, 0.0}), std::domain_error);
}

TEST(CircularLoop, VeryFarAwayItIsStillThePointDipoleToItsOwnOrder) {
  // The closed form's radial bracket cancels to O(k⁴) far from the loop; the series that replaces it there must keep
  // the field within (a/d)² of the dipole's out to 1e5 radii, in every direction (not only on the axis).
  const Eigen::Vector3d dipole(0.0, 0.0, kCurrent * std::numbers::pi * kRadius * kRadius);
  for (double d : {60.0, 1e3, 1e4, 1e5}) {
    for (const Eigen::Vector3d& direction :
         {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1, 0, 1).normalized(),
          Eigen::Vector3d(0.3, -0.8, 0.52).normalized(), Eigen::Vector3d(0.999, 0.0, 0.0447).normalized()}) {
      const Eigen::Vector3d p = d * direction;
      const Eigen::Vector3d exact = circular_loop_field(kRadius, kCurrent, p);
      const Eigen::Vector3d far = emff::physics::dipole_field<double>(dipole, p);
      EXPECT_LT((exact - far).norm(), 3.0 * std::pow(kRadius / d, 2) * far.norm()) << d << " " << direction.transpose();
    }
  }
}

}  // namespace
