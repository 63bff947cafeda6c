// Open-loop formation runs: short runs against closed forms, and solver failure reported rather than thrown.
#include "emff/sim/formation_simulation.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace emff::sim {
namespace {

using model::FreeCraftParameters;

FreeCraftParameters craft(double mass_kg, std::array<double, 3> inertia, std::array<double, 3> wheels) {
  FreeCraftParameters p;
  p.mass_kg = mass_kg;
  p.inertia_kg_m2 = inertia;
  p.wheel_axial_inertia_kg_m2 = wheels;
  return p;
}

/// One craft's 16 states: position, velocity, identity attitude, body rate, wheel rates.
Eigen::VectorXd craft_state(const Eigen::Vector3d& r, const Eigen::Vector3d& v, const Eigen::Vector3d& w,
                            const Eigen::Vector3d& wheel) {
  Eigen::VectorXd x(16);
  x << r, v, 1.0, 0.0, 0.0, 0.0, w, wheel;
  return x;
}

TEST(FormationSimulation, OutputTimesEndOnTheHorizon) {
  EXPECT_EQ(formation_output_times(100.0, 25.0), (std::vector<double>{0, 25, 50, 75, 100}));
  EXPECT_EQ(formation_output_times(90.0, 25.0), (std::vector<double>{0, 25, 50, 75, 90}));
  EXPECT_EQ(formation_output_times(10.0, 25.0), (std::vector<double>{0, 10}));
}

TEST(FormationSimulation, WithoutDipolesEachCraftCoastsAndSpinsUniformly) {
  // No forces and no torques: r(t) = r0 + v t, and a spin ω about principal axis 3 (wheel 3 spinning along it, so
  // ω × H = 0) stays steady: q(t) = [cos(ωt/2), 0, 0, sin(ωt/2)].
  const model::NCraftModel model({craft(600, {7, 7.5, 10}, {0.1, 0.1, 0.1}), craft(650, {8, 7, 11}, {0, 0, 0.1})});
  const Eigen::Vector3d r0(-8, 1, 0), v0(0.01, -0.02, 0.003), r1(8, 0, 2), v1(-0.005, 0.0, 0.001);
  const double w0 = 2e-3, w1 = -5e-3;
  Eigen::VectorXd x0(32);
  x0 << craft_state(r0, v0, {0, 0, w0}, {0, 0, 30}), craft_state(r1, v1, {0, 0, w1}, {0, 0, -20});
  FormationSimulationOptions options;
  options.horizon_s = 2000;
  options.output_interval_s = 250;
  const FormationSimulationResult r = simulate_formation(model, x0, Eigen::VectorXd::Zero(12), options);
  ASSERT_FALSE(r.solver_failed) << r.solver_message;
  ASSERT_EQ(r.times_s.size(), 9u);
  for (std::size_t j = 0; j < r.times_s.size(); ++j) {
    const double t = r.times_s[j];
    const Eigen::VectorXd x = r.states.col(static_cast<Eigen::Index>(j));
    EXPECT_LE((x.segment<3>(0) - (r0 + v0 * t)).norm(), 1e-8) << t;
    EXPECT_LE((x.segment<3>(16) - (r1 + v1 * t)).norm(), 1e-8) << t;
    // BDF's phase error grows with the angle turned (10 rad for the second craft): 1e-7 is 1000 × rtol.
    EXPECT_LE((x.segment<4>(6) - Eigen::Vector4d(std::cos(w0 * t / 2), 0, 0, std::sin(w0 * t / 2))).norm(), 1e-7);
    EXPECT_LE((x.segment<4>(22) - Eigen::Vector4d(std::cos(w1 * t / 2), 0, 0, std::sin(w1 * t / 2))).norm(), 1e-7);
    EXPECT_EQ(x(15), 30.0);
  }
  EXPECT_LE(r.max_quaternion_norm_error, 1e-7);
  EXPECT_TRUE(r.expected.energy && r.expected.angular_momentum && r.expected.linear_momentum);
}

TEST(FormationSimulation, AdamsAndBdfAgree) {
  // Two integrators of different families (Adams–Moulton with fixed-point iteration, BDF with Newton) on one
  // interacting, tumbling pair over 600 s: the same states to the integration tolerance.
  const model::NCraftModel model({craft(600, {7, 7.5, 10}, {0.1, 0.1, 0.1}), craft(650, {8, 7, 11}, {0, 0, 0.1})});
  Eigen::VectorXd x0(32), u(12);
  x0 << craft_state({-7, 0, 0}, {0, -7e-3, 0}, {1e-3, -2e-3, 1e-3}, {3, -2, 30}),
      craft_state({6.5, 0, 0.5}, {0, 6.5e-3, 0}, {0, 1e-3, 1e-3}, {0, 0, -20});
  u << 2e4, 3e3, 0, 0, 0, 0, 1.8e4, 0, -2e3, 0, 0, 0;
  FormationSimulationOptions options;
  options.horizon_s = 600;  // they fall together and would meet near 1150 s
  options.output_interval_s = 60;
  options.integrator.relative_tolerance = 1e-11;
  const FormationSimulationResult bdf = simulate_formation(model, x0, u, options);
  options.integrator.method = Method::kAdams;
  const FormationSimulationResult adams = simulate_formation(model, x0, u, options);
  ASSERT_FALSE(bdf.solver_failed || adams.solver_failed) << bdf.solver_message << adams.solver_message;
  ASSERT_EQ(bdf.times_s.size(), adams.times_s.size());
  const Eigen::MatrixXd difference = bdf.states - adams.states;
  for (int i = 0; i < 2; ++i) {
    // Measured 4e-12 m, 9e-10 and 8e-10 rad/s: the rates carry a 0.4 rad/s nutation (wheel momentum over J) whose
    // phase error over ~250 rad dominates. The bars leave a margin of 5 to 25.
    EXPECT_LE(difference.middleRows(16 * i, 3).cwiseAbs().maxCoeff(), 1e-10);      // m, over ~10 m
    EXPECT_LE(difference.middleRows(16 * i + 6, 4).cwiseAbs().maxCoeff(), 1e-8);   // quaternion
    EXPECT_LE(difference.middleRows(16 * i + 10, 3).cwiseAbs().maxCoeff(), 5e-9);  // rad/s
  }
  // The dipoles did move the craft: the check compares a real interaction, not two coasting bodies.
  EXPECT_GT(
      (bdf.states.col(bdf.states.cols() - 1).segment<3>(0) - (x0.segment<3>(0) + 600.0 * x0.segment<3>(3))).norm(),
      0.1);
}

/// Two craft at rest on the x axis, d0 apart, with coaxial dipoles μ_a, μ_b along x (they attract).
struct CoaxialPair {
  double ma = 600, mb = 700, mu_a = 2e4, mu_b = 3e4, d0 = 12;
  model::NCraftModel model{{craft(ma, {7, 7, 10}, {0, 0, 0}), craft(mb, {8, 8, 11}, {0, 0, 0})}};
  Eigen::VectorXd x0 = initial_state(), u = inputs();

