// The nonlinear two-craft model checked against physics it must obey, not against its own output:
// the steady spin solves it (Eqs. 39-57), total angular momentum and energy are conserved under internal
// loads, the translational rows reproduce Newton's law in Cartesian coordinates, and M q̈ = f holds for the
// block-solved accelerations.
#include "emff/model/two_craft_model.hpp"

#include <gtest/gtest.h>

#include <random>

#include "emff/model/steady_spin.hpp"
#include "emff/physics/dipole.hpp"
#include "support/parameter_sets.hpp"

namespace emff::model {
namespace {

/// Double rounding relative to the largest term in a row (sums of O(10) products).
constexpr double kRowRounding = 1e-12;

/// A random state near (but well away from) the nominal spin, and random inputs of the paper's magnitudes.
struct RandomCase {
  StateVector<double> x;
  InputVector<double> u;
};

RandomCase random_case(std::mt19937& rng, const SteadySpin& trim) {
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  RandomCase c;
  c.x = trim.state(unit(rng) * 5000.0);
  c.x(kR) *= 1.0 + 0.3 * unit(rng);
  for (int i = kPsi; i <= kBeta3; ++i) c.x(i) += 0.4 * unit(rng);
  for (int i = 0; i < kNumCoordinates; ++i) c.x(kNumCoordinates + i) += 3.0 * trim.spin_rate_rad_s * unit(rng);
  c.x(kNumCoordinates + kR) = 0.01 * unit(rng);
  for (int j = 0; j < 6; ++j) c.u(j) = trim.dipole_Am2 * unit(rng);
  for (int j = 6; j < 12; ++j) c.u(j) = 0.05 * unit(rng);
  return c;
}

/// Time derivative of a quantity along ẋ = f(x, u): one AutoDiff direction seeded with ẋ.
template <class Quantity>
auto rate_along_flow(const TwoCraftModel& model, const StateVector<double>& x, const InputVector<double>& u,
                     Quantity quantity) {
  const StateVector<double> xdot = model.state_derivative(x, u);
  StateVector<AutoDiffState> x_ad;
  for (int i = 0; i < kNumStates; ++i) {
    AutoDiffState::DerType d = AutoDiffState::DerType::Zero();
    d(0) = xdot(i);
    x_ad(i) = AutoDiffState(x(i), d);
  }
  InputVector<AutoDiffState> u_ad;
  for (int j = 0; j < kNumInputs; ++j) u_ad(j) = AutoDiffState(u(j), AutoDiffState::DerType::Zero());
  return quantity(x_ad, u_ad);
}

TEST(TwoCraftModel, RefusesInvalidParameters) {
  auto p = test_support::paper_table2();
  p.craft_b.body_mass_kg = 500.0;
  EXPECT_THROW(TwoCraftModel{p}, std::invalid_argument);
  p = test_support::paper_table2();
  p.radius_m = -1.0;
  EXPECT_THROW(TwoCraftModel{p}, std::invalid_argument);
}

TEST(TwoCraftModel, SteadySpinSolvesTheEquationsAtManyTimes) {
  for (const auto& set : test_support::parameter_sets()) {
    for (bool stores : {true, false}) {
      auto parameters = set.parameters;
      parameters.wheel_stores_momentum = stores;
      const TwoCraftModel model(parameters);
      const SteadySpin trim = steady_spin(parameters);
      const double spin = std::abs(trim.spin_rate_rad_s);
      const double period = 2.0 * std::numbers::pi / spin;
      for (double t : {0.0, 0.13 * period, 0.5 * period, 2.71 * period, 24.0 * period}) {
        const StateVector<double> x = trim.state(t);
        const CoordinateVector<double> res = model.residual<double>(
            x.head<kNumCoordinates>(), x.tail<kNumCoordinates>(), CoordinateVector<double>::Zero(), trim.input());
        // Row scales: the centripetal term r0 φ̇0² (r), r0² φ̇0² (φ, ψ), the gyroscopic torque |H3| φ̇0 (angles),
        // and the largest input torque scale (wheels). Angles up to 24 turns add 150 rad of argument rounding.
        const double translation = trim.radius_m * spin * spin;
        const double gyroscopic = (trim.em_torque_stiffness_Nm * 3.0 + 100.0 * spin) * 10.0;
        EXPECT_LE(std::abs(res(kR)), 1e3 * kRowRounding * translation) << set.name << " t=" << t;
        EXPECT_LE(std::abs(res(kPhi)), 1e3 * kRowRounding * translation * trim.radius_m) << set.name;
        EXPECT_LE(std::abs(res(kPsi)), 1e3 * kRowRounding * translation * trim.radius_m) << set.name;
        for (int i = kAlpha1; i < kNumCoordinates; ++i) {
          EXPECT_LE(std::abs(res(i)), 1e3 * kRowRounding * gyroscopic) << set.name << " row " << i << " t=" << t;
        }
      }
    }
  }
}

TEST(SteadySpin, NominalDipoleBalancesTheCentripetalLoad) {
  // Eq. 48 checked through the dipole force function itself, not Eq. 49 again.
  for (const auto& set : test_support::parameter_sets()) {
    const SteadySpin trim = steady_spin(set.parameters);
    const Eigen::Vector3d mu(trim.dipole_Am2, 0, 0);
    const Eigen::Vector3d F = physics::far_field_force<double>(mu, mu, Eigen::Vector3d(2.0 * trim.radius_m, 0, 0));
    const double centripetal =
        set.parameters.craft_a.total_mass_kg() * trim.radius_m * std::pow(trim.spin_rate_rad_s, 2);
    EXPECT_NEAR(-F(0), centripetal, 1e-13 * centripetal) << set.name;
  }
}

TEST(SteadySpin, WheelRatesGiveZeroTotalAngularMomentum) {
  // Eq. 55 checked with the model's own momentum bookkeeping (orbit + bodies + wheels), an independent sum.
  for (const auto& set : test_support::parameter_sets()) {
    const TwoCraftModel model(set.parameters);
    const SteadySpin trim = steady_spin(set.parameters);
    const Eigen::Vector3d H = model.total_angular_momentum<double>(trim.state(1000.0));
    const double orbital =
        2.0 * set.parameters.craft_a.total_mass_kg() * std::pow(trim.radius_m, 2) * std::abs(trim.spin_rate_rad_s);
    EXPECT_LE(H.norm(), 1e-13 * orbital) << set.name;
  }
  // Table 2: the paper's wheel spins opposite to the array (text after Eq. 56).
  EXPECT_LT(steady_spin(test_support::paper_table2()).wheel_rate_rad_s, 0.0);
}

TEST(TwoCraftModel, BlockSolvedAccelerationsSatisfyTheMassMatrixForm) {
  std::mt19937 rng(1);
  for (bool stores : {true, false}) {
    auto p = test_support::asymmetric_body();
    p.wheel_stores_momentum = stores;
    const TwoCraftModel model(p);
    const SteadySpin trim = steady_spin(p);
    for (int trial = 0; trial < 20; ++trial) {
      const RandomCase c = random_case(rng, trim);
      const CoordinateVector<double> q = c.x.head<kNumCoordinates>(), qd = c.x.tail<kNumCoordinates>();
      const CoordinateVector<double> qdd = model.accelerations(q, qd, c.u);
      const CoordinateVector<double> f = model.forcing(q, qd, c.u);
      const CoordinateVector<double> qdd_lu = model.mass_matrix(q).fullPivLu().solve(f);
      EXPECT_LE((qdd - qdd_lu).norm(), 1e-12 * qdd.norm());
    }
  }
}

TEST(TwoCraftModel, TotalAngularMomentumIsConservedUnderInternalLoads) {
  // Dipoles and the RW-3 motors are internal to the array; RW-1/RW-2 torques are not modelled as wheels, so
  // they must be off here. Holds for any body inertia, far from the nominal.
  std::mt19937 rng(2);
  for (bool stores : {true}) {
    auto p = test_support::asymmetric_body();
    p.wheel_stores_momentum = stores;
    const TwoCraftModel model(p);
    const SteadySpin trim = steady_spin(p);
    for (int trial = 0; trial < 30; ++trial) {
      RandomCase c = random_case(rng, trim);
      c.u(kTAm1) = c.u(kTAm2) = c.u(kTBm1) = c.u(kTBm2) = 0.0;
      const auto H_dot =
          rate_along_flow(model, c.x, c.u, [&](const auto& x, const auto&) { return model.total_angular_momentum(x); });
      // Scale: the largest single contribution to Ḣ, the orbital moment of the dipole force or a torque.
      const auto loads = model.electromagnetic_loads<double>(c.x.head<kNumCoordinates>(), c.u);
      const double scale = 2.0 * c.x(kR) * loads.force_on_A_spherical_N.norm() + loads.torque_on_A_body_Nm.norm() +
                           std::abs(c.u(kTAm3)) + 1e-3;
      for (int i = 0; i < 3; ++i) EXPECT_LE(std::abs(H_dot(i).derivatives()(0)), 1e-11 * scale) << trial;
    }
  }
}

TEST(TwoCraftModel, ExternalWheelTorquesChangeMomentumByTheirReaction) {
  // RW-1 and RW-2 act as pure torque sources: Ḣ = −C_GA T_Am1 a1 (and likewise for B).
  std::mt19937 rng(3);
  const TwoCraftModel model(test_support::paper_table2());
  const SteadySpin trim = steady_spin(model.parameters());
  for (int trial = 0; trial < 10; ++trial) {
    RandomCase c = random_case(rng, trim);
    c.u.head<6>().setZero();
    c.u(kTAm3) = c.u(kTBm3) = 0.0;
    const auto H_dot =
        rate_along_flow(model, c.x, c.u, [&](const auto& x, const auto&) { return model.total_angular_momentum(x); });
    const Eigen::Vector3d expected =
        -physics::dcm_321<double>(c.x.segment<3>(kAlpha1)) * Eigen::Vector3d(c.u(kTAm1), c.u(kTAm2), 0) -
        physics::dcm_321<double>(c.x.segment<3>(kBeta1)) * Eigen::Vector3d(c.u(kTBm1), c.u(kTBm2), 0);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(H_dot(i).derivatives()(0), expected(i), 1e-12);
  }
}

TEST(TwoCraftModel, EnergyIsConservedWithConstantDipolesAndIdleMotors) {
  std::mt19937 rng(4);
  for (bool stores : {true, false}) {
    auto p = test_support::asymmetric_body();
    p.wheel_stores_momentum = stores;
    const TwoCraftModel model(p);
    const SteadySpin trim = steady_spin(p);
    for (int trial = 0; trial < 30; ++trial) {
      RandomCase c = random_case(rng, trim);
      c.u.tail<6>().setZero();
      const auto E_dot =
          rate_along_flow(model, c.x, c.u, [&](const auto& x, const auto& u) { return model.total_energy(x, u); });
      // Scale: power of the dipole force and torques at these rates.
      const auto loads = model.electromagnetic_loads<double>(c.x.head<kNumCoordinates>(), c.u);
      const double scale = (loads.force_on_A_spherical_N.norm() * c.x(kR) + loads.torque_on_A_body_Nm.norm()) *
                               c.x.tail<kNumCoordinates>().head<9>().cwiseAbs().maxCoeff() +
                           1e-12;
      EXPECT_LE(std::abs(E_dot.derivatives()(0)), 1e-10 * scale) << trial;
    }
  }
}

TEST(TwoCraftModel, TranslationalRowsAreNewtonsLawInCartesianCoordinates) {
  // Differentiate the Cartesian position (Eq. 15) of A twice along q(t) = q + q̇ t + q̈ t²/2 with a 5-point
  // stencil; it must equal F_AB/m (Eq. 27) in global components: checks the spherical acceleration (Eq. 32).
  std::mt19937 rng(5);
  const TwoCraftModel model(test_support::paper_table2());
  const SteadySpin trim = steady_spin(model.parameters());
  const double mass = model.parameters().craft_a.total_mass_kg();
  for (int trial = 0; trial < 20; ++trial) {
    const RandomCase c = random_case(rng, trim);
    const CoordinateVector<double> q = c.x.head<kNumCoordinates>(), qd = c.x.tail<kNumCoordinates>();
    const CoordinateVector<double> qdd = model.accelerations(q, qd, c.u);
    auto position = [&](double t) {
      const CoordinateVector<double> qt = q + qd * t + 0.5 * qdd * t * t;
      return Eigen::Vector3d(qt(kR) * physics::dcm_spherical(qt(kPhi), qt(kPsi)).col(0));
    };
    const double h = 2.0;  // s; truncation ~ h⁴ Ω⁶ r, rounding ~ 1e-16 r / h²
    const Eigen::Vector3d accel =
        (-position(2 * h) + 16 * position(h) - 30 * position(0) + 16 * position(-h) - position(-2 * h)) / (12 * h * h);
    const auto loads = model.electromagnetic_loads<double>(q, c.u);
    const Eigen::Vector3d force_G = physics::dcm_spherical(q(kPhi), q(kPsi)) * loads.force_on_A_spherical_N;
    // Scale: the largest acceleration term, dipole force per mass or the kinematic r ω² terms.
    const double kinematic = q(kR) * std::pow(qd.segment<2>(kPhi).cwiseAbs().maxCoeff(), 2);
    EXPECT_LE((accel - force_G / mass).norm(), 1e-7 * (force_G.norm() / mass + kinematic)) << trial;
  }
}

TEST(TwoCraftModel, DependentSpacecraftBObeysNewtonsLawToo) {
  // B's translation is not integrated: it is −r_A. That is consistent only because F_BA = −F_AB for identical
  // masses; check it at random configurations so a sign error in B's dipole resolution would show.
  std::mt19937 rng(6);
  const TwoCraftModel model(test_support::paper_table2());
  const SteadySpin trim = steady_spin(model.parameters());
  for (int trial = 0; trial < 20; ++trial) {
    const RandomCase c = random_case(rng, trim);
    const CoordinateVector<double> q = c.x.head<kNumCoordinates>();
    const Eigen::Vector3d r_A = q(kR) * physics::dcm_spherical(q(kPhi), q(kPsi)).col(0);
    const Eigen::Vector3d mu_A = physics::dcm_321<double>(q.segment<3>(kAlpha1)) * c.u.head<3>();
    const Eigen::Vector3d mu_B = physics::dcm_321<double>(q.segment<3>(kBeta1)) * c.u.segment<3>(3);
    const Eigen::Vector3d F_BA = physics::far_field_force<double>(mu_B, mu_A, Eigen::Vector3d(-2.0 * r_A));
    const auto loads = model.electromagnetic_loads<double>(q, c.u);
    const Eigen::Vector3d F_AB = physics::dcm_spherical(q(kPhi), q(kPsi)) * loads.force_on_A_spherical_N;
    EXPECT_LE((F_AB + F_BA).norm(), 1e-12 * F_AB.norm());
  }
}

}  // namespace
}  // namespace emff::model
