// The near-field loads between coil triads (physics/coil_triad.hpp) against what does not share their formula: the
// closed form for two coaxial loops, the gradient of the interaction energy computed from the vector potential (not
// the field), Newton's third law and the balance of angular momentum between two loads computed separately, the point
// dipole law far away (at the order the expansion predicts), and the exact AutoDiff derivatives against differences.
#include "emff/physics/coil_triad.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <unsupported/Eigen/AutoDiff>

#include "emff/physics/dipole.hpp"

namespace {

using namespace emff::physics;

CoilTriadPose<double> pose(const Eigen::Vector3d& angles, const Eigen::Vector3d& centre, const Eigen::Vector3d& dipole,
                           double radius) {
  return {dcm_321(angles), centre, dipole, radius};
}

// Random unit-scale triads: the paper's coil (R = 0.75 m), dipoles of the trim's order, orientations anywhere.
struct RandomTriads {
  std::mt19937 engine{20261217};
  std::uniform_real_distribution<double> unit{-1.0, 1.0};
  // Drawn in sequence: the order in which a constructor's arguments are evaluated is unspecified (GCC and clang
  // differ), and the draws must be the same on every compiler.
  Eigen::Vector3d vector(double scale) {
    const double x = unit(engine), y = unit(engine), z = unit(engine);
    return scale * Eigen::Vector3d(x, y, z);
  }
  CoilTriadPose<double> triad(const Eigen::Vector3d& centre) { return pose(vector(3.0), centre, vector(2e4), 0.75); }
};

TEST(GaussLegendre, IntegratesPolynomialsOfDegreeBelowTwiceTheOrderExactly) {
  for (int n : {1, 2, 5, 16, 40}) {
    const CircleQuadrature rule = circle_gauss_legendre(n);
    for (int degree = 0; degree < 2 * n && degree < 30; ++degree) {
      double sum = 0.0;
      for (int i = 0; i < n; ++i)
        sum += rule.weights[i] * std::pow(rule.angles_rad[i] / std::numbers::pi - 1.0, degree);
      // ∫₀^{2π} (θ/π − 1)^d dθ = π ∫₋₁¹ x^d dx = 2π/(d+1) for even d, 0 for odd d.
      const double exact = degree % 2 == 0 ? 2.0 * std::numbers::pi / (degree + 1) : 0.0;
      EXPECT_NEAR(sum, exact, 1e-13) << n << " " << degree;
    }
  }
  EXPECT_THROW(circle_gauss_legendre(0), std::invalid_argument);
}

TEST(CoilTriad, CoaxialLoopsMatchTheClosedForm) {
  // Two single coaxial loops (only coil 3 of each carries current), radii a and b, a distance z apart. With the
  // currents in the same sense they attract: F_z = −μ0 I1 I2 z k / (4√(ab)) [(2 − k²)/(1 − k²) E − 2K],
  // k² = 4ab / ((a + b)² + z²), the derivative of Maxwell's mutual inductance (checked by mpmath to 30 digits).
  const double a = 0.75, b = 0.5, current_1 = 6.0e4, current_2 = -2.5e4;
  const CircleQuadrature rule = circle_gauss_legendre(128);
  for (double z : {0.2, 0.75, 2.0, 15.0}) {
    const CoilTriadPose<double> source = pose({0, 0, 0}, {0, 0, 0}, {0, 0, current_1 * std::numbers::pi * a * a}, a);
    const CoilTriadPose<double> target = pose({0, 0, 0}, {0, 0, z}, {0, 0, current_2 * std::numbers::pi * b * b}, b);
    const CoilLoads<double> loads = coil_triad_loads(target, source, rule);
    const double k2 = 4 * a * b / ((a + b) * (a + b) + z * z), k = std::sqrt(k2);
    const double expected = -kVacuumPermeability_T_m_per_A * current_1 * current_2 * z * k / (4 * std::sqrt(a * b)) *
                            ((2 - k2) / (1 - k2) * std::comp_ellint_2(k) - 2 * std::comp_ellint_1(k));
    // The closed form's bracket cancels to O(k⁴) far apart and loses about 16 ε / k⁴ of its digits (5e-12 at z = 15).
    const double reference_error = 1e-12 + 16.0 * 2.2e-16 / (k2 * k2);
    EXPECT_NEAR(loads.force_G_N.z(), expected, reference_error * std::abs(expected)) << z;
    EXPECT_LT(loads.force_G_N.head<2>().norm(), 1e-12 * std::abs(expected)) << z;
    EXPECT_LT(loads.torque_G_Nm.norm(), 1e-12 * std::abs(expected) * b) << z;
  }
}

TEST(CoilTriad, ForceAndTorqueAreTheGradientsOfTheInteractionEnergy) {
  // W = −Σ (NI)_i (NI)_j M_ij from the vector potential's flux; at constant currents F = −∇_c W, and the torque about
  // the target's centre is −dW/dθ for a rotation by θ about each global axis. Central differences, h = 1e-5 of the
  // distance, whose O(h²) error is about 1e-10 of the loads: the quadrature (96 nodes) is exact to far less.
  RandomTriads random;
  const CircleQuadrature rule = circle_gauss_legendre(96);
  for (int trial = 0; trial < 4; ++trial) {
    const CoilTriadPose<double> source = random.triad(Eigen::Vector3d::Zero());
    const Eigen::Vector3d centre = (2.0 + trial) * Eigen::Vector3d(0.8, -0.5, 0.33).normalized();  // 2.7R to 6.7R
    const CoilTriadPose<double> target = random.triad(centre);
    const CoilLoads<double> loads = coil_triad_loads(target, source, rule);
    const double h = 1e-5 * centre.norm();
    for (int axis = 0; axis < 3; ++axis) {
      CoilTriadPose<double> plus = target, minus = target;
      plus.centre_G_m(axis) += h;
      minus.centre_G_m(axis) -= h;
      const double gradient =
          (coil_triad_interaction_energy(plus, source, rule) - coil_triad_interaction_energy(minus, source, rule)) /
          (2 * h);
      EXPECT_NEAR(loads.force_G_N(axis), -gradient, 1e-7 * loads.force_G_N.norm()) << trial << " " << axis;
      const double angle = 1e-5;
      const Eigen::Matrix3d rotation_plus = Eigen::AngleAxisd(angle, Eigen::Vector3d::Unit(axis)).toRotationMatrix();
      plus = target;
      minus = target;
      plus.dcm_G_body = rotation_plus * target.dcm_G_body;
      minus.dcm_G_body = rotation_plus.transpose() * target.dcm_G_body;
      const double derivative =
          (coil_triad_interaction_energy(plus, source, rule) - coil_triad_interaction_energy(minus, source, rule)) /
          (2 * angle);
      EXPECT_NEAR(loads.torque_G_Nm(axis), -derivative, 1e-7 * loads.torque_G_Nm.norm()) << trial << " " << axis;
    }
  }
}

TEST(CoilTriad, NewtonsThirdLawAndTheAngularMomentumBalanceHold) {
  // The loads on each triad are integrals over its own wires in the other's field, computed separately: their forces
  // must cancel, and so must their torques about the common origin (T_A + T_B + c_A × F_A + c_B × F_B = 0).
  RandomTriads random;
  const CircleQuadrature rule = circle_gauss_legendre(96);
  for (double separation : {2.2, 3.0, 20.0}) {  // in R = 0.75 m: 1.65 m (the triads' spheres 0.15 m apart) to 15 m
    const CoilTriadPose<double> a = random.triad(random.vector(1.0));
    const CoilTriadPose<double> b = random.triad(a.centre_G_m + separation * 0.75 * random.vector(1.0).normalized());
    // Each load by 96 nodes, with the difference from 192 as its error: near contact that error, not rounding, is what
    // the sums can show (3e-7 of the force at 2.2 R; 1e-15 at 20 R).
    const CircleQuadrature doubled = circle_gauss_legendre(192);
    const CoilLoadsEstimate on_a = coil_triad_loads_with_error(a, b, rule, doubled);
    const CoilLoadsEstimate on_b = coil_triad_loads_with_error(b, a, rule, doubled);
    const double scale = on_a.loads.force_G_N.norm();
    const double force_bound = 2.0 * (on_a.force_error_N + on_b.force_error_N) + 1e-13 * scale;
    EXPECT_LT((on_a.loads.force_G_N + on_b.loads.force_G_N).norm(), force_bound) << separation;
    const Eigen::Vector3d total = on_a.loads.torque_G_Nm + on_b.loads.torque_G_Nm +
                                  a.centre_G_m.cross(on_a.loads.force_G_N) + b.centre_G_m.cross(on_b.loads.force_G_N);
    const double torque_bound = 2.0 * (on_a.torque_error_Nm + on_b.torque_error_Nm) +
                                force_bound * (a.centre_G_m.norm() + b.centre_G_m.norm()) +
                                1e-13 * on_a.loads.torque_G_Nm.norm();
    EXPECT_LT(total.norm(), torque_bound) << separation;
    if (separation > 10.0) {
      EXPECT_LT((on_a.loads.force_G_N + on_b.loads.force_G_N).norm(), 1e-12 * scale);
    }
  }
}

TEST(CoilTriad, FarAwayTheDifferenceFromTheDipoleLawFallsAsTheSquareOfRadiusOverDistance) {
  RandomTriads random;
  const CircleQuadrature rule = circle_gauss_legendre(32);
  for (int trial = 0; trial < 3; ++trial) {
    const CoilTriadPose<double> source = random.triad(Eigen::Vector3d::Zero());
    const Eigen::Vector3d direction = random.vector(1.0).normalized();
    CoilTriadPose<double> target = random.triad(Eigen::Vector3d::Zero());
    double previous_force = 0.0, previous_torque = 0.0;
    for (double d_over_r : {10.0, 20.0, 40.0, 80.0, 160.0}) {
      target.centre_G_m = d_over_r * 0.75 * direction;
      const CoilLoads<double> loads = coil_triad_loads(target, source, rule);
      const Eigen::Vector3d dipole_a = target.dcm_G_body * target.dipole_body_Am2;
      const Eigen::Vector3d dipole_b = source.dcm_G_body * source.dipole_body_Am2;
      const Eigen::Vector3d far_force = far_field_force(dipole_a, dipole_b, target.centre_G_m);
      const Eigen::Vector3d far_torque = far_field_torque(dipole_a, dipole_b, target.centre_G_m);
      const double force_error = (loads.force_G_N - far_force).norm() / far_force.norm();
      const double torque_error = (loads.torque_G_Nm - far_torque).norm() / far_torque.norm();
      if (previous_force > 0.0) {
        EXPECT_NEAR(std::log2(previous_force / force_error), 2.0, 0.05) << trial << " " << d_over_r;
        EXPECT_NEAR(std::log2(previous_torque / torque_error), 2.0, 0.05) << trial << " " << d_over_r;
      }
      previous_force = force_error;
      previous_torque = torque_error;
    }
  }
}

TEST(CoilTriad, TheErrorEstimateBoundsTheQuadratureError) {
  RandomTriads random;
  const CircleQuadrature reference = circle_gauss_legendre(256);
  for (double separation : {2.2, 4.0, 20.0}) {
    const CoilTriadPose<double> a = random.triad(Eigen::Vector3d::Zero());
    const CoilTriadPose<double> b = random.triad(separation * 0.75 * Eigen::Vector3d(0.2, 0.9, -0.4).normalized());
    const CoilLoads<double> exact = coil_triad_loads(a, b, reference);
    for (int n : {4, 8, 16, 32}) {
      const CoilLoadsEstimate estimate =
          coil_triad_loads_with_error(a, b, circle_gauss_legendre(n), circle_gauss_legendre(2 * n));
      const double actual = (estimate.loads.force_G_N - exact.force_G_N).norm();
      // |L_n − L_2n| is the error of L_n to within 25 % from 4 nodes on (18 % was seen at 2.2 R with 8 nodes), and to
      // 1 % once it is below 1e-2 of the load (above the sum's rounding, about 1e-13 of the load).
      EXPECT_NEAR(actual, estimate.force_error_N, 0.25 * actual + 1e-13 * exact.force_G_N.norm()) << separation << n;
      if (actual < 1e-2 * exact.force_G_N.norm()) {
        EXPECT_NEAR(actual, estimate.force_error_N, 0.01 * actual + 1e-13 * exact.force_G_N.norm()) << separation << n;
      }
    }
  }
}

TEST(CoilTriad, AutoDiffDerivativesMatchCentralDifferences) {
  // Through the elliptic integrals' derivatives: d(loads)/d(centre, angles, dipoles) against central differences.
  using Ad = Eigen::AutoDiffScalar<Eigen::Matrix<double, 9, 1>>;
  RandomTriads random;
  const CircleQuadrature rule = circle_gauss_legendre(24);
  const CoilTriadPose<double> source = random.triad(Eigen::Vector3d::Zero());
  const Eigen::Vector3d angles = random.vector(2.0), centre(1.1, 1.9, -0.6), dipole = random.vector(2e4);
  Eigen::Matrix<double, 9, 1> parameters;
  parameters << centre, angles, dipole;
  auto loads_at = [&](const auto& p) {
    using S = std::decay_t<decltype(p(0))>;
    CoilTriadPose<S> target{dcm_321(Vector3<S>(p.template segment<3>(3))), p.template segment<3>(0),
                            p.template segment<3>(6), 0.75};
    CoilTriadPose<S> source_s{source.dcm_G_body.template cast<S>(), source.centre_G_m.template cast<S>(),
                              source.dipole_body_Am2.template cast<S>(), 0.75};
    const CoilLoads<S> loads = coil_triad_loads(target, source_s, rule);
    Eigen::Matrix<S, 6, 1> out;
    out << loads.force_G_N, loads.torque_G_Nm;
    return out;
  };
  Eigen::Matrix<Ad, 9, 1> p_ad;
  for (int i = 0; i < 9; ++i) p_ad(i) = Ad(parameters(i), 9, i);
  const Eigen::Matrix<Ad, 6, 1> out_ad = loads_at(p_ad);
  const Eigen::Matrix<double, 6, 1> value = loads_at(parameters);
  for (int j = 0; j < 9; ++j) {
    const double h = j < 3 ? 1e-5 : j < 6 ? 1e-6 : 1e-3;
    Eigen::Matrix<double, 9, 1> plus = parameters, minus = parameters;
    plus(j) += h;
    minus(j) -= h;
    const Eigen::Matrix<double, 6, 1> difference = (loads_at(plus) - loads_at(minus)) / (2 * h);
    for (int i = 0; i < 6; ++i) {
      EXPECT_NEAR(out_ad(i).derivatives()(j), difference(i), 1e-6 * (std::abs(difference(i)) + value.norm()))
          << i << " " << j;
    }
  }
}

}  // namespace
