// Verdicts that mean what they say (docs/simulation.md, "Verdicts" and "Causes"): a bound crossed for milliseconds
// is reported, not called a divergence; a runaway is one whatever its bound; the default scan covers the range the
// collision and escape bounds allow; and every failure names its cause. Each claim is checked against a second route:
// the same run with its bound moved far away, a bisection by separate runs, the same start without the limit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "emff/sim/boundary_scan.hpp"
#include "emff/sim/closed_loop_run.hpp"
#include "emff/sim/initial_deviation.hpp"
#include "emff/sim/pair_plant.hpp"
#include "support/paper_design.hpp"

namespace emff::sim {
namespace {

using test_support::PaperDesign;

RunOptions from_offset(const PairPlant& plant, double percent) {
  RunOptions o;
  o.start = plant.expansion(percent);
  o.linear = false;
  return o;
}

const LimitExceeded* exceeded(const RunResult& r, const std::string& bound) {
  const auto it = std::find_if(r.limits_exceeded.begin(), r.limits_exceeded.end(),
                               [&](const LimitExceeded& e) { return e.bound == bound; });
  return it == r.limits_exceeded.end() ? nullptr : &*it;
}

TEST(Verdicts, ATransientAboveTheRateLimitIsFollowedAndComesBackAsWithTheBoundFarAway) {
  // −60 %: the yaw rates spike above 1 rad/s for milliseconds while the attitudes stay small, then the loop converges.
  const PaperDesign p;
  const PairPlant plant(p.model, p.lin, p.gain);
  const RunResult r = run_closed_loop(plant, from_offset(plant, -60.0));
  EXPECT_EQ(r.outcome.verdict, Verdict::kConverged);
  const LimitExceeded* yaw = exceeded(r, "alpha3_dot");
  ASSERT_NE(yaw, nullptr) << "the transient passes the 1 rad/s limit";
  EXPECT_GT(yaw->peak.value, 1.0);
  EXPECT_LT(yaw->peak.value, 10.0);
  EXPECT_LT(yaw->first_s, 0.1);
  EXPECT_GT(yaw->duration_s, 0.0);
  EXPECT_LT(yaw->duration_s, 0.1) << "milliseconds, not a runaway";
  EXPECT_FALSE(yaw->beyond_at_end);
  EXPECT_LE(yaw->first_s, yaw->peak.time_s);

  // The same run with the runaway bound and the limits a hundred times farther: the same trajectory.
  RunOptions far = from_offset(plant, -60.0);
  far.bounds.rate_per_s = 1e4;
  far.limits.rate_per_s = 1e4;
  const RunResult f = run_closed_loop(plant, far);
  EXPECT_EQ(f.outcome.verdict, Verdict::kConverged);
  EXPECT_TRUE(f.limits_exceeded.empty());
  EXPECT_NEAR(f.final_time_s, r.final_time_s, 0.0);
  EXPECT_LT(plant.scaled_deviation(Eigen::VectorXd(f.final_deviation - r.final_deviation)), 1e-9);
  // The peak the limit reported is the run's own peak of that deviation.
  const auto row =
      static_cast<std::size_t>(std::find(plant.deviation_names().begin(), plant.deviation_names().end(), "alpha3_dot") -
                               plant.deviation_names().begin());
  EXPECT_NEAR(yaw->peak.value, f.peaks.deviations[row].value, 1e-9 * yaw->peak.value);
}

TEST(Verdicts, ARunawayIsARunawayWithItsBoundFarAway) {
  // +35 %: the reasonable design's yaw rates blow up in finite time (docs/simulation.md); a bound 100 times higher
  // is crossed a fraction of a second later, so the bound does not make the verdict.
  const PaperDesign p;
  const PairPlant plant(p.model, p.lin, p.gain);
  const RunResult r = run_closed_loop(plant, from_offset(plant, 35.0));
  ASSERT_EQ(r.outcome.verdict, Verdict::kDiverged);
  ASSERT_TRUE(r.outcome.cause);
  EXPECT_EQ(r.outcome.cause->kind, CauseKind::kRunaway);
  EXPECT_TRUE(r.outcome.first_failing_bound == "alpha3_dot" || r.outcome.first_failing_bound == "beta3_dot")
      << r.outcome.first_failing_bound;
  RunOptions far = from_offset(plant, 35.0);
  far.bounds.rate_per_s = 1e4;
  const RunResult f = run_closed_loop(plant, far);
  ASSERT_EQ(f.outcome.verdict, Verdict::kDiverged) << to_string(f.outcome.verdict);
  EXPECT_EQ(f.outcome.cause->kind, CauseKind::kRunaway);
  EXPECT_GT(*f.outcome.diverged_at_s, *r.outcome.diverged_at_s);
  EXPECT_LT(*f.outcome.diverged_at_s - *r.outcome.diverged_at_s, 0.1);
  // And the 1 rad/s limit was crossed tens of milliseconds before the 100 rad/s bound: where the older rule stopped.
  const LimitExceeded* yaw = exceeded(r, r.outcome.first_failing_bound);
  ASSERT_NE(yaw, nullptr);
  EXPECT_TRUE(yaw->beyond_at_end);
  EXPECT_LT(*r.outcome.diverged_at_s - yaw->first_s, 0.1);
}

TEST(Verdicts, ALimitMadeACriterionFailsTheRunWhereItIsFirstCrossed) {
  const PaperDesign p;
  const PairPlant plant(p.model, p.lin, p.gain);
  const RunResult reported = run_closed_loop(plant, from_offset(plant, -60.0));
  RunOptions strict = from_offset(plant, -60.0);
  strict.limits.fail_on_rate = true;
  const RunResult r = run_closed_loop(plant, strict);
  ASSERT_EQ(r.outcome.verdict, Verdict::kLimitExceeded);
  EXPECT_EQ(classify(r.outcome.verdict), VerdictClass::kFail);
  ASSERT_TRUE(r.outcome.cause);
  EXPECT_EQ(r.outcome.cause->kind, CauseKind::kCriterion);
  EXPECT_EQ(r.outcome.cause->criterion, "rate_per_s");
  // The root is where the dense output first saw the limit crossed, to the sample spacing (a quarter step).
  const LimitExceeded* yaw = exceeded(reported, r.outcome.first_failing_bound);
  ASSERT_NE(yaw, nullptr) << r.outcome.first_failing_bound;
  EXPECT_LE(*r.outcome.diverged_at_s, yaw->first_s + 1e-12);
  EXPECT_GT(*r.outcome.diverged_at_s, 0.5 * yaw->first_s);
}

TEST(Verdicts, TheCollisionBoundIsALowerRootOnR) {
  // g = r² − ((1 − 0.9) r0)² for the collision, after one upper root per deviation: negative inside 0.1 r0.
  const PaperDesign p;
  const PairPlant plant(p.model, p.lin, p.gain);
  const std::vector<DivergenceBound> bounds = plant.divergence_bounds({});
  OdeSystem system = closed_loop_system_with_bounds(plant, bounds);
  const auto collision = static_cast<Eigen::Index>(bounds.size());
  ASSERT_EQ(system.root_count, collision + 1);
  const double r0 = p.lin.trim.radius_m;
  Eigen::VectorXd g(system.root_count);
  for (const double r : {0.5 * r0, 0.05 * r0, 3.5 * r0, 4.5 * r0}) {
    const Eigen::VectorXd x = plant.initial_state(InitialDeviation::radial(r - r0).values);
    system.roots(0.0, x, g);
    EXPECT_NEAR(g(collision), r * r - 0.01 * r0 * r0, 1e-9 * r0 * r0) << r;
    EXPECT_NEAR(g(model::kR), 16.0 * r0 * r0 - r * r, 1e-9 * r0 * r0) << r;  // the escape bound, 4 r0
  }
}

TEST(Verdicts, TheDefaultScanFindsTheCheapDesignsEdgeThatABisectionOfLongRunsFinds) {
  // The cheap design recovers from every outward offset up to 89.5 % (the scan's old end) but not beyond 92 %.
  const PaperDesign p("cheap");
  const PairPlant plant(p.model, p.lin, p.gain);
  BoundaryScanOptions scan;
  const BoundaryScan b = scan_boundary(plant, RunOptions{}, scan);
  EXPECT_NEAR(b.high_percent, 299.5, 1e-9) << "the escape bound (r = 4 r0) less half a per cent";
  EXPECT_NEAR(b.low_percent, -89.5, 1e-9);
  ASSERT_TRUE(b.critical_offset_percent);
  // A bisection of separate 20 h runs between 90 % (converges) and 95 % (fails), to 0.05 %.
  double pass = 90.0, fail = 95.0;
  auto fails = [&](double percent) {
    RunOptions o = from_offset(plant, percent);
    o.horizon_s = 72000.0;
    return classify(run_closed_loop(plant, o).outcome.verdict) == VerdictClass::kFail;
  };
  ASSERT_FALSE(fails(pass));
  ASSERT_TRUE(fails(fail));
  while (fail - pass > 0.05) {
    const double mid = 0.5 * (pass + fail);
    (fails(mid) ? fail : pass) = mid;
  }
  EXPECT_NEAR(*b.critical_offset_percent, 0.5 * (pass + fail), 0.5 * scan.precision_percent + 0.05);
  ASSERT_TRUE(b.critical_failure);
  ASSERT_TRUE(b.critical_failure->cause);
  EXPECT_EQ(b.critical_failure->cause->kind, CauseKind::kRunaway);
  EXPECT_LT(*b.critical_failure->diverged_at_s, 60.0) << "a transient, about 11 s in";
}

/// The same start on the reasonable design with `limits` and with ideal actuators: the counterfactual by which a
/// saturation cause is checked.
struct LimitedAndIdeal {
  RunResult limited, ideal;
};
LimitedAndIdeal limited_and_ideal(const ActuatorLimits& limits, double percent) {
  const PaperDesign p;
  const PairPlant limited(p.model, p.lin, p.gain, limits);
  const PairPlant ideal(p.model, p.lin, p.gain);
  return {run_closed_loop(limited, from_offset(limited, percent)), run_closed_loop(ideal, from_offset(ideal, percent))};
}

TEST(Verdicts, ASaturatedFailureNamesTheActuatorAndConvergesWithoutTheLimit) {
  // 20 % converges with ideal coils (the reasonable design fails from 30.5 %); with coils limited to 3e4 A·m² the
  // radial coil mu_A1 is held at its limit and the loop runs away. The cause names the coil, and the same start
  // without the limit converges.
  ActuatorLimits limits;
  limits.dipole_Am2 = 3e4;
  const LimitedAndIdeal runs = limited_and_ideal(limits, 20.0);
  const RunResult& r = runs.limited;
  ASSERT_EQ(classify(r.outcome.verdict), VerdictClass::kFail) << to_string(r.outcome.verdict);
  ASSERT_TRUE(r.outcome.cause);
  const FailureCause& cause = *r.outcome.cause;
  EXPECT_EQ(cause.kind, CauseKind::kSaturation);
  ASSERT_TRUE(cause.then);
  EXPECT_EQ(*cause.then, CauseKind::kRunaway);
  const auto use = std::find_if(r.limit_use.begin(), r.limit_use.end(),
                                [&](const LimitUse& u) { return u.actuator == cause.actuator; });
  ASSERT_NE(use, r.limit_use.end()) << cause.actuator;
  EXPECT_EQ(cause.actuator.rfind("mu_", 0), 0u) << cause.actuator;
  EXPECT_GT(cause.saturated_s, 0.0);
  EXPECT_EQ(cause.saturated_s, use->time_beyond_s);
  for (const LimitUse& u : r.limit_use) EXPECT_LE(u.time_beyond_s, cause.saturated_s) << u.actuator;
  EXPECT_EQ(runs.ideal.outcome.verdict, Verdict::kConverged);
}

TEST(Verdicts, ASaturationOnlyInARunawaysLastMomentsIsNotItsCause) {
  // RW-3 motors limited to 0.5 N·m: the 31 % run's demand stays below it until the yaw blow-up's last 66 ms, and the
  // same start fails without the limit, so the cause is the runaway, not the motor.
  ActuatorLimits limits;
  limits.torque_Nm = 0.5;
  const LimitedAndIdeal runs = limited_and_ideal(limits, 31.0);
  const RunResult& r = runs.limited;
  ASSERT_EQ(r.outcome.verdict, Verdict::kDiverged);
  ASSERT_TRUE(r.outcome.cause);
  EXPECT_EQ(r.outcome.cause->kind, CauseKind::kRunaway);
  const auto motor =
      std::find_if(r.limit_use.begin(), r.limit_use.end(), [](const LimitUse& u) { return u.actuator == "T_Am3"; });
  ASSERT_NE(motor, r.limit_use.end());
  ASSERT_TRUE(motor->first_beyond_s) << "the motor does saturate, in the blow-up";
  EXPECT_LT(*r.outcome.diverged_at_s - *motor->first_beyond_s, 1.0);
  EXPECT_EQ(runs.ideal.outcome.verdict, Verdict::kDiverged);
}

}  // namespace
}  // namespace emff::sim
