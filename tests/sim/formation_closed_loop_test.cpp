// The N-craft closed loop: the nonlinear inertial model under the formation LQR, against the linear loop,
// the conservation laws and the verdicts.
#include <gtest/gtest.h>

#include <algorithm>

#include "emff/sim/closed_loop_run.hpp"
#include "support/formation_setup.hpp"

namespace emff::sim {
namespace {

using test_support::formation_plant;
using test_support::paper_craft_on_a_line;

/// A deviation of craft `index`'s radial position, and small attitude errors on every craft.
Eigen::VectorXd radial_and_attitude_start(const model::RotatingFrameChart& chart, double radial_m,
                                          double attitude_rad) {
  Eigen::VectorXd z = Eigen::VectorXd::Zero(chart.size());
  z(chart.craft_offset(0)) = -radial_m;  // the first craft outward (it sits on −x)
  for (int i = 0; i < chart.model().craft_count(); ++i) {
    z(chart.craft_offset(i) + 6) = attitude_rad * (i + 1);
    z(chart.craft_offset(i) + 8) = -0.5 * attitude_rad;
  }
  return z;
}

/// The pair's weights on three craft 15 m apart, and the centre craft's RW-3 made 10⁴ times cheaper: the paper's own
/// remedy ("increase the actuator capability of RW-3"). The centre craft stores almost no momentum (its share is
/// J3 Ω alone), so nothing stiffens its yaw but its RW-3.
control::FormationLqrWeights three_craft_weights(double centre_rw3_weight) {
  auto w = test_support::paper_weights_per_craft(3, 15.0);
  w.craft[1].motor_torque_per_N2m2.z() = centre_rw3_weight;
  return w;
}

TEST(FormationClosedLoop, ThreeCraftConvergeAndTheMomentumBudgetCloses) {
  const auto f = formation_plant(paper_craft_on_a_line(3, 15.0), three_craft_weights(3e-4), "reasonable");
  // Internal forces and the momentum wheels' motors conserve H; the torque-source wheels (RW-1/2) are the only
  // external torques. H_end − H_start − ∫ external is the integration error, so it must shrink with rtol.
  std::vector<double> residual;
  for (double rtol : {1e-9, 1e-11}) {
    RunOptions o;
    o.start = radial_and_attitude_start(f.design().chart, 1.5, 0.01);
    o.horizon_s = 3600;
    o.integrator.relative_tolerance = rtol;
    const RunResult r = run_closed_loop(f, o);
    ASSERT_FALSE(r.outcome.solver_failed()) << r.outcome.solver_message;
    const AngularMomentumBudget& m = r.angular_momentum;
    // The torque sources moved H by far more than the error (RW-1/2 worked), and the budget closes.
    EXPECT_GT(m.external_impulse_Nms.norm(), 1e4 * m.residual_Nms);
    EXPECT_LE(m.residual_Nms, static_cast<double>(r.statistics.steps) * rtol * m.scale_Nms);
    ASSERT_TRUE(r.linear_momentum.has_value());
    EXPECT_LE(r.linear_momentum->change_Ns, 1e-12 * r.linear_momentum->scale_Ns);
    residual.push_back(m.residual_Nms);
  }
  EXPECT_LT(residual[1], 0.1 * residual[0]);

  RunOptions o;
  // 2 h from a radial offset alone: the slowest designed mode (−5.0e-3 1/s) has decayed by e^-36. Longer runs spend
  // their steps on the outer craft's 17 rad/s nutation (60,000 to 110,000 steps for 10 h, depending on rounding).
  o.start = radial_and_attitude_start(f.design().chart, 1.0, 0.0);
  o.horizon_s = 7200;
  const RunResult r = run_closed_loop(f, o);
  EXPECT_EQ(r.outcome.verdict, Verdict::kConverged);
  ASSERT_TRUE(r.final_equilibrium.has_value());
  EXPECT_TRUE(r.final_equilibrium->stable);
  EXPECT_LE(r.outcome.final_scaled_deviation, 1e-3 * r.outcome.initial_scaled_deviation);
}

TEST(FormationClosedLoop, WithThePairsWeightsTheCentreCraftsYawDiverges) {
  // The pair's weights unchanged: from the same start the centre craft's yaw runs away within minutes (its body rate
  // is the first beyond the 1 rad/s limit), and the verdict names the bound it crossed (a root of CVODE, not a
  // sample) as a runaway.
  const auto f = formation_plant(paper_craft_on_a_line(3, 15.0), three_craft_weights(3.0), "reasonable");
  RunOptions o;
  o.start = radial_and_attitude_start(f.design().chart, 1.5, 0.01);
  const RunResult r = run_closed_loop(f, o);
  EXPECT_EQ(r.outcome.verdict, Verdict::kDiverged);
  ASSERT_TRUE(r.outcome.cause.has_value());
  EXPECT_EQ(r.outcome.cause->kind, CauseKind::kRunaway);
  EXPECT_NE(r.outcome.first_failing_bound.find(".body_rate"), std::string::npos) << r.outcome.first_failing_bound;
  ASSERT_FALSE(r.limits_exceeded.empty());
  const auto first =
      std::min_element(r.limits_exceeded.begin(), r.limits_exceeded.end(),
                       [](const LimitExceeded& a, const LimitExceeded& b) { return a.first_s < b.first_s; });
  EXPECT_EQ(first->bound, "sc2.body_rate");
  ASSERT_TRUE(r.outcome.diverged_at_s.has_value());
  EXPECT_LT(*r.outcome.diverged_at_s, 600.0);
  EXPECT_EQ(r.final_time_s, *r.outcome.diverged_at_s);
}

TEST(FormationClosedLoop, NonlinearMinusLinearIsSecondOrder) {
  // Both loops share the linearization, so their difference is O(ε²): doubling the start quadruples it.
  const auto f = formation_plant(paper_craft_on_a_line(3, 15.0), three_craft_weights(3e-4), "reasonable");
  std::vector<double> difference;
  for (double epsilon : {0.01, 0.02}) {
    RunOptions o;
    o.start = radial_and_attitude_start(f.design().chart, epsilon, 1e-3 * epsilon);
    o.perturbation.size = 0.0;
    o.horizon_s = 3600;
    o.integrator.relative_tolerance = 1e-12;
    const RunResult r = run_closed_loop(f, o);
    ASSERT_FALSE(r.outcome.solver_failed());
    difference.push_back(r.max_nonlinear_minus_linear);
  }
  const double ratio = difference[1] / difference[0];
  EXPECT_GT(ratio, 3.6) << difference[0] << " " << difference[1];
  EXPECT_LT(ratio, 4.4) << difference[0] << " " << difference[1];
}

TEST(FormationClosedLoop, RefusesAStartOutsideTheBounds) {
  const auto f =
      formation_plant(paper_craft_on_a_line(2, 15.0), test_support::paper_weights_per_craft(2, 7.5), "reasonable");
  RunOptions o;
  // The craft 15 m apart: 46 m outward puts them 61 m apart, beyond the escape bound (1 + 3) × 15 m = 60 m; 14 m
  // inward 1 m apart, inside the collision bound (1 − 0.9) × 15 m = 1.5 m.
  o.start = radial_and_attitude_start(f.design().chart, 46.0, 0.0);
  EXPECT_THROW((void)run_closed_loop(f, o), std::invalid_argument);
  o.start = radial_and_attitude_start(f.design().chart, 44.0, 0.0);
  EXPECT_NO_THROW((void)require_inside_bounds(f, f.divergence_bounds({}), o.start));
  o.start = radial_and_attitude_start(f.design().chart, -14.0, 0.0);
  EXPECT_THROW((void)run_closed_loop(f, o), std::invalid_argument);
  o.start.resize(3);
  EXPECT_THROW((void)run_closed_loop(f, o), std::invalid_argument);
}

}  // namespace
}  // namespace emff::sim
