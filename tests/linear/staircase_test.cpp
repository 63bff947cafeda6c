// The staircase controllability test (SLICOT AB01ND) against the PBH test at every eigenvalue: on systems whose
// uncontrollable part is planted (so its eigenvalues are known exactly) and on random controllable ones, the two
// decide the same, and the staircase recovers the planted eigenvalues.
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <algorithm>
#include <complex>
#include <random>
#include <vector>

#include "emff/linear/controllability.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using emff::linear::analyze_controllability;
using emff::linear::analyze_observability;
using emff::linear::ControllabilityReport;
using emff::linear::ControllabilityTest;

// Eigenvalues of a planted block of norm O(1), computed after an orthogonal similarity of a 30-state system:
// backward error a few ulps of ‖A‖, so the simple ones are accurate to ~1e-13.
constexpr double kEigenvalueTolerance = 1e-9;

MatrixXd random_matrix(std::mt19937_64& rng, int rows, int cols) {
  std::normal_distribution<double> normal;
  MatrixXd M(rows, cols);
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < rows; ++i) M(i, j) = normal(rng);
  }
  return M;
}

MatrixXd random_orthogonal(std::mt19937_64& rng, int n) {
  return Eigen::HouseholderQR<MatrixXd>(random_matrix(rng, n, n)).householderQ() * MatrixXd::Identity(n, n);
}

/// A = T [A_c A_12; 0 A_u] Tᵀ and B = T [B_c; 0] with T orthogonal: (A, B) has exactly the eigenvalues of A_u as
/// its uncontrollable ones (when (A_c, B_c) is controllable, which a random pair is).
struct Planted {
  MatrixXd A, B;
  std::vector<std::complex<double>> uncontrollable;
};

Planted planted(std::mt19937_64& rng, int controllable_states, const MatrixXd& uncontrollable_block, int inputs) {
  const int u = static_cast<int>(uncontrollable_block.rows()), n = controllable_states + u;
  MatrixXd block = MatrixXd::Zero(n, n), input = MatrixXd::Zero(n, inputs);
  block.topLeftCorner(controllable_states, controllable_states) =
      random_matrix(rng, controllable_states, controllable_states);
  block.topRightCorner(controllable_states, u) = random_matrix(rng, controllable_states, u);
  block.bottomRightCorner(u, u) = uncontrollable_block;
  input.topRows(controllable_states) = random_matrix(rng, controllable_states, inputs);
  const MatrixXd T = random_orthogonal(rng, n);
  Planted p{T * block * T.transpose(), T * input, {}};
  const Eigen::VectorXcd ev = Eigen::EigenSolver<MatrixXd>(uncontrollable_block, false).eigenvalues();
  for (Eigen::Index k = 0; k < ev.size(); ++k) p.uncontrollable.push_back(ev(k));
  return p;
}

/// Each of `expected` has a match in `found` within the tolerance, one to one.
void expect_same_eigenvalues(std::vector<std::complex<double>> found,
                             const std::vector<std::complex<double>>& expected) {
  ASSERT_EQ(found.size(), expected.size());
  for (const auto& lambda : expected) {
    const auto nearest = std::min_element(found.begin(), found.end(), [&](const auto& a, const auto& b) {
      return std::abs(a - lambda) < std::abs(b - lambda);
    });
    EXPECT_LT(std::abs(*nearest - lambda), kEigenvalueTolerance) << lambda;
    found.erase(nearest);
  }
}

TEST(Staircase, RecoversAPlantedUnstableUncontrollablePart) {
  std::mt19937_64 rng(7);
  MatrixXd Au(3, 3);
  Au << 0.3, 0.0, 0.0,  //
      0.0, -0.5, 2.0,   //
      0.0, -2.0, -0.5;  // eigenvalues 0.3 and −0.5 ± 2i
  const Planted p = planted(rng, 27, Au, 3);
  const ControllabilityReport stair =
      analyze_controllability(p.A, p.B, {}, {}, 1e-10, 1e-10, 1e-8, ControllabilityTest::kStaircase);
  const ControllabilityReport every =
      analyze_controllability(p.A, p.B, {}, {}, 1e-10, 1e-10, 1e-8, ControllabilityTest::kEveryEigenvalue);
  EXPECT_EQ(stair.test, ControllabilityTest::kStaircase);
  EXPECT_EQ(every.test, ControllabilityTest::kEveryEigenvalue);
  EXPECT_EQ(stair.rank, 27);  // the controllable subspace
  EXPECT_FALSE(stair.controllable);
  EXPECT_FALSE(stair.stabilizable);  // 0.3 is unreachable
  EXPECT_EQ(stair.controllable, every.controllable);
  EXPECT_EQ(stair.stabilizable, every.stabilizable);
  expect_same_eigenvalues(stair.uncontrollable_eigenvalues, p.uncontrollable);
  expect_same_eigenvalues(every.uncontrollable_eigenvalues, p.uncontrollable);
  // The PBH margins the staircase reports at its uncontrollable eigenvalues are round-off, as the full test's.
  ASSERT_EQ(stair.pbh.size(), 3U);
  for (const auto& t : stair.pbh) EXPECT_LT(t.relative_margin, 1e-12);
}

