// The two-craft model with near-field coils (TwoCraftModel::with_near_field): at the steady spin its force is the
// closed form for two coaxial loops (the trim's coils 1 share the line between the craft); the loads are internal, so
// the total angular momentum has zero rate along the flow; its exact AutoDiff Jacobian matches central differences;
// and a radius that would let the two craft's coils overlap is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "emff/model/steady_spin.hpp"
#include "emff/model/two_craft_model.hpp"
#include "emff/physics/constants.hpp"
#include "support/parameter_sets.hpp"

namespace emff::model {
namespace {

CoilGeometry paper_coils(int nodes = 32) {
  CoilGeometry coils;
  coils.radius_m = 0.75;
  coils.quadrature_nodes = nodes;
  return coils;
}

TEST(NearFieldModel, AtTheTrimTheForceIsTheCoaxialLoopsClosedForm) {
  const TwoCraftModel far(test_support::paper_table2());
  const TwoCraftModel near = far.with_near_field(paper_coils());
  const SteadySpin trim = steady_spin(far.parameters());
  const StateVector<double> x0 = trim.state(0.0);
  const CoordinateVector<double> q0 = x0.head<kNumCoordinates>();
  const ElectromagneticLoads<double> loads = near.electromagnetic_loads<double>(q0, trim.input());
  // Two coaxial loops of radius R, ampere-turns μ0/(πR²) each, z = 2 r0 apart (Jackson; the coaxial test of
  // tests/physics/coil_triad_test.cpp): F = −μ0 I² z k / (4R) [(2 − k²)/(1 − k²) E − 2K], k² = 4R² / (4R² + z²).
  const double radius = 0.75, z = 2.0 * trim.radius_m, current = trim.dipole_Am2 / (std::numbers::pi * radius * radius);
  const double k2 = 4 * radius * radius / (4 * radius * radius + z * z), k = std::sqrt(k2);
  const double attraction = physics::kVacuumPermeability_T_m_per_A * current * current * z * k / (4 * radius) *
                            ((2 - k2) / (1 - k2) * std::comp_ellint_2(k) - 2 * std::comp_ellint_1(k));
  // The closed form cancels to O(k⁴) (k² = 0.01 here), so it is good to about 16 ε / k⁴ = 4e-11 of itself.
  EXPECT_NEAR(loads.force_on_A_spherical_N(0), -attraction, 1e-10 * attraction);
  EXPECT_LT(loads.force_on_A_spherical_N.tail<2>().norm(), 1e-12 * attraction);
  EXPECT_LT(loads.torque_on_A_body_Nm.norm(), 1e-12 * attraction * radius);
  // The point dipoles' attraction is the centripetal force of Eq. 48. The loops pull less, by 5 (R/d)^2 to leading
  // order: with B0(z) the axial field, the force on a loop is m [B0' - (R^2/8) B0''' + ...] (its radial field expanded
  // off the axis), and each term adds -5/2 (R/z)^2 (docs/near-field.md). At d = 20 R that is -1.24 %.
  const double relative = attraction / trim.centripetal_force_N - 1.0;
  EXPECT_NEAR(relative / std::pow(radius / z, 2), -5.0, 0.1);
}

TEST(NearFieldModel, TheLoadsAreInternalSoAngularMomentumHasZeroRate) {
  std::mt19937 rng(16);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const TwoCraftModel near = TwoCraftModel(test_support::paper_table2()).with_near_field(paper_coils());
  const SteadySpin trim = steady_spin(near.parameters());
  for (int trial = 0; trial < 10; ++trial) {
    StateVector<double> x = trim.state(unit(rng) * 5000.0);
    x(kR) *= 1.0 + 0.3 * unit(rng);
    for (int i = kPsi; i <= kBeta3; ++i) x(i) += 0.4 * unit(rng);
    for (int i = 0; i < kNumCoordinates; ++i) x(kNumCoordinates + i) += 3.0 * trim.spin_rate_rad_s * unit(rng);
    InputVector<double> u = InputVector<double>::Zero();
    for (int j = 0; j < 6; ++j) u(j) = trim.dipole_Am2 * unit(rng);
    u(kTAm3) = 0.05 * unit(rng);  // the RW-3 motors are internal too
    u(kTBm3) = 0.05 * unit(rng);
    const StateVector<double> xdot = near.state_derivative(x, u);
    StateVector<AutoDiffState> x_ad;
    for (int i = 0; i < kNumStates; ++i) {
      AutoDiffState::DerType d = AutoDiffState::DerType::Zero();
      d(0) = xdot(i);
      x_ad(i) = AutoDiffState(x(i), d);
    }
    const auto H_dot = near.total_angular_momentum(x_ad);
    const auto loads = near.electromagnetic_loads<double>(x.head<kNumCoordinates>(), u);
    const double scale = 2.0 * x(kR) * loads.force_on_A_spherical_N.norm() + loads.torque_on_A_body_Nm.norm() + 0.05;
    for (int i = 0; i < 3; ++i) EXPECT_LE(std::abs(H_dot(i).derivatives()(0)), 1e-10 * scale) << trial;
  }
}

TEST(NearFieldModel, TheExactJacobianMatchesCentralDifferences) {
  const TwoCraftModel near = TwoCraftModel(test_support::paper_table2()).with_near_field(paper_coils(16));
  const SteadySpin trim = steady_spin(near.parameters());
  StateVector<double> x = trim.state(300.0);
  x(kR) *= 0.8;
  x(kAlpha1) += 0.2;
  x(kBeta2) -= 0.1;
  x(kAlpha3) += 0.3;
  InputVector<double> u = trim.input();
  u(kMuA2) = 0.3 * trim.dipole_Am2;
  u(kMuB3) = -0.2 * trim.dipole_Am2;
  StateVector<AutoDiffState> x_ad;
  for (int i = 0; i < kNumStates; ++i) x_ad(i) = AutoDiffState(x(i), kNumStates, i);
  const StateVector<AutoDiffState> xdot_ad =
      near.state_derivative(x_ad, InputVector<AutoDiffState>(u.cast<AutoDiffState>()));
  for (int j = 0; j < kNumStates; ++j) {
    // h = 1e-4 of each scale: within 1e-4 R of a coil's axis the field is its expansion about the axis, and just
    // outside, the closed form has lost up to 1e-8 of B_rho to cancellation; a smaller h amplifies that noise, a
    // larger one the O(h^2) truncation.
    const double h = 1e-4 * (j == kR ? trim.radius_m : j < kNumCoordinates ? 1.0 : 1e-3);
    StateVector<double> plus = x, minus = x;
    plus(j) += h;
    minus(j) -= h;
    const StateVector<double> plus_rate = near.state_derivative(plus, u), minus_rate = near.state_derivative(minus, u);
    const StateVector<double> difference = (plus_rate - minus_rate) / (2 * h);
    for (int i = kNumCoordinates; i < kNumStates; ++i) {
      const double exact = xdot_ad(i).derivatives()(j);
      // The difference's own rounding, about ε |ẋ_i| / h, is the floor.
      const double rounding = 1e-15 * (std::abs(plus_rate(i)) + std::abs(minus_rate(i))) / h;
      EXPECT_NEAR(exact, difference(i), 1e-6 * std::abs(difference(i)) + rounding + 1e-15) << i << " " << j;
    }
  }
}

TEST(NearFieldModel, CoilsThatWouldOverlapAreRefused) {
  const TwoCraftModel far(test_support::paper_table2());
  CoilGeometry coils = paper_coils();
  coils.radius_m = 7.5;  // r0: the coils would touch at the nominal separation
  EXPECT_THROW((void)far.with_near_field(coils), std::invalid_argument);
  coils = paper_coils(1);
  EXPECT_THROW((void)far.with_near_field(coils), std::invalid_argument);
  EXPECT_EQ(far.with_near_field(paper_coils()).force_model(), ForceModel::kNearField);
  EXPECT_EQ(far.with_near_field(paper_coils()).far_field().force_model(), ForceModel::kFarField);
}

}  // namespace
}  // namespace emff::model
