#include "emff/control/lqr.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

#include "emff/linear/open_loop.hpp"
#include "emff/model/two_craft_model.hpp"
#include "support/riccati_reference.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using emff::control::CareOptions;
using emff::control::lqr;
using emff::control::LqrResult;
using emff::test::relative_difference;

// Closed forms on O(1) data: SB02OD is backward stable, so ~1e-15 is reached; 1e-12 leaves margin.
constexpr double kLqrClosedFormTolerance = 1e-12;
// K = R⁻¹BᵀP recomputed here versus lqr's K (same math, different order of operations, O(1) data).
constexpr double kGainTolerance = 1e-10;
// Composite Simpson with h = 2e-3/|λ|max: relative error ≈ T·decay·(2|λ|h)⁴/180 ≈ 2e-11; 1e-9 also covers the
// truncated tail e^{2 Re λ_max T} < 1e-14 and the round-off of ~1e5–1e6 summed terms.
constexpr double kQuadratureTolerance = 1e-9;
// A perturbed gain must cost strictly more; the excess is O(ε²) ≈ 1e-6 relative for ε = 1e-3.
constexpr double kPerturbationSize = 1e-3;

// J = ∫₀^T (xᵀQx + uᵀRu) dt along x(t) = e^{(A−BK)t} x₀, u = −Kx, by composite Simpson on a uniform grid with
// the exact propagator Φ = e^{(A−BK)h} (Eigen's matrix exponential). T: e^{2 Re λ_max T} < 1e-14.
double simulated_cost(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R, const MatrixXd& K,
                      const VectorXd& x0) {
  const MatrixXd Acl = A - B * K;
  const double decay = -Eigen::EigenSolver<MatrixXd>(Acl, false).eigenvalues().real().maxCoeff();
  const double fastest = Eigen::EigenSolver<MatrixXd>(Acl, false).eigenvalues().cwiseAbs().maxCoeff();
  const double T = 16.2 / decay;           // e^{−2·16.2} ≈ 8e-15
  const double h_target = 2e-3 / fastest;  // 500 steps per fastest time constant
  int steps = static_cast<int>(std::ceil(T / h_target));
  if (steps % 2 == 1) ++steps;
  const double h = T / steps;
  const MatrixXd Phi = (Acl * h).exp();
  const MatrixXd W = Q + K.transpose() * R * K;
  VectorXd x = x0;
  double sum = 0.0;
  for (int k = 0; k <= steps; ++k) {
    const double f = x.dot(W * x);
    const double weight = (k == 0 || k == steps) ? 1.0 : (k % 2 == 1 ? 4.0 : 2.0);
    sum += weight * f;
    x = Phi * x;
  }
  return sum * h / 3.0;
}

