// The paper's three LQR designs (Sec. IV.C-D, Tables 3-4) on the AutoDiff linearization, checked against an
// independent Riccati method (Newton-Kleinman from the Hamiltonian eigenvector gain, no SLICOT), the Riccati
// residual bar of 1e-10, closed-loop stability (Fig. 5), and the optimal cost x0ᵀPx0 against the cost
// integrated along the closed loop with Van Loan's matrix exponential.
#include "emff/control/steady_spin_lqr.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>

#include "emff/io/pair_scenario.hpp"
#include "emff/linear/physical_scales.hpp"
#include "support/parameter_sets.hpp"
#include "support/riccati_reference.hpp"

namespace emff::control {
namespace {

/// The issue's bar for every cost level.
constexpr double kResidualBar = 1e-10;
/// Agreement of two independent Riccati solvers (1e-8 relative), compared in scaled coordinates.
constexpr double kReferenceAgreement = 1e-8;

linear::Linearization paper_linearization() {
  return linear::linearize_about_steady_spin(model::TwoCraftModel(test_support::paper_table2()), 0.0);
}

TEST(SteadySpinLqr, PaperWeightsAreTables3And4) {
  // Independent of the code: the scenario file carries the tables too, and the built-in defaults must equal it.
  const io::PairScenario s = io::paper_scenario();
  const LqrWeights w = paper_lqr_weights();
  EXPECT_EQ((s.lqr.state_weight - w.state_weight).norm(), 0.0);
  EXPECT_EQ((s.lqr.input_weight - w.input_weight).norm(), 0.0);
  EXPECT_EQ(w.state_weight(0, 0), 5.0);    // Δr
  EXPECT_EQ(w.state_weight(10, 10), 5.0);  // Δφ̇
  EXPECT_EQ(w.input_weight(8, 8), 3.0);    // ΔTAm3
  EXPECT_EQ(weights_at_level(w, "cheap").second(0, 0), 1e-12);
  EXPECT_EQ(weights_at_level(w, "expensive").second(0, 0), 1e-8);
  EXPECT_THROW(weights_at_level(w, "free"), std::invalid_argument);
}

TEST(SteadySpinLqr, EveryCostLevelMeetsTheResidualBarAndIsStable) {
  const auto lin = paper_linearization();
  for (const std::string level : {"cheap", "reasonable", "expensive"}) {
    const SteadySpinLqr d = design_steady_spin_lqr(lin, paper_lqr_weights(), level);
    EXPECT_LE(d.lqr.relative_residual, kResidualBar) << level;
    EXPECT_LT(d.lqr.closed_loop_eigenvalues.real().maxCoeff(), 0.0) << level;
    // The reported eigenvalues are those of A − BK with the reported K.
    const Eigen::VectorXcd direct = Eigen::EigenSolver<Eigen::MatrixXd>(lin.A - lin.B * d.lqr.K).eigenvalues();
    EXPECT_LT(direct.real().maxCoeff(), 0.0) << level;
    // K = R⁻¹BᵀP (Eq. 79 with the sign of Eq. 78's Δu = −KΔx).
    const Eigen::MatrixXd K = d.R.llt().solve(lin.B.transpose() * d.lqr.P);
    EXPECT_LE((K - d.lqr.K).norm(), 1e-9 * K.norm()) << level;
  }
}

TEST(SteadySpinLqr, IndependentNewtonKleinmanAgreesWithSlicot) {
  const auto lin = paper_linearization();
  const linear::PhysicalScales s = linear::physical_scales(lin.trim);
  const Eigen::MatrixXd Sx = s.state.asDiagonal(), Su = s.input.asDiagonal();
  const Eigen::MatrixXd A = Sx.inverse() * lin.A * Sx, B = Sx.inverse() * lin.B * Su;
  for (const std::string level : {"cheap", "reasonable", "expensive"}) {
    const SteadySpinLqr d = design_steady_spin_lqr(lin, paper_lqr_weights(), level);
    // The same change of variables (x = S_x x̂, u = S_u û) the physics suggests; the reference never sees SLICOT.
    const Eigen::MatrixXd Q = Sx * d.Q * Sx, R = Su * d.R * Su;
    const auto reference = test::reference_care(A, B, Q, R);
    ASSERT_TRUE(reference.converged) << level;
    const Eigen::MatrixXd P_scaled = Sx * d.lqr.P * Sx;
    EXPECT_LE((reference.P - P_scaled).norm(), kReferenceAgreement * P_scaled.norm()) << level;
  }
}

TEST(SteadySpinLqr, OptimalCostEqualsTheCostIntegratedAlongTheClosedLoop) {
  // J = ∫ (xᵀQx + uᵀRu) dt with u = −Kx from x0 = 10 % radial offset; each interval's ∫₀ʰ e^{Aᵀt} W e^{At} dt by
  // Van Loan's block exponential (1978), a method that shares nothing with the Riccati solvers.
  const auto lin = paper_linearization();
  for (const std::string level : {"cheap", "reasonable", "expensive"}) {
    const SteadySpinLqr d = design_steady_spin_lqr(lin, paper_lqr_weights(), level);
    // In physically scaled states x̂ = S⁻¹x (the cost is invariant), so the block exponential is well scaled.
    const Eigen::VectorXd scale = linear::physical_scales(lin.trim).state;
    const Eigen::MatrixXd Acl = scale.cwiseInverse().asDiagonal() * (lin.A - lin.B * d.lqr.K) * scale.asDiagonal();
    const Eigen::MatrixXd W = scale.asDiagonal() * (d.Q + d.lqr.K.transpose() * d.R * d.lqr.K) * scale.asDiagonal();
    const double h = 5.0;  // s
    Eigen::MatrixXd block = Eigen::MatrixXd::Zero(36, 36);
    block.topLeftCorner(18, 18) = -Acl.transpose() * h;
    block.topRightCorner(18, 18) = W * h;
    block.bottomRightCorner(18, 18) = Acl * h;
    const Eigen::MatrixXd E = block.exp();
    const Eigen::MatrixXd step = E.bottomRightCorner(18, 18);                     // e^{A h}
    const Eigen::MatrixXd gramian = step.transpose() * E.topRightCorner(18, 18);  // ∫₀ʰ e^{Aᵀt}We^{At}dt
    Eigen::VectorXd x = Eigen::VectorXd::Zero(18);
    x(0) = 0.1 * lin.trim.radius_m / scale(0);
    double integrated = 0.0;
    const double slowest = -d.lqr.closed_loop_eigenvalues.real().maxCoeff();
    const int intervals = static_cast<int>(40.0 / slowest / h) + 1;  // e^{-80} of the initial cost left
    for (int k = 0; k < intervals; ++k) {
      integrated += x.dot(gramian * x);
      x = step * x;
    }
    const Eigen::VectorXd x0 = Eigen::VectorXd::Unit(18, 0) * 0.1 * lin.trim.radius_m;
    const double optimal = x0.dot(d.lqr.P * x0);
    EXPECT_NEAR(integrated, optimal, 1e-8 * optimal) << level;
  }
}

TEST(SteadySpinLqr, CheaperControlIsFasterAndUsesMoreGain) {
  // The paper's ordering of Fig. 5: cheap control moves the slowest closed-loop pole farther left and has larger
  // gains than expensive control (a monotonicity property of LQR in the input weight).
  const auto lin = paper_linearization();
  const auto cheap = design_steady_spin_lqr(lin, paper_lqr_weights(), "cheap");
  const auto reasonable = design_steady_spin_lqr(lin, paper_lqr_weights(), "reasonable");
  const auto expensive = design_steady_spin_lqr(lin, paper_lqr_weights(), "expensive");
  EXPECT_LT(cheap.lqr.closed_loop_eigenvalues.real().maxCoeff(),
            reasonable.lqr.closed_loop_eigenvalues.real().maxCoeff());
  EXPECT_LT(reasonable.lqr.closed_loop_eigenvalues.real().maxCoeff(),
            expensive.lqr.closed_loop_eigenvalues.real().maxCoeff());
  EXPECT_GT(cheap.lqr.K.norm(), reasonable.lqr.K.norm());
  EXPECT_GT(reasonable.lqr.K.norm(), expensive.lqr.K.norm());
  // P decreases (Loewner order) as R decreases: P_expensive − P_cheap is positive semidefinite.
  const Eigen::MatrixXd difference = expensive.lqr.P - cheap.lqr.P;
  const Eigen::VectorXd s = linear::physical_scales(lin.trim).state;
  const Eigen::MatrixXd scaled = s.asDiagonal() * difference * s.asDiagonal();
  EXPECT_GT(
      Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(0.5 * (scaled + scaled.transpose())).eigenvalues().minCoeff(),
      -1e-9 * scaled.norm());
}

TEST(SteadySpinLqr, RefusesBadWeightsWithTheCause) {
  const auto lin = paper_linearization();
  LqrWeights w = paper_lqr_weights();
  w.input_weight(8, 8) = -3.0;
  try {
    design_steady_spin_lqr(lin, w, "reasonable");
    ADD_FAILURE() << "an indefinite R was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("R"), std::string::npos) << e.what();
  }
  w = paper_lqr_weights();
  w.state_weight.resize(9, 9);
  EXPECT_THROW(design_steady_spin_lqr(lin, w, "reasonable"), std::invalid_argument);
}

}  // namespace
}  // namespace emff::control
