// The equilibrium a closed-loop run ends on: every RW-3 momentum gives an equilibrium, its closed-loop spectrum
// matches the hand derivation with that momentum, and the predicted stable offsets follow from both independently.
#include "emff/sim/pair_equilibrium.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include "emff/sim/boundary_scan.hpp"
#include "emff/sim/pair_plant.hpp"
#include "support/closed_form_of_model.hpp"
#include "support/paper_design.hpp"

namespace emff::sim {
namespace {

using test_support::PaperDesign;

/// Each eigenvalue of `a` matched to the nearest unused one of `b`; the largest distance relative to b's spectral
/// radius (eigenvalues of a non-normal matrix are only as accurate as ε times its norm).
double spectrum_distance(const Eigen::VectorXcd& a, const Eigen::VectorXcd& b) {
  std::vector<bool> used(static_cast<std::size_t>(b.size()), false);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    Eigen::Index best = -1;
    for (Eigen::Index j = 0; j < b.size(); ++j) {
      if (used[static_cast<std::size_t>(j)]) continue;
      if (best < 0 || std::abs(a(i) - b(j)) < std::abs(a(i) - b(best))) best = j;
    }
    used[static_cast<std::size_t>(best)] = true;
    worst = std::max(worst, std::abs(a(i) - b(best)));
  }
  return worst / b.cwiseAbs().maxCoeff();
}

/// Closed-loop eigenvalues of the hand derivation (docs/closed-form-linearization.md) at wheel momentum h, with K.
Eigen::VectorXcd closed_form_closed_loop(const PaperDesign& p, double h) {
  test_support::ClosedFormParameters c = test_support::closed_form_parameters(p.model.parameters());
  c.wheel_momentum_Nms = h;
  const test_support::ClosedFormSecondOrder so = test_support::closed_form_second_order(c);
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(18, 18), B = Eigen::MatrixXd::Zero(18, 12);
  A.topRightCorner(9, 9).setIdentity();
  A.bottomLeftCorner(9, 9) = -so.M.inverse() * so.K;
  A.bottomRightCorner(9, 9) = -so.M.inverse() * so.C;
  B.bottomRows(9) = so.M.inverse() * so.F;
  return Eigen::EigenSolver<Eigen::MatrixXd>(A - B * p.gain, false).eigenvalues();
}

double trim_momentum(const PaperDesign& p) {
  return p.model.parameters().craft_a.wheel_inertia_kg_m2[2] *
         (p.lin.trim.spin_rate_rad_s + p.lin.trim.wheel_rate_rad_s);
}

// Two eigen-decompositions of the same 18×18 closed loop (one physically scaled, one not) differ by up to 5e-9 of the
// spectral radius (measured, cheap design: its two nutation pairs, 3e-4 rad/s apart, are ill-conditioned); a
// linearization at another momentum would differ by far more (the nutation frequency moves with h/J').
constexpr double kSpectrumAgreement = 2e-8;

TEST(FinalEquilibrium, EveryWheelMomentumGivesAnEquilibrium) {
  const PaperDesign p;
  const double h0 = trim_momentum(p);
  for (double factor : {-2.0, -0.5, 0.0, 0.3, 1.0, 3.0}) {
    const Eigen::Vector2d h(factor * h0, (factor + 0.25) * h0);
    const model::StateVector<double> x =
        model::steady_spin_with_wheel_momenta(p.model.parameters(), p.lin.trim, 1234.0, h);
    EXPECT_NO_THROW(linear::require_relative_equilibrium(p.model, x, p.lin.trim.input(), 1e-12)) << factor;
    const Eigen::Vector2d back = p.model.wheel_momenta_Nms(x);
    EXPECT_NEAR(back(0), h(0), 1e-13 * std::abs(h0));
    EXPECT_NEAR(back(1), h(1), 1e-13 * std::abs(h0));
  }
  model::TwoCraftParameters lumped = p.model.parameters();
  lumped.wheel_stores_momentum = false;
  EXPECT_THROW(
      (void)model::steady_spin_with_wheel_momenta(lumped, model::steady_spin(lumped), 0.0, Eigen::Vector2d(1, 0)),
      std::invalid_argument);
}

TEST(FinalEquilibrium, AtTheTrimMomentaTheSpectrumIsTheDesigns) {
  for (const std::string level : {"cheap", "reasonable", "expensive"}) {
    const PaperDesign p(level);
    const PairClosedLoop loop(p.model, p.gain);
    const double h0 = trim_momentum(p);
    const EquilibriumStability e = equilibrium_stability(loop, Eigen::Vector2d(h0, h0));
    EXPECT_TRUE(e.stable) << level;
    EXPECT_LT(spectrum_distance(e.closed_loop_eigenvalues, p.design.lqr.closed_loop_eigenvalues), kSpectrumAgreement)
        << level;
  }
}

TEST(FinalEquilibrium, ShiftedEquilibriaMatchTheHandDerivation) {
  // The AutoDiff linearization at other wheel momenta against the closed-form M, C, K, F with that h.
  const PaperDesign p("expensive");
  const PairClosedLoop loop(p.model, p.gain);
  const double h0 = trim_momentum(p);
  for (double factor : {-1.5, -0.5, 0.0, 0.1, 0.125, 0.5, 1.7}) {
    const EquilibriumStability e = equilibrium_stability(loop, Eigen::Vector2d::Constant(factor * h0));
    EXPECT_LT(spectrum_distance(e.closed_loop_eigenvalues, closed_form_closed_loop(p, factor * h0)), kSpectrumAgreement)
        << factor;
  }
}

TEST(FinalEquilibrium, ConservationPredictsTheWheelMomentaOfARadialStart) {
  // Eq. 55 for the offset orbit: h = h0 + m ((r0 + Δr)² − r0²) φ̇0 on each wheel, symmetric in A and B.
  const PaperDesign p;
  const PairClosedLoop loop(p.model, p.gain);
  const double m = p.model.parameters().craft_a.total_mass_kg(), r0 = p.lin.trim.radius_m;
  const double spin = p.lin.trim.spin_rate_rad_s, h0 = trim_momentum(p);
  for (double fraction : {-0.6, -0.1, 0.0, 0.3, 0.7}) {
    const WheelMomentumPrediction w = predict_final_wheel_momenta(loop, p.lin, InitialDeviation::radial(fraction * r0));
    const double expected = h0 + m * (std::pow(r0 * (1 + fraction), 2) - r0 * r0) * spin;
    EXPECT_NEAR(w.each_Nms(0), expected, 1e-12 * std::abs(h0)) << fraction;
    EXPECT_NEAR(w.each_Nms(1), expected, 1e-12 * std::abs(h0)) << fraction;
    EXPECT_NEAR(w.total_Nms, 2 * expected, 2e-12 * std::abs(h0)) << fraction;
  }
}

TEST(FinalEquilibrium, PredictedStableOffsetsFollowFromTheHandDerivation) {
  // Independently of emff's linearization and momentum bookkeeping: bisect the hand-derived closed loop for the
  // wheel momentum h* where it loses stability, and map h* to the offset with the closed form of Eq. 55.
  const PaperDesign p("expensive");
  const double m = p.model.parameters().craft_a.total_mass_kg(), r0 = p.lin.trim.radius_m;
  const double spin = p.lin.trim.spin_rate_rad_s, h0 = trim_momentum(p);
  auto stable = [&](double h) { return closed_form_closed_loop(p, h).real().maxCoeff() < 0.0; };
  ASSERT_TRUE(stable(h0));
  ASSERT_FALSE(stable(0.0));  // without stored momentum the expensive design does not hold the array
  double lo = h0, hi = 0.0;   // stable at lo, unstable at hi
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (stable(mid) ? lo : hi) = mid;
  }
  const double h_edge = 0.5 * (lo + hi);
  const double edge_percent = 100.0 * (std::sqrt(1.0 + (h_edge - h0) / (m * r0 * r0 * spin)) - 1.0);

