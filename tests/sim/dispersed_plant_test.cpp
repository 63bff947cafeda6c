// The nominal law on spacecraft it was not designed for: where a run comes to rest, predicted a second way (the
// equilibrium of the plant's closed loop solved by Newton's method), the verdict that follows, and nothing changed
// when the spacecraft are the design's own.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>

#include "emff/linear/linearize.hpp"
#include "emff/sim/closed_loop_run.hpp"
#include "emff/sim/initial_deviation.hpp"
#include "emff/sim/pair_plant.hpp"
#include "support/paper_design.hpp"
#include "support/parameter_sets.hpp"

namespace emff::sim {
namespace {

model::TwoCraftParameters heavier(double factor) {
  model::TwoCraftParameters p = test_support::paper_table2();
  p.craft_a.body_mass_kg *= factor;
  p.craft_b.body_mass_kg *= factor;
  return p;
}

RunOptions at_rest_run() {
  RunOptions o;
  o.start = Eigen::VectorXd::Zero(kInitialDeviations);
  o.start(model::kR) = 0.05 * 7.5;
  o.horizon_s = 36000.0;
  o.linear = false;
  return o;
}

/// Where the plant's closed loop rests near the reference, as an algebraic equilibrium: Newton's method on the paper's
/// 18 states for f_plant(x0 + z) = f_design(x0) (the design's loop moves along its own reference, so its ẋ is the
/// reference's), J the plant loop's exact Jacobian, the RW-3 rates held (the 18 rows do not depend on them).
/// A second formulation of the rest state: no integration, no verdict.
Eigen::VectorXd newton_rest_offset(const PairPlant& plant, const PairPlant& design, int* iterations) {
  const model::StateVector<double> x0 = plant.trim().state(0.0);
  const model::StateVector<double> f_design = design.loop().state_derivative(0.0, x0);
  const auto index = linear::paper_state_indices();
  Eigen::VectorXd z = Eigen::VectorXd::Zero(linear::kPaperStates);
  for (*iterations = 1; *iterations <= 20; ++*iterations) {
    model::StateVector<double> x = x0;
    for (int i = 0; i < linear::kPaperStates; ++i) x(index[i]) += z(i);
    const model::StateVector<double> f_plant = plant.loop().state_derivative(0.0, x);
    const auto J = plant.loop().jacobian(0.0, x);
    Eigen::MatrixXd Jr(linear::kPaperStates, linear::kPaperStates);
    Eigen::VectorXd residual(linear::kPaperStates);
    for (int i = 0; i < linear::kPaperStates; ++i) {
      residual(i) = f_plant(index[i]) - f_design(index[i]);
      for (int j = 0; j < linear::kPaperStates; ++j) Jr(i, j) = J(index[i], index[j]);
    }
    const Eigen::VectorXd step = Jr.partialPivLu().solve(residual);
    z -= step;
    if (step.norm() < 1e-14 * (1.0 + z.norm())) break;
  }
  return z;
}

TEST(DispersedPlant, AHeavierPairRestsOnTheEquilibriumNewtonsMethodFindsForItsClosedLoop) {
  const test_support::PaperDesign d;
  const PairPlant design(d.model, d.lin, d.gain);
  const PairPlant plant(d.model, d.lin, d.gain, {}, {}, heavier(1.1));
  ASSERT_TRUE(plant.plant_differs_from_design());
  ASSERT_FALSE(design.plant_differs_from_design());
  int iterations = 0;
  const Eigen::VectorXd predicted = newton_rest_offset(plant, design, &iterations);
  ASSERT_LE(iterations, 20) << "Newton's method did not converge";
  // A 10 % heavier craft needs 10 % more centripetal force: the offset is millimetres, not zero.
  EXPECT_GT(std::abs(predicted(model::kR)), 1e-3);
  EXPECT_LT(std::abs(predicted(model::kR)), 0.05);
  const RunResult r = run_closed_loop(plant, at_rest_run());
  ASSERT_EQ(r.outcome.verdict, Verdict::kConverged) << to_string(r.outcome.verdict);
  // At rest where the equilibrium solve puts it: the run's tolerance (rtol 1e-10) and its 1e-6 start perturbation
  // bound the agreement (1e-9 of r0 measured), far below the offset itself (5 mm).
  for (int i = 0; i < linear::kPaperStates; ++i) {
    const double scale = i < linear::kPaperDofs ? (i == model::kR ? 7.5 : 1.0) : 1e-3;
    EXPECT_NEAR(r.final_deviation(i), predicted(i), 1e-8 * scale) << linear::paper_state_name(i);
  }
  // The offset is the final error, far above the convergence bar the nominal plant is held to: judged by its
  // deviation it would not have converged; judged by its motion it has.
  EXPECT_GT(r.outcome.final_scaled_deviation, 1e-3 * r.outcome.initial_scaled_deviation);
  ASSERT_TRUE(r.final_equilibrium.has_value());
  EXPECT_TRUE(r.final_equilibrium->stable);
  EXPECT_FALSE(r.predicted.has_value());  // no conservation prediction for a plant that is not its design
}

TEST(DispersedPlant, TheDesignsOwnSpacecraftGiveTheNominalRunToTheBit) {
  const test_support::PaperDesign d;
  const PairPlant plain(d.model, d.lin, d.gain);
  const PairPlant same(d.model, d.lin, d.gain, {}, {}, d.model.parameters());
  EXPECT_FALSE(same.plant_differs_from_design());
  RunOptions o = at_rest_run();
  o.horizon_s = 3600.0;
  const RunResult a = run_closed_loop(plain, o), b = run_closed_loop(same, o);
  EXPECT_EQ(a.outcome.verdict, b.outcome.verdict);
  EXPECT_EQ(a.final_state, b.final_state);
  EXPECT_EQ(a.outcome.final_scaled_deviation, b.outcome.final_scaled_deviation);
}

TEST(DispersedPlant, APlantWithAnotherWheelKindIsRefused) {
  const test_support::PaperDesign d;
  model::TwoCraftParameters p = d.model.parameters();
  p.wheel_stores_momentum = !p.wheel_stores_momentum;
  EXPECT_THROW(PairPlant(d.model, d.lin, d.gain, {}, {}, p), std::invalid_argument);
}

}  // namespace
}  // namespace emff::sim