TEST(Staircase, AStableUncontrollablePartIsStabilizable) {
  std::mt19937_64 rng(11);
  MatrixXd Au(2, 2);
  Au << -1.0, 3.0, -3.0, -1.0;  // −1 ± 3i
  const Planted p = planted(rng, 20, Au, 2);
  const ControllabilityReport stair =
      analyze_controllability(p.A, p.B, {}, {}, 1e-10, 1e-10, 1e-8, ControllabilityTest::kStaircase);
  EXPECT_FALSE(stair.controllable);
  EXPECT_TRUE(stair.stabilizable);
  expect_same_eigenvalues(stair.uncontrollable_eigenvalues, p.uncontrollable);
}

TEST(Staircase, AgreesWithEveryEigenvalueOnRandomControllableSystems) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 5 + trial, m = 1 + trial % 4;
    const MatrixXd A = random_matrix(rng, n, n), B = random_matrix(rng, n, m);
    const ControllabilityReport stair =
        analyze_controllability(A, B, {}, {}, 1e-10, 1e-10, 1e-8, ControllabilityTest::kStaircase);
    const ControllabilityReport every =
        analyze_controllability(A, B, {}, {}, 1e-10, 1e-10, 1e-8, ControllabilityTest::kEveryEigenvalue);
    EXPECT_TRUE(every.controllable) << trial;
    EXPECT_EQ(stair.controllable, every.controllable) << trial;
    EXPECT_EQ(stair.rank, n) << trial;
    EXPECT_TRUE(stair.pbh.empty());
    EXPECT_EQ(stair.singular_values.size(), 0);
  }
}

TEST(Staircase, ScalingChangesNothingItDecides) {
  // A system in mixed units (states of 1e4 and 1e-3, inputs of 1e-2): the staircase on the scaled pair finds the
  // planted uncontrollable mode; the scales are a similarity and leave its eigenvalue where it is.
  std::mt19937_64 rng(5);
  MatrixXd Au(1, 1);
  Au << 0.0;  // a conserved quantity no input reaches
  const Planted p = planted(rng, 9, Au, 2);
  VectorXd sx(10), su(2);
  for (int i = 0; i < 10; ++i) sx(i) = i % 2 ? 1e4 : 1e-3;
  su << 1e-2, 1e2;
  const MatrixXd A = sx.asDiagonal() * p.A * sx.cwiseInverse().asDiagonal();
  const MatrixXd B = sx.asDiagonal() * p.B * su.cwiseInverse().asDiagonal();
  const ControllabilityReport stair =
      analyze_controllability(A, B, sx, su, 1e-10, 1e-10, 1e-8, ControllabilityTest::kStaircase);
  EXPECT_EQ(stair.rank, 9);
  EXPECT_FALSE(stair.stabilizable);  // on the imaginary axis
  expect_same_eigenvalues(stair.uncontrollable_eigenvalues, p.uncontrollable);
}

TEST(Staircase, NoInputReachesNothingAndCostsNoSweepOfSvds) {
  // B = 0 on 200 states: every eigenvalue is uncontrollable. The staircase says so without a PBH SVD per eigenvalue
  // (their margins are reported as 0 beyond kStaircaseMarginsComputed of them).
  std::mt19937_64 rng(17);
  MatrixXd A = random_matrix(rng, 200, 200);
  A -= 20.0 *
       MatrixXd::Identity(200, 200);  // every eigenvalue in the left half-plane: stabilizable, though not controllable
  const ControllabilityReport r =
      analyze_controllability(A, MatrixXd::Zero(200, 2), {}, {}, 1e-10, 1e-10, 1e-8, ControllabilityTest::kStaircase);
  EXPECT_EQ(r.rank, 0);
  EXPECT_FALSE(r.controllable);
  EXPECT_EQ(r.uncontrollable_eigenvalues.size(), 200U);
  EXPECT_TRUE(r.stabilizable);  // the circular law puts them within about √200 ≈ 14 of −20
  for (const auto& t : r.pbh) EXPECT_EQ(t.relative_margin, 0.0);
}

TEST(Staircase, AutomaticTakesTheStaircaseAboveTheStateLimit) {
  std::mt19937_64 rng(13);
  const int small = emff::linear::kEveryEigenvalueStateLimit, large = small + 1;
  const MatrixXd As = random_matrix(rng, small, small), Bs = random_matrix(rng, small, 2);
  const MatrixXd Al = random_matrix(rng, large, large), Bl = random_matrix(rng, large, 2);
  EXPECT_EQ(analyze_controllability(As, Bs, {}, {}).test, ControllabilityTest::kEveryEigenvalue);
  EXPECT_EQ(analyze_controllability(Al, Bl, {}, {}).test, ControllabilityTest::kStaircase);
  // Observability is the dual test, chosen the same way.
  EXPECT_EQ(analyze_observability(Al, Bl.transpose(), {}, {}).test, ControllabilityTest::kStaircase);
  EXPECT_TRUE(analyze_observability(Al, Bl.transpose(), {}, {}).observable);
}

}  // namespace