TEST(Lqr, DoubleIntegratorGainIsClosedForm) {
  // P = [√3 1; 1 √3] ⇒ K = R⁻¹BᵀP = [1 √3].
  MatrixXd A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const LqrResult res = lqr(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  ASSERT_EQ(res.K.rows(), 1);
  ASSERT_EQ(res.K.cols(), 2);
  EXPECT_NEAR(res.K(0, 0), 1.0, kLqrClosedFormTolerance);
  EXPECT_NEAR(res.K(0, 1), std::sqrt(3.0), kLqrClosedFormTolerance);
  EXPECT_NEAR(res.P(0, 1), 1.0, kLqrClosedFormTolerance);
}

TEST(Lqr, ScalarGainIsClosedForm) {
  // k = b p / r with p = r(a + √(a² + b²q/r))/b²  ⇒  k = (a + √(a² + b²q/r))/b. Paper-like magnitudes.
  const double a = 3e-6, b = 1e-8, q = 5.0, r = 1e-12;
  const double k = (a + std::sqrt(a * a + b * b * q / r)) / b;
  const LqrResult res = lqr(MatrixXd::Constant(1, 1, a), MatrixXd::Constant(1, 1, b), MatrixXd::Constant(1, 1, q),
                            MatrixXd::Constant(1, 1, r));
  EXPECT_NEAR(res.K(0, 0) / k, 1.0, kLqrClosedFormTolerance);
}

TEST(Lqr, GainIsRInverseBtPAndClosesAStableLoop) {
  const auto prob = emff::test::random_lqr_problem(7, 3, 31);
  const LqrResult res = lqr(prob.A, prob.B, prob.Q, prob.R);
  const MatrixXd K = prob.R.llt().solve(prob.B.transpose() * res.P);
  EXPECT_LT(relative_difference(res.K, K), kGainTolerance);
  EXPECT_LT(Eigen::EigenSolver<MatrixXd>(prob.A - prob.B * res.K).eigenvalues().real().maxCoeff(), 0.0);
  EXPECT_LT(res.closed_loop_eigenvalues.real().maxCoeff(), 0.0);
}

TEST(Lqr, OptimalCostEqualsIntegratedCostAlongClosedLoop) {
  // x₀ᵀPx₀ = ∫₀^∞ (xᵀQx + uᵀRu) dt for u = −Kx: the defining property of the Riccati solution (Eq. 77–80),
  // checked by quadrature of the simulated closed loop, independent of any Lyapunov/Riccati solve.
  {
    MatrixXd A(2, 2), B(2, 1);
    A << 0, 1, 0, 0;
    B << 0, 1;
    const MatrixXd Q = MatrixXd::Identity(2, 2), R = MatrixXd::Identity(1, 1);
    const LqrResult res = lqr(A, B, Q, R);
    const VectorXd x0 = (VectorXd(2) << 1.0, -0.5).finished();
    const double J = simulated_cost(A, B, Q, R, res.K, x0);
    EXPECT_NEAR(J / x0.dot(res.P * x0), 1.0, kQuadratureTolerance);
  }
  for (unsigned seed : {41u, 42u}) {
    const auto prob = emff::test::random_lqr_problem(4, 2, seed);
    const LqrResult res = lqr(prob.A, prob.B, prob.Q, prob.R);
    const VectorXd x0 = VectorXd::LinSpaced(4, -1.0, 2.0);
    const double J = simulated_cost(prob.A, prob.B, prob.Q, prob.R, res.K, x0);
    EXPECT_NEAR(J / x0.dot(res.P * x0), 1.0, kQuadratureTolerance) << "seed " << seed;
  }
}

TEST(Lqr, PerturbedGainsCostMore) {
  // Optimality: any stabilizing K + εΔ gives a larger cost (here by quadrature, for two directions Δ).
  const auto prob = emff::test::random_lqr_problem(3, 1, 51);
  const LqrResult res = lqr(prob.A, prob.B, prob.Q, prob.R);
  const VectorXd x0 = VectorXd::Ones(3);
  const double J_opt = simulated_cost(prob.A, prob.B, prob.Q, prob.R, res.K, x0);
  for (int dir = 0; dir < 3; ++dir) {
    MatrixXd K = res.K;
    K(0, dir) += kPerturbationSize * std::abs(res.K(0, dir));
    EXPECT_GT(simulated_cost(prob.A, prob.B, prob.Q, prob.R, K, x0), J_opt) << "direction " << dir;
  }
}

TEST(Lqr, EmffLikeProblemGainIsFiniteAndStabilizing) {
  // The paper's 18-state, 12-input magnitudes: the gain maps 1 m of radial error to ~1e4 A·m² of dipole.
  const auto p = emff::test::emff_like_problem();
  CareOptions opt;
  opt.state_scale = p.state_scale;
  opt.input_scale = p.input_scale;
  const LqrResult res = lqr(p.A, p.B, p.Q, p.R, opt);
  ASSERT_EQ(res.K.rows(), 12);
  ASSERT_EQ(res.K.cols(), 18);
  EXPECT_TRUE(res.K.allFinite());
  EXPECT_LT(Eigen::EigenSolver<MatrixXd>(p.A - p.B * res.K).eigenvalues().real().maxCoeff(), 0.0);
}

TEST(Lqr, PaperDesignIsStableAtAllThreePenaltyLevels) {
  // Sec. IV.C–D: with Tables 3–4 ("reasonable"), and R/100 ("cheap") or 100 R ("expensive"), every closed-loop
  // eigenvalue of the paper's linearization lies in the open left half-plane (Fig. 5). Default options
  // (no physical scales, balancing on) must already meet the default residual bar.
  const emff::model::TwoCraftModel model{emff::model::TwoCraftParameters{}};
  const auto open_loop = emff::linear::analyze_open_loop(model);
  const MatrixXd A = open_loop.linearization.A, B = open_loop.linearization.B;
  VectorXd q(18), r(12);
  q << 5, 45, 45, 5, 25, 8, 5, 25, 8, 1e-2, 5, 1e-2, 1e-2, 1e-2, 1e-2, 1e-2, 1e-2, 1e-2;  // Table 3
  r << 1e-10, 1e-12, 1e-12, 1e-10, 1e-12, 1e-12, 1e-4, 1e-4, 3, 1e-4, 1e-4, 3;            // Table 4
  double previous_slowest = -std::numeric_limits<double>::infinity();
  for (double level : {1e-2, 1.0, 1e2}) {
    const MatrixXd R = (level * r).asDiagonal();
    CareOptions opt;
    opt.state_scale = open_loop.scales.state;
    opt.input_scale = open_loop.scales.input;
    const LqrResult res = lqr(A, B, q.asDiagonal(), R, opt);
    const double slowest = Eigen::EigenSolver<MatrixXd>(A - B * res.K).eigenvalues().real().maxCoeff();
    EXPECT_LT(slowest, 0.0) << "level " << level;
    // Dearer control → slower closed loop (the slowest pole moves toward the imaginary axis).
    EXPECT_GT(slowest, previous_slowest) << "level " << level;
    previous_slowest = slowest;
    const LqrResult plain = lqr(A, B, q.asDiagonal(), R);
    EXPECT_LT(relative_difference(plain.K, res.K), kGainTolerance) << "level " << level;
  }
}

TEST(Lqr, PropagatesRefusals) {
  MatrixXd A(2, 2), B(2, 1);
  A << 1, 0, 0, -1;
  B << 0, 1;
  EXPECT_THROW(lqr(A, B, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1)), std::invalid_argument);
}

}  // namespace