  const std::optional<StableOffsetPrediction> predicted =
      predict_stable_offsets(PairPlant(p.model, p.lin, p.gain), {}, -50.0, 80.0, 1e-3);
  ASSERT_TRUE(predicted.has_value());
  const StableOffsetPrediction& prediction = *predicted;
  ASSERT_TRUE(prediction.first_unstable_outward_percent.has_value());
  EXPECT_NEAR(*prediction.first_unstable_outward_percent, edge_percent, 2e-3);
  ASSERT_EQ(prediction.stable.size(), 1u);
  EXPECT_EQ(prediction.stable.front().from_percent, -50.0);
  ASSERT_TRUE(prediction.at_first_unstable.has_value());
  EXPECT_FALSE(prediction.at_first_unstable->stable);
  // The modes that go unstable are the out-of-plane attitude ones: the stiffening the wheels' momentum provided.
  for (const auto& mode : prediction.at_first_unstable->unstable_modes) {
    for (const auto& share : mode.dominant) {
      EXPECT_TRUE(share.dof == "alpha1" || share.dof == "alpha2" || share.dof == "beta1" || share.dof == "beta2" ||
                  share.dof == "psi")
          << share.dof;
    }
  }
}

TEST(FinalEquilibrium, WithoutStoredMomentumTheLoopEndsOnTheNominal) {
  model::TwoCraftParameters lumped = test_support::paper_table2();
  lumped.wheel_stores_momentum = false;
  const PaperDesign p("reasonable", lumped);
  const PairClosedLoop loop(p.model, p.gain);
  const WheelMomentumPrediction w = predict_final_wheel_momenta(loop, p.lin, InitialDeviation::radial(1.0));
  EXPECT_EQ(w.each_Nms, Eigen::Vector2d::Zero());
  const std::optional<StableOffsetPrediction> predicted =
      predict_stable_offsets(PairPlant(p.model, p.lin, p.gain), {}, -50.0, 50.0, 0.01);
  ASSERT_TRUE(predicted.has_value());
  const StableOffsetPrediction& prediction = *predicted;
  ASSERT_EQ(prediction.stable.size(), 1u);  // the same equilibrium for every start: the design's, stable
  EXPECT_FALSE(prediction.first_unstable_outward_percent.has_value());
}

}  // namespace
}  // namespace emff::sim
