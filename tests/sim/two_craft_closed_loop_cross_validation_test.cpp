// The paper's closed loop (its model, Euler angles, dependent B) against the same LQR gain closed around the
// independent N-craft model (inertial positions, quaternions, both craft free), from the same initial condition. The
// feedback reads the N-craft state through the inverse map to the paper's coordinates.
#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "emff/model/two_craft_mapping.hpp"
#include "emff/sim/cvode_integrator.hpp"
#include "emff/sim/pair_closed_loop.hpp"
#include "emff/sim/paper_law_on_n_craft_model.hpp"
#include "support/paper_design.hpp"

namespace emff::sim {
namespace {

using model::kNumCoordinates;

TEST(TwoCraftInverseMap, RecoversThePaperStateOnAnyBranch) {
  // to_paper_state ∘ to_n_craft_state is the identity (wheel angles, absent from the N-craft model, come from the
  // reference), also 10 h into the spin where φ and α3 are many turns from [−π, π].
  const test_support::PaperDesign paper;
  const model::SteadySpin trim = model::steady_spin(paper.model.parameters());
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  for (double t : {0.0, 36000.0, 123456.0}) {
    for (int trial = 0; trial < 5; ++trial) {
      model::StateVector<double> x = trim.state(t);
      for (int i = 0; i < model::kNumStates; ++i) x(i) += (i < kNumCoordinates ? 0.3 : 1e-3) * unit(rng);
      x(model::kR) = paper.model.parameters().radius_m * (1.0 + 0.2 * unit(rng));
      const model::StateVector<double> back = model::to_paper_state(model::to_n_craft_state(x), trim.state(t));
      model::StateVector<double> expected = x;
      expected(model::kDelta3) = trim.state(t)(model::kDelta3);
      expected(model::kEpsilon3) = trim.state(t)(model::kEpsilon3);
      EXPECT_LE((back - expected).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + std::abs(x(model::kPhi)))) << "t=" << t;
    }
  }
}

TEST(TwoCraftInverseMap, RefusesTheCoordinateSingularities) {
  const test_support::PaperDesign paper;
  const model::SteadySpin trim = model::steady_spin(paper.model.parameters());
  model::StateVector<double> gimbal_lock = trim.state(0.0);
  gimbal_lock(model::kBeta2) = std::numbers::pi / 2;
  EXPECT_THROW(model::to_paper_state(model::to_n_craft_state(gimbal_lock), trim.state(0.0)), std::domain_error);
  Eigen::VectorXd on_axis = model::to_n_craft_state(trim.state(0.0));
  on_axis.segment<3>(0) = Eigen::Vector3d(0.0, 0.0, 7.5);
  EXPECT_THROW(model::to_paper_state(on_axis, trim.state(0.0)), std::domain_error);
}

TEST(TwoCraftClosedLoopCrossValidation, SameGainGivesTheSameClosedLoopTrajectories) {
  // The paper's 10 % radial offset with the "reasonable" design, plus attitude and out-of-plane errors so that
  // every loop works: 3000 s, through the transient's peak dipoles (~1.4e5 A·m²).
  const test_support::PaperDesign paper;
  const PairClosedLoop loop(paper.model, paper.gain);
  const model::SteadySpin& trim = loop.trim();
  model::StateVector<double> x0 = trim.state(0.0);
  x0(model::kR) *= 1.10;
  x0(model::kPsi) = 0.01;
  x0(model::kAlpha1) = 0.01;
  x0(model::kBeta2) = -0.01;
  x0(model::kAlpha3) += 0.02;

  std::vector<double> times;
  for (int k = 0; k <= 20; ++k) times.push_back(150.0 * k);
  IntegratorOptions options;
  options.relative_tolerance = 1e-11;
  options.max_steps = 1'000'000;

  OdeSystem paper_system;
  paper_system.size = model::kNumStates;
  paper_system.rhs = [&](double t, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> xdot) {
    xdot = loop.state_derivative<double>(t, model::StateVector<double>(x));
  };
  paper_system.jacobian = [&](double t, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::MatrixXd> J) {
    J = loop.jacobian(t, model::StateVector<double>(x));
  };
  options.absolute_tolerance = Eigen::VectorXd::Constant(model::kNumStates, 1e-13);
  const IntegrationResult a = integrate(paper_system, x0, times, options);
  ASSERT_TRUE(a.ok()) << a.message;

  // The same law on the free model (sim::compare_with_n_craft_model), at the same tolerance.
  const FormulationComparison b = compare_with_n_craft_model(loop, times, a.states, options.relative_tolerance);
  ASSERT_TRUE(b.ok) << b.message;
  ASSERT_EQ(b.times_s.size(), times.size());

  double peak_dipole = 0.0, moved_r = 0.0;
  for (std::size_t j = 0; j < times.size(); ++j) {
    const model::StateVector<double> xa = a.states.col(static_cast<Eigen::Index>(j));
    const model::StateVector<double> seen = b.free_state_seen.col(static_cast<Eigen::Index>(j));
    peak_dipole = std::max(peak_dipole, loop.input<double>(times[j], xa).head<6>().cwiseAbs().maxCoeff());
    moved_r = std::max(moved_r, std::abs(xa(model::kR) - x0(model::kR)));
    // Coordinates in m and rad, rates in m/s and rad/s; the wheel-angle entries are not compared (not modelled).
    // Measured: 4e-10 and 6e-11 at most (rtol 1e-11); the bars leave a margin of about 20.
    for (int i = 0; i < model::kDelta3; ++i) {
      EXPECT_NEAR(seen(i), xa(i), 1e-8) << model::coordinate_name(i) << " t=" << times[j];
      EXPECT_NEAR(seen(kNumCoordinates + i), xa(kNumCoordinates + i), 1e-9)
          << model::coordinate_name(i) << "_dot t=" << times[j];
    }
    // The RW-3 rate integrates the wheel torque over the run (−299 → −236 rad/s): its global error is ~100 rtol.
    EXPECT_NEAR(seen(kNumCoordinates + model::kDelta3), xa(kNumCoordinates + model::kDelta3),
                1e-8 * std::abs(trim.wheel_rate_rad_s));
  }
  // Both craft free, and B stays at −r_A: the dipole forces are equal and opposite and the masses equal, so the
  // centre of mass stays at the origin whatever the feedback does (momentum conservation, checked numerically).
  EXPECT_LE(b.max_dependent_b_offset_m, 1e-10);
  // The summary agrees with the element-wise checks: 1e-8 rad is the largest scaled bar (rates 1e-9 / φ̇0 ≈ 1e-6).
  EXPECT_LE(b.max_scaled_difference, 2e-6);
  // The comparison covered a real transient: the dipoles left the nominal and the radius moved.
  EXPECT_GT(peak_dipole, 5.0 * trim.dipole_Am2);
  EXPECT_GT(moved_r, 0.5);
}

}  // namespace
}  // namespace emff::sim
