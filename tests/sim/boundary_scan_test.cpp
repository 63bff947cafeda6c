// The boundary scan: every change of verdict over the offset range is found and bracketed, the critical offset keeps
// its meaning, "nothing fails" is said, unresolved trials do not end the search, and away from the transition the
// final-equilibrium prediction and the simulated verdict agree.
#include "emff/sim/boundary_scan.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "emff/sim/pair_plant.hpp"
#include "support/paper_design.hpp"

namespace emff::sim {
namespace {

using test_support::PaperDesign;

BoundaryScanOptions range(double low, double high, double step, double precision = 0.5) {
  BoundaryScanOptions scan;
  scan.low_percent = low;
  scan.high_percent = high;
  scan.grid_step_percent = step;
  scan.precision_percent = precision;
  return scan;
}

/// Each transition is bracketed to the precision by two trials that carry exactly the classes it names.
void expect_consistent(const BoundaryScan& scan) {
  for (const BoundaryTransition& t : scan.transitions) {
    EXPECT_LE(t.above_percent - t.below_percent, scan.precision_percent + 1e-12);
    EXPECT_NE(t.below, t.above);
    int found = 0;
    for (const BoundaryTrial& trial : scan.trials) {
      if (trial.offset_percent == t.below_percent) found += trial.verdict_class() == t.below;
      if (trial.offset_percent == t.above_percent) found += trial.verdict_class() == t.above;
    }
    EXPECT_EQ(found, 2) << "transition at " << t.at_percent();
  }
  // Between neighbouring trials the class changes only inside a reported transition.
  for (std::size_t i = 1; i < scan.trials.size(); ++i) {
    if (scan.trials[i - 1].verdict_class() == scan.trials[i].verdict_class()) continue;
    bool reported = false;
    for (const BoundaryTransition& t : scan.transitions) {
      reported = reported || (t.below_percent == scan.trials[i - 1].offset_percent &&
                              t.above_percent == scan.trials[i].offset_percent);
    }
    EXPECT_TRUE(reported) << scan.trials[i - 1].offset_percent << " -> " << scan.trials[i].offset_percent;
  }
}

TEST(StabilityBoundary, FindsTheEquilibriumBoundaryThatTheSymmetricRunsHide) {
  // The expensive design: the prediction (final RW-3 momentum from conservation, stability of A(h) − BK) says where
  // it must fail. Without any perturbation the symmetric runs converge in their subspace beyond that offset; the
  // verdict still fails them, on the spectrum of the equilibrium they settle on.
  const PaperDesign p("expensive");
  const PairPlant loop(p.model, p.lin, p.gain);
  RunOptions o;
  o.perturbation.size = 0.0;
  const BoundaryScanOptions scan = range(0.0, 60.0, 5.0, 0.25);
  const BoundaryScan b = scan_boundary(loop, o, scan);
  expect_consistent(b);
  ASSERT_TRUE(b.prediction.has_value());
  ASSERT_TRUE(b.prediction->first_unstable_outward_percent.has_value());
  const double predicted = *b.prediction->first_unstable_outward_percent;
  ASSERT_TRUE(b.critical_offset_percent.has_value());
  EXPECT_NEAR(*b.critical_offset_percent, predicted, scan.precision_percent);
  ASSERT_TRUE(b.critical_failure.has_value());
  EXPECT_EQ(b.critical_failure->verdict, Verdict::kUnstableEquilibrium);
  EXPECT_FALSE(b.critical_failure->unstable_mode_dofs.empty());
  for (const BoundaryTrial& t : b.trials) {
    if (t.offset_percent > predicted + scan.precision_percent) {
      EXPECT_EQ(t.verdict_class(), VerdictClass::kFail) << t.offset_percent;
    }
  }
}

TEST(StabilityBoundary, PredictionAndSimulationAgreeAwayFromTheTransition) {
  // Offsets taken from the prediction itself, well on each side, with the default seeded perturbation: below, the
  // loop converges; above, the growing out-of-plane mode ends the run (or it settles on the unstable equilibrium).
  const PaperDesign p("expensive");
  const PairPlant loop(p.model, p.lin, p.gain);
  const std::optional<StableOffsetPrediction> prediction = predict_stable_offsets(loop, {}, 0.0, 80.0, 0.01);
  ASSERT_TRUE(prediction.has_value());
  ASSERT_TRUE(prediction->first_unstable_outward_percent.has_value());
  const double edge = *prediction->first_unstable_outward_percent;
  RunOptions o;
  o.linear = false;
  o.start = loop.expansion(edge - 10.0);
  EXPECT_EQ(run_closed_loop(loop, o).outcome.verdict, Verdict::kConverged);
  o.start = loop.expansion(edge + 10.0);
  EXPECT_EQ(classify(run_closed_loop(loop, o).outcome.verdict), VerdictClass::kFail);
}

TEST(StabilityBoundary, FindsEveryTransitionNotOnlyTheFirst) {
  // Inward, the reasonable design's dipole feedback drives μ1 through zero (the force goes as μ², so the linear
  // feedback turns into positive feedback) and converge / fail / converge alternate: one bisection from 0 would see
  // none of it.
  const PaperDesign p("reasonable");
  const PairPlant loop(p.model, p.lin, p.gain);
  const BoundaryScanOptions scan = range(-40.0, 5.0, 2.5);
  const BoundaryScan b = scan_boundary(loop, RunOptions{}, scan);
  expect_consistent(b);
  ASSERT_GE(b.transitions.size(), 2u);
  EXPECT_FALSE(b.critical_offset_percent.has_value());  // nothing fails outward up to 5 %
  EXPECT_FALSE(b.nothing_fails);
  // Each trial is the verdict of a plain run from that offset.
  for (const BoundaryTrial& t : {b.trials.front(), b.trials[b.trials.size() / 2]}) {
    RunOptions o;
    o.linear = false;
    o.start = loop.expansion(t.offset_percent);
    EXPECT_EQ(run_closed_loop(loop, o).outcome.verdict, t.verdict) << t.offset_percent;
  }
}

TEST(StabilityBoundary, SaysSoWhenNothingFails) {
  const PaperDesign p("cheap");
  const PairPlant loop(p.model, p.lin, p.gain);
  const BoundaryScanOptions scan = range(0.0, 60.0, 20.0);
  const BoundaryScan b = scan_boundary(loop, RunOptions{}, scan);
  EXPECT_TRUE(b.nothing_fails);
  EXPECT_FALSE(b.critical_offset_percent.has_value());  // never the upper end of the range posing as a boundary
  EXPECT_TRUE(b.transitions.empty());
}

TEST(StabilityBoundary, UnresolvedTrialsAreBracketedAndDoNotEndTheSearch) {
  // Too few steps allowed between outputs: some trials cannot be decided. The scan reports them as unresolved,
  // brackets them like any other class, and finishes.
  const PaperDesign p("reasonable");
  const PairPlant loop(p.model, p.lin, p.gain);
  RunOptions o;
  o.integrator.max_steps = 200;  // enough for the small offsets (measured: up to ~14 %), not for the larger ones
  const BoundaryScanOptions scan = range(0.0, 40.0, 10.0, 2.0);
  const BoundaryScan b = scan_boundary(loop, o, scan);
  EXPECT_GT(b.unresolved, 0);
  EXPECT_LT(b.unresolved, static_cast<int>(b.trials.size()));
  expect_consistent(b);
  bool unresolved_transition = false;
  for (const auto& t : b.transitions) {
    unresolved_transition =
        unresolved_transition || t.below == VerdictClass::kUnresolved || t.above == VerdictClass::kUnresolved;
  }
  EXPECT_TRUE(unresolved_transition);
  for (const auto& t : b.trials) {
    if (t.verdict == Verdict::kStepLimit) {
      EXPECT_FALSE(t.solver_message.empty());
    }
  }
}

TEST(StabilityBoundary, ARangeThatStartsAboveZeroAndFailsThereHasNoCriticalOffset) {
  // The loop fails at 40 % and at 50 %: with nothing scanned below 40 %, the critical offset is at or below 40 %,
  // not "40 %". The prediction, too, starts at the range's lower end.
  const PaperDesign p("expensive");
  const PairPlant loop(p.model, p.lin, p.gain);
  RunOptions o;
  o.perturbation.size = 0.0;
  const BoundaryScan b = scan_boundary(loop, o, range(40.0, 50.0, 10.0, 5.0));
  EXPECT_FALSE(b.critical_offset_percent.has_value());
  EXPECT_TRUE(b.fails_at_low_end);
  ASSERT_TRUE(b.critical_failure.has_value());
  EXPECT_EQ(b.critical_failure->offset_percent, 40.0);
  ASSERT_TRUE(b.prediction.has_value());
  ASSERT_TRUE(b.prediction->first_unstable_outward_percent.has_value());
  EXPECT_EQ(*b.prediction->first_unstable_outward_percent, 40.0);
}

TEST(StabilityBoundary, GridPointsAreWholeMultiplesOfTheStep) {
  // 0.3 is not exact in binary: accumulating it would put the "zero" trial at −4.8e-13, an inward offset.
  const PaperDesign p("cheap");
  const PairPlant loop(p.model, p.lin, p.gain);
  RunOptions o;
  o.horizon_s = 600.0;
  const BoundaryScan b = scan_boundary(loop, o, range(-1.0, 1.0, 0.3, 1.0));
  std::vector<double> offsets;
  for (const auto& t : b.trials) offsets.push_back(t.offset_percent);
  EXPECT_NE(std::find(offsets.begin(), offsets.end(), 0.0), offsets.end());
  for (double x : offsets) {
    if (x == -1.0 || x == 1.0) continue;
    EXPECT_EQ(x, std::round(x / 0.3) * 0.3) << x;
  }
}

TEST(StabilityBoundary, RefusesWhatItCannotScan) {
  const PaperDesign p;
  const PairPlant loop(p.model, p.lin, p.gain);
  RunOptions o;
  o.start = loop.expansion(0.1);  // a scan sets the start itself
  EXPECT_THROW((void)scan_boundary(loop, o, BoundaryScanOptions{}), std::invalid_argument);
  BoundaryScanOptions beyond;
  beyond.high_percent = 300.0;  // at the escape bound (r = 4 r0)
  EXPECT_THROW((void)scan_boundary(loop, RunOptions{}, beyond), std::invalid_argument);
  BoundaryScanOptions inside_collision;
  inside_collision.low_percent = -90.0;  // at the collision bound (r = 0.1 r0)
  EXPECT_THROW((void)scan_boundary(loop, RunOptions{}, inside_collision), std::invalid_argument);
  BoundaryScanOptions empty;
  empty.low_percent = 10.0;
  empty.high_percent = 10.0;
  EXPECT_THROW((void)scan_boundary(loop, RunOptions{}, empty), std::invalid_argument);
}

}  // namespace
}  // namespace emff::sim
