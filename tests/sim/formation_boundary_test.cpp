// The formation's stability boundary: the generic grid-and-bisection search against known thresholds,
// the expansion family against the paper's radial offset, and the pair's boundary against the paper's Sec. V.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "emff/ensemble/parallel_for.hpp"
#include "emff/sim/boundary_scan.hpp"
#include "support/formation_setup.hpp"

namespace emff::sim {
namespace {

using test_support::formation_plant;
using test_support::paper_craft_on_a_line;

/// How far along `direction` from the nominal the default bounds let a start go.
BoundReach reach_from_nominal(const ClosedLoopPlant& plant, const Eigen::VectorXd& direction) {
  return bound_reach(plant, plant.divergence_bounds({}), Eigen::VectorXd::Zero(plant.start_size()), direction);
}

VerdictClass pass_if(bool pass) { return pass ? VerdictClass::kPass : VerdictClass::kFail; }

TEST(VerdictScan, BracketsAKnownThresholdToThePrecision) {
  int calls = 0;
  const VerdictScan s = scan_verdicts({-50, 60, 2.5, 0.1}, [&](double p) {
    ++calls;
    return pass_if(p < 37.3);
  });
  ASSERT_EQ(s.transitions.size(), 1u);
  EXPECT_LE(s.transitions[0].below_percent, 37.3);
  EXPECT_GT(s.transitions[0].above_percent, 37.3);
  EXPECT_LE(s.transitions[0].above_percent - s.transitions[0].below_percent, 0.1);
  ASSERT_TRUE(s.critical_offset_percent);
  EXPECT_NEAR(*s.critical_offset_percent, 37.3, 0.1);
  EXPECT_EQ(static_cast<int>(s.offsets_percent.size()), calls);  // each offset run once
  EXPECT_FALSE(s.nothing_fails);
  EXPECT_EQ(s.unresolved, 0);
}

TEST(VerdictScan, FindsEveryChangeOfAConvergeDivergeConvergePattern) {
  const VerdictScan s = scan_verdicts({0, 80, 5, 0.25}, [](double p) { return pass_if(p < 21.0 || p > 48.0); });
  ASSERT_EQ(s.transitions.size(), 2u);
  EXPECT_NEAR(s.transitions[0].at_percent(), 21.0, 0.25);
  EXPECT_EQ(s.transitions[0].below, VerdictClass::kPass);
  EXPECT_NEAR(s.transitions[1].at_percent(), 48.0, 0.25);
  EXPECT_EQ(s.transitions[1].above, VerdictClass::kPass);
  EXPECT_NEAR(*s.critical_offset_percent, 21.0, 0.25);
}

TEST(VerdictScan, AFailureAtZeroOrAtTheLowEndIsSaidSo) {
  const VerdictScan at_zero = scan_verdicts({-10, 10, 2.5, 0.5}, [](double p) { return pass_if(p < -1.0); });
  EXPECT_EQ(at_zero.critical_offset_percent, 0.0);
  const VerdictScan above = scan_verdicts({5, 10, 2.5, 0.5}, [](double) { return VerdictClass::kFail; });
  EXPECT_TRUE(above.fails_at_low_end);
  EXPECT_FALSE(above.critical_offset_percent);
  EXPECT_THROW(scan_verdicts({10, 5, 2.5, 0.5}, [](double) { return VerdictClass::kPass; }), std::invalid_argument);
  EXPECT_THROW(scan_verdicts({0, 5, 0, 0.5}, [](double) { return VerdictClass::kPass; }), std::invalid_argument);
}

// Batches may run in any order and on any thread: the trials, and so the result, are those of one after another.
TEST(VerdictScan, ABatchRunnerGivesTheSameTrialsAsOneAfterAnother) {
  auto classify = [](double p) { return pass_if(p < 21.0 || (p > 33.3 && p < 48.0)); };
  const VerdictScan serial = scan_verdicts({-20, 80, 5, 0.25}, classify);
  int batches = 0;
  const TaskRunner backwards = [&batches](std::size_t count, const std::function<void(std::size_t)>& task) {
    ++batches;
    for (std::size_t k = count; k-- > 0;) task(k);
  };
  const VerdictScan batched = scan_verdicts({-20, 80, 5, 0.25}, classify, backwards);
  EXPECT_EQ(batched.offsets_percent, serial.offsets_percent);
  EXPECT_EQ(batched.classes, serial.classes);
  ASSERT_EQ(batched.transitions.size(), serial.transitions.size());
  for (std::size_t i = 0; i < serial.transitions.size(); ++i) {
    EXPECT_EQ(batched.transitions[i].below_percent, serial.transitions[i].below_percent);
    EXPECT_EQ(batched.transitions[i].above_percent, serial.transitions[i].above_percent);
  }
  EXPECT_EQ(batched.critical_offset_percent, serial.critical_offset_percent);
  // The grid, then one batch per round of bisection: 5 % to 0.25 % is five halvings, for all three brackets at once.
  EXPECT_EQ(batches, 1 + 5);
}

TEST(FormationBoundary, TwoThreadsGiveTheSameTrialsAsOne) {
  const auto f =
      formation_plant(paper_craft_on_a_line(2, 15.0), test_support::paper_weights_per_craft(2, 7.5), "reasonable");
  RunOptions o;
  o.horizon_s = 1800;
  BoundaryScanOptions scan;
  scan.low_percent = 20;
  scan.high_percent = 40;
  scan.grid_step_percent = 10;
  scan.precision_percent = 5;
  const BoundaryScan serial = scan_boundary(f, o, scan);
  scan.run_tasks = ensemble::task_runner(2);
  const BoundaryScan threaded = scan_boundary(f, o, scan);
  ASSERT_EQ(threaded.trials.size(), serial.trials.size());
  for (std::size_t i = 0; i < serial.trials.size(); ++i) {
    EXPECT_EQ(threaded.trials[i].offset_percent, serial.trials[i].offset_percent);
    EXPECT_EQ(threaded.trials[i].verdict, serial.trials[i].verdict);
    EXPECT_EQ(threaded.trials[i].steps, serial.trials[i].steps);
    EXPECT_EQ(threaded.trials[i].final_scaled_deviation, serial.trials[i].final_scaled_deviation);
  }
  EXPECT_EQ(threaded.critical_offset_percent, serial.critical_offset_percent);
}

TEST(FormationExpansion, IsThePapersRadialOffsetForThePairAndReachesItsBound) {
  const auto f =
      formation_plant(paper_craft_on_a_line(2, 15.0), test_support::paper_weights_per_craft(2, 7.5), "expensive");
  const Eigen::VectorXd z = f.expansion(10.0);
  // Each craft 10 % of r0 = 0.75 m outward along its own place (x), nothing else.
  EXPECT_NEAR(z(f.design().chart.craft_offset(0)), -0.75, 1e-12);
  EXPECT_NEAR(z(f.design().chart.craft_offset(1)), 0.75, 1e-12);
  EXPECT_NEAR(z.norm(), 0.75 * std::sqrt(2.0), 1e-12);
  // An expansion by p % multiplies the craft's distance by 1 + p/100: it meets the escape bound (1 + 3) d0 at 300 %
  // and the collision bound (1 − 0.9) d0 at −90 %, as the pair's scan meets r = 4 r0 and r = 0.1 r0.
  const BoundReach reach = reach_from_nominal(f, f.expansion(1.0));
  EXPECT_NEAR(reach.positive, 300.0, 1e-9);
  EXPECT_EQ(reach.positive_bound, "sc1-sc2");
  EXPECT_NEAR(reach.negative, 90.0, 1e-9);
  EXPECT_EQ(reach.negative_bound, "sc1-sc2");

  // Three craft 10 m apart: every distance scales alike, so the same reach; moving one end craft alone toward the
  // centre, it meets the centre craft (10 m away) at 9 m, the collision bound 1 m.
  const auto three =
      formation_plant(paper_craft_on_a_line(3, 10.0), test_support::paper_weights_per_craft(3, 10.0), "reasonable");
  const BoundReach three_reach = reach_from_nominal(three, three.expansion(1.0));
  EXPECT_NEAR(three_reach.positive, 300.0, 1e-9);
  EXPECT_NEAR(three_reach.negative, 90.0, 1e-9);
  Eigen::VectorXd one_end = Eigen::VectorXd::Zero(three.design().chart.size());
  const Eigen::VectorXd unit_expansion = three.expansion(10.0);  // the end craft 1 m out each
  one_end.segment<3>(three.design().chart.craft_offset(0)) =
      unit_expansion.segment<3>(three.design().chart.craft_offset(0)).normalized();
  EXPECT_NEAR(reach_from_nominal(three, one_end).negative, 9.0, 1e-9);
  // A move of the centre of mass alone is not seen by any bound.
  Eigen::VectorXd drift = Eigen::VectorXd::Zero(three.design().chart.size());
  for (int i = 0; i < 3; ++i) drift(three.design().chart.craft_offset(i) + 2) = 1.0;
  EXPECT_TRUE(std::isinf(reach_from_nominal(three, drift).positive));
}

TEST(FormationBoundary, RefusesWhatItCannotScan) {
  const auto f =
      formation_plant(paper_craft_on_a_line(2, 15.0), test_support::paper_weights_per_craft(2, 7.5), "expensive");
  BoundaryScanOptions scan;
  scan.start = f.expansion(5.0);
  EXPECT_THROW((void)scan_boundary(f, {}, scan), std::invalid_argument);  // expansion takes no start
  scan.direction = ScanDirection::kScaledStart;
  scan.start.setZero();
  EXPECT_THROW((void)scan_boundary(f, {}, scan), std::invalid_argument);  // nothing to scale
  scan.direction = ScanDirection::kExpansion;
  scan.start.resize(0);
  scan.high_percent = 300.0;  // at the escape bound
  EXPECT_THROW((void)scan_boundary(f, {}, scan), std::invalid_argument);
  RunOptions with_start;
  with_start.start = f.expansion(5.0);
  scan.high_percent.reset();
  EXPECT_THROW((void)scan_boundary(f, with_start, scan), std::invalid_argument);  // the scan sets it
}

// The paper's Sec. V through the N-craft path: at the expensive level the pair converges from 35 % and not from 40 %.
// Two hours suffice to tell them apart (the designed loop's slowest mode is −2.3e-3 1/s; at 40 % the RW-3s have given
// up their momentum and the loop where the run ends is unstable), and a 10 h failing run takes 2 million steps.
TEST(FormationBoundary, ThePairThroughTheNCraftPathConvergesFrom35PercentAndNotFrom40) {
  const auto f =
      formation_plant(paper_craft_on_a_line(2, 15.0), test_support::paper_weights_per_craft(2, 7.5), "expensive");
  RunOptions o;
  o.horizon_s = 7200;
  BoundaryScanOptions scan;
  scan.low_percent = 35;
  scan.high_percent = 40;
  scan.grid_step_percent = 5;
  scan.precision_percent = 5;
  const BoundaryScan b = scan_boundary(f, o, scan);
  ASSERT_EQ(b.trials.size(), 2u);
  EXPECT_EQ(b.trials[0].verdict, Verdict::kConverged);
  // From 40 % the loop does not come back: the out-of-plane rates grow (+0.012 1/s where the stiffening is lost) into
  // a large bounded oscillation. Where that oscillation stands at 2 h decides whether the loop linearized there is
  // unstable ("unstable_equilibrium", a failure) or not ("not_settled"): a rounding-level change of the trim moves it
  // from one to the other, so either is accepted; a failure makes 37.5 % the critical offset.
  EXPECT_NE(b.trials[1].verdict_class(), VerdictClass::kPass) << to_string(b.trials[1].verdict);
  if (b.trials[1].verdict_class() == VerdictClass::kFail) {
    ASSERT_TRUE(b.critical_offset_percent);
    EXPECT_DOUBLE_EQ(*b.critical_offset_percent, 37.5);
  }
  EXPECT_GT(b.trials[1].final_scaled_deviation, 100 * b.trials[0].final_scaled_deviation);
  EXPECT_NEAR(b.reach_percent, 300.0, 1e-9);  // the escape bound, (1 + 3) × the nominal distance
}

// Scaling the start: 100 % of a start is that start's own run.
TEST(FormationBoundary, AScaledStartAtOneHundredPercentIsThatStartsRun) {
  const auto f =
      formation_plant(paper_craft_on_a_line(2, 15.0), test_support::paper_weights_per_craft(2, 7.5), "reasonable");
  RunOptions o;
  o.horizon_s = 1800;
  Eigen::VectorXd start = f.expansion(20.0);
  start(f.design().chart.craft_offset(0) + 6) = 0.02;  // and an attitude error
  BoundaryScanOptions scan;
  scan.direction = ScanDirection::kScaledStart;
  scan.start = start;
  scan.low_percent = 50;
  scan.high_percent = 100;
  scan.grid_step_percent = 50;
  scan.precision_percent = 50;
  const BoundaryScan b = scan_boundary(f, o, scan);
  ASSERT_EQ(b.trials.size(), 2u);
  RunOptions direct = o;
  direct.start = start;
  direct.linear = false;
  const RunResult r = run_closed_loop(f, direct);
  EXPECT_EQ(b.trials[1].verdict, r.outcome.verdict);
  EXPECT_EQ(b.trials[1].steps, r.statistics.steps);
  EXPECT_DOUBLE_EQ(b.trials[1].final_scaled_deviation, r.outcome.final_scaled_deviation);
}

}  // namespace
}  // namespace emff::sim