  Eigen::VectorXd initial_state() const {
    Eigen::VectorXd x(32);
    x << craft_state({-d0 / 2, 0, 0}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()),
        craft_state({d0 / 2, 0, 0}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    return x;
  }
  /// k = μ0/(4π) 2 μ_a μ_b of the coaxial interaction energy −k/d³ (J·m³), and the reduced mass (kg).
  double coupling() const { return 1e-7 * 2 * mu_a * mu_b; }
  double reduced_mass() const { return ma * mb / (ma + mb); }
  /// From ½ m_r ḋ² = k (1/d³ − 1/d0³): the fall from rest to contact takes √(m_r d0⁵ / (2k)) B(5/6, 1/2) / 3.
  double collision_time_s() const {
    return std::sqrt(reduced_mass() * std::pow(d0, 5) / (2 * coupling())) * std::beta(5.0 / 6.0, 0.5) / 3.0;
  }
  Eigen::VectorXd inputs() const {
    Eigen::VectorXd v = Eigen::VectorXd::Zero(12);
    v(0) = mu_a;
    v(6) = mu_b;
    return v;
  }
};

TEST(FormationSimulation, CoaxialPairFallsTogetherConservingItsEnergyInClosedForm) {
  // Two craft at rest on the x axis with coaxial dipoles along x attract. Along the flow, by momentum conservation
  // m_a v_a = −m_b v_b, and ½ m_a v_a² + ½ m_b v_b² − μ0/(4π) 2 μ_a μ_b / d³ stays constant (the closed-form
  // energy of two coaxial dipoles, written here independently of the library).
  const CoaxialPair pair;
  const auto& [ma, mb, mu_a, mu_b, d0, model, x0, u] = pair;
  FormationSimulationOptions options;
  options.horizon_s = 300;  // they would collide at 432 s (next test)
  options.output_interval_s = 20;
  const FormationSimulationResult r = simulate_formation(model, x0, u, options);
  ASSERT_FALSE(r.solver_failed) << r.solver_message;
  // The pair's fields, not the structured bindings: clang before 16 cannot capture a binding in a lambda.
  auto closed_form_energy = [&pair](const Eigen::VectorXd& x) {
    const double d = (x.segment<3>(16) - x.segment<3>(0)).norm();
    return 0.5 * pair.ma * x.segment<3>(3).squaredNorm() + 0.5 * pair.mb * x.segment<3>(19).squaredNorm() -
           1e-7 * 2 * pair.mu_a * pair.mu_b / (d * d * d);
  };
  const double E0 = closed_form_energy(x0);
  const Eigen::VectorXd x_end = r.states.rightCols<1>();
  const double moved_m = d0 - (x_end.segment<3>(16) - x_end.segment<3>(0)).norm();
  EXPECT_GT(moved_m, 0.5);  // they really fell toward each other
  // Bar: CVODE's error test bounds each step's weighted RMS error by 1, so each component's local error is within
  // √n (rtol |x_i| + atol_i). Through E that is at most √n rtol Σ |∂E/∂x_i| |x_i| = √n rtol (2 K + 3 |U|) (K the
  // kinetic energy, U ∝ 1/d³), largest at the end of the fall; the fall amplifies earlier errors, so they are
  // allowed to add up linearly over all S steps.
  const double final_d = (x_end.segment<3>(16) - x_end.segment<3>(0)).norm();
  const double u0 = 1e-7 * 2 * mu_a * mu_b / (d0 * d0 * d0), u_end = 1e-7 * 2 * mu_a * mu_b / std::pow(final_d, 3);
  const double sensitivity_J = 2 * (u_end - u0) + 3 * u_end;
  const double bar =
      static_cast<double>(r.statistics.steps) * std::sqrt(32.0) * options.integrator.relative_tolerance * sensitivity_J;
  for (Eigen::Index j = 0; j < r.states.cols(); ++j) {
    const Eigen::VectorXd x = r.states.col(j);
    EXPECT_LE(std::abs(closed_form_energy(x) - E0), bar);
    EXPECT_LE((ma * x.segment<3>(3) + mb * x.segment<3>(19)).norm(), 1e-12);
    EXPECT_NEAR(r.energy_J(j), closed_form_energy(x), 1e-12 * std::abs(E0));  // the library's energy: same physics
  }
  EXPECT_LE(r.energy_drift.max_change, bar);
}

TEST(FormationSimulation, ACollisionIsASolverFailureAtTheClosedFormCollisionTime) {
  // The same pair run past its collision. With k = μ0/(4π) 2 μ_a μ_b and the reduced mass m_r, energy gives
  // ½ m_r ḋ² = k (1/d³ − 1/d0³), so the fall from rest takes t_c = √(m_r d0⁵ / (2k)) ∫₀¹ s^{3/2} / √(1 − s³) ds,
  // and the integral is B(5/6, 1/2) / 3. The far-field force diverges there and CVODE must give up just before.
  // (The close-approach stop is switched off to let it get there.)
  const CoaxialPair pair;
  const auto& [ma, mb, mu_a, mu_b, d0, model, x0, u] = pair;
  const double collision_s = pair.collision_time_s();
  FormationSimulationOptions options;
  options.close_approach_m = 0.0;
  options.horizon_s = 1000;
  options.output_interval_s = 100;
  options.integrator.max_steps = 5000;
  FormationSimulationResult r;
  ASSERT_NO_THROW(r = simulate_formation(model, x0, u, options));
  EXPECT_TRUE(r.solver_failed);
  EXPECT_FALSE(r.solver_message.empty());
  EXPECT_LE(r.final_time_s, collision_s * (1 + 1e-9));
  EXPECT_GE(r.final_time_s, collision_s * (1 - 1e-3));
  EXPECT_EQ(r.times_s.back(), 400.0);  // the outputs before the collision are kept
}

TEST(FormationSimulation, ACloseApproachStopsTheRunInsideItsClosedFormBracket) {
  // With the default 1 m close approach the same fall stops as a result, not a failure. The closed form brackets the
  // time: it is before the collision t_c, and after t_c minus the rest of the fall, which takes at most
  // d_min / |ḋ(d_min)| because the craft only speed up below d_min, with ½ m_r ḋ² = k (1/d³ − 1/d0³).
  const CoaxialPair pair;
  const auto& [ma, mb, mu_a, mu_b, d0, model, x0, u] = pair;
  const double k = pair.coupling(), reduced_mass = pair.reduced_mass(), collision_s = pair.collision_time_s();
  FormationSimulationOptions options;
  options.horizon_s = 1000;
  options.output_interval_s = 100;
  const double d_min = options.close_approach_m;
  const double speed_at_d_min = std::sqrt(2 * k / reduced_mass * (1 / std::pow(d_min, 3) - 1 / std::pow(d0, 3)));
  const FormationSimulationResult r = simulate_formation(model, x0, u, options);
  ASSERT_FALSE(r.solver_failed) << r.solver_message;
  ASSERT_TRUE(r.close_approach.has_value());
  EXPECT_EQ(r.close_approach->craft_a, 0);
  EXPECT_EQ(r.close_approach->craft_b, 1);
  EXPECT_LT(r.close_approach->time_s, collision_s);
  EXPECT_GT(r.close_approach->time_s, collision_s - d_min / speed_at_d_min);
  EXPECT_EQ(r.times_s.back(), 400.0);  // the outputs before it are kept
  // A pair that starts within the close-approach distance is refused.
  options.close_approach_m = 20.0;
  EXPECT_THROW(simulate_formation(model, x0, u, options), std::invalid_argument);
}

TEST(FormationSimulation, SolverFailureIsReportedWithThePartialRun) {
  const model::NCraftModel model({craft(600, {7, 7, 10}, {0.1, 0.1, 0.1}), craft(600, {7, 7, 10}, {0.1, 0.1, 0.1})});
  Eigen::VectorXd x0(32), u = Eigen::VectorXd::Zero(12);
  x0 << craft_state({-8, 0, 0}, {0, -0.01, 0}, {1e-3, 0, 1e-3}, {5, 0, 30}),
      craft_state({8, 0, 0}, {0, 0.01, 0}, {0, 1e-3, 1e-3}, {0, 5, -30});
  u(0) = u(6) = 2e4;
  FormationSimulationOptions options;
  options.horizon_s = 1000;
  options.output_interval_s = 10;
  options.integrator.max_steps = 20;  // too few for the wheels' nutation at rtol 1e-10: CV_TOO_MUCH_WORK
  FormationSimulationResult r;
  ASSERT_NO_THROW(r = simulate_formation(model, x0, u, options));
  EXPECT_TRUE(r.solver_failed);
  EXPECT_EQ(r.solver_flag, "CV_TOO_MUCH_WORK");
  EXPECT_FALSE(r.solver_message.empty());
  EXPECT_LT(r.final_time_s, options.horizon_s);
  EXPECT_GE(r.times_s.size(), 1u);  // at least the initial state
  EXPECT_EQ(r.states.cols(), static_cast<Eigen::Index>(r.times_s.size()));
  EXPECT_EQ(r.energy_J.size(), static_cast<Eigen::Index>(r.times_s.size()));
}

TEST(FormationSimulation, MotorTorquesMarkTheLawsTheyBreak) {
  const model::NCraftModel model({craft(600, {7, 7, 10}, {0.0, 0.1, 0.1}), craft(600, {7, 7, 10}, {0.1, 0.1, 0.1})});
  Eigen::VectorXd x0(32);
  x0 << craft_state({-8, 0, 0}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()),
      craft_state({8, 0, 0}, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  FormationSimulationOptions options;
  options.horizon_s = 10;
  options.output_interval_s = 10;
  Eigen::VectorXd u = Eigen::VectorXd::Zero(12);
  u(6 + 4) = 1e-3;  // a momentum wheel: internal torque, does work
  FormationSimulationResult r = simulate_formation(model, x0, u, options);
  EXPECT_TRUE(r.expected.angular_momentum);
  EXPECT_FALSE(r.expected.energy);
  u(3) = 1e-3;  // the torque-source wheel: an external torque
  r = simulate_formation(model, x0, u, options);
  EXPECT_FALSE(r.expected.angular_momentum);
  EXPECT_TRUE(r.expected.linear_momentum);
}

TEST(FormationSimulation, RefusesBadSetUp) {
  const model::NCraftModel model({FreeCraftParameters{}, FreeCraftParameters{}});
  FormationSimulationOptions options;
  EXPECT_THROW(simulate_formation(model, Eigen::VectorXd::Zero(31), Eigen::VectorXd::Zero(12), options),
               std::invalid_argument);
  options.horizon_s = -1;
  EXPECT_THROW(simulate_formation(model, Eigen::VectorXd::Zero(32), Eigen::VectorXd::Zero(12), options),
               std::invalid_argument);
}

}  // namespace
}  // namespace emff::sim
