// The paper's model (Euler angles, dependent spacecraft B, spherical coordinates) against the independent N-craft
// model (inertial positions, quaternions, both craft free) from the same initial conditions, open loop.
#include <gtest/gtest.h>

#include "emff/model/steady_spin.hpp"
#include "emff/model/two_craft_mapping.hpp"
#include "emff/sim/cvode_integrator.hpp"
#include "support/parameter_sets.hpp"

namespace emff::model {
namespace {

TEST(TwoCraftCrossValidation, MapIsConsistentWithTheNCraftInvariants) {
  // The map itself: the trim maps to zero total angular momentum in both models (Eq. 55).
  const auto p = test_support::paper_table2();
  const TwoCraftModel paper(p);
  const NCraftModel free(n_craft_parameters(p));
  const SteadySpin trim = steady_spin(p);
  const Eigen::VectorXd x = to_n_craft_state(trim.state(321.0));
  const double orbital = 2 * p.craft_a.total_mass_kg() * p.radius_m * p.radius_m * p.spin_rate_rad_s;
  EXPECT_LE(free.angular_momentum<double>(x).norm(), 1e-12 * orbital);
  EXPECT_LE((free.angular_momentum<double>(x) - paper.total_angular_momentum<double>(trim.state(321.0))).norm(),
            1e-12 * orbital);
}

TEST(TwoCraftCrossValidation, SameInitialConditionsGiveTheSameOpenLoopTrajectories) {
  const auto p = test_support::paper_table2();
  const TwoCraftModel paper(p);
  const NCraftModel free(n_craft_parameters(p));
  const SteadySpin trim = steady_spin(p);
  // Off the nominal in every spacecraft DOF; dipoles held at the trim values plus transverse components.
  StateVector<double> x0 = trim.state(0.0);
  x0(kR) *= 1.05;
  x0(kPsi) = 0.01;
  x0(kAlpha1) = 0.02;
  x0(kAlpha2) = -0.01;
  x0(kBeta2) = 0.015;
  x0(kNumCoordinates + kAlpha3) += 2e-4;
  InputVector<double> u = trim.input();
  u(kMuA2) = 0.1 * trim.dipole_Am2;
  u(kMuB3) = -0.05 * trim.dipole_Am2;
  u(kTAm3) = 1e-3;

  std::vector<double> times;
  for (int k = 0; k <= 20; ++k) times.push_back(100.0 * k);
  sim::IntegratorOptions options;
  options.relative_tolerance = 1e-12;
  options.max_steps = 1'000'000;

  sim::OdeSystem paper_system;
  paper_system.size = kNumStates;
  paper_system.rhs = [&](double, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> xdot) {
    xdot = paper.state_derivative<double>(StateVector<double>(x), u);
  };
  options.absolute_tolerance = Eigen::VectorXd::Constant(kNumStates, 1e-13);
  const sim::IntegrationResult a = sim::integrate(paper_system, x0, times, options);
  ASSERT_TRUE(a.ok()) << a.message;

  const Eigen::VectorXd u_free = to_n_craft_input(u);
  sim::OdeSystem free_system;
  free_system.size = free.state_size();
  free_system.rhs = [&](double, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> xdot) {
    Eigen::VectorXd out;
    free.state_derivative<double>(Eigen::VectorXd(x), u_free, out);
    xdot = out;
  };
  options.absolute_tolerance = Eigen::VectorXd::Constant(free.state_size(), 1e-13);
  const sim::IntegrationResult b = sim::integrate(free_system, to_n_craft_state(x0), times, options);
  ASSERT_TRUE(b.ok()) << b.message;

  ASSERT_EQ(a.times.size(), b.times.size());
  for (std::size_t j = 0; j < a.times.size(); ++j) {
    const Eigen::VectorXd mapped = to_n_craft_state(StateVector<double>(a.states.col(static_cast<Eigen::Index>(j))));
    const Eigen::VectorXd actual = b.states.col(static_cast<Eigen::Index>(j));
    for (int craft = 0; craft < 2; ++craft) {
      using L = CraftStateLayout;
      const int o = L::start(craft);
      // Positions (m) and body attitude (DCM entries) and rates; the wheel-1/2 states are bookkeeping here.
      EXPECT_LE((mapped.segment<3>(o + L::kPosition) - actual.segment<3>(o + L::kPosition)).norm(), 1e-7)
          << "t=" << a.times[j] << " craft " << craft;
      const Eigen::Matrix3d C1 = dcm_from_quaternion<double>(Eigen::Vector4d(mapped.segment<4>(o + L::kQuaternion)));
      const Eigen::Matrix3d C2 = dcm_from_quaternion<double>(Eigen::Vector4d(actual.segment<4>(o + L::kQuaternion)));
      EXPECT_LE((C1 - C2).norm(), 1e-7) << "t=" << a.times[j] << " craft " << craft;
      // Transverse body rates (~3e-5 rad/s) oscillate at the 4.2 rad/s nutation: after ~1300 periods BDF's phase
      // error is the step sequence's luck at rtol 1e-11 (3e-9 or 3e-8 rad/s, measured against rtol 1e-13), and
      // 3e-11 rad/s at rtol 1e-12; 1e-9 leaves room for the free model's own error.
      EXPECT_LE((mapped.segment<3>(o + L::kBodyRate) - actual.segment<3>(o + L::kBodyRate)).norm(), 1e-9)
          << "t=" << a.times[j];
      EXPECT_NEAR(mapped(o + L::kWheelRate + 2), actual(o + L::kWheelRate + 2),
                  1e-7 * std::abs(actual(o + L::kWheelRate + 2)))
          << "t=" << a.times[j];
    }
    // The paper's dependent-B assumption holds in the free model: B stays at −r_A.
    EXPECT_LE((actual.segment<3>(0) + actual.segment<3>(kCraftStates)).norm(), 1e-7) << "t=" << a.times[j];
  }
}

}  // namespace
}  // namespace emff::model
