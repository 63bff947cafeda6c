// The N-craft model linearized in the rotating frame against the paper's linearization: the paper's 22
// linear states embed exactly in the free model's 26, the free model's centre of mass is the only other invariant
// subspace, and so the spectra are the paper's plus the centre of mass's known modes.
#include "emff/linear/rotating_frame_linearization.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <complex>

#include "emff/linear/linearize.hpp"
#include "emff/model/two_craft_mapping.hpp"
#include "support/parameter_sets.hpp"

namespace emff::linear {
namespace {

using model::kNumStates;

/// Scales of the paper's 22 states, as the chart's natural_scales: r0 and 1 rad for coordinates, Ω r0 and Ω for rates.
Eigen::VectorXd paper_scales(double radius_m, double spin) {
  Eigen::VectorXd s = Eigen::VectorXd::Ones(kNumStates);
  s(model::kR) = radius_m;
  s.tail(model::kNumCoordinates).setConstant(spin);
  s(model::kNumCoordinates + model::kR) = spin * radius_m;
  return s;
}

/// The centre of mass of two equal craft in G: both displaced together, δρ_A = δρ_B = c, δρ̇_A = δρ̇_B = ċ.
Eigen::MatrixXd centre_of_mass_subspace(const model::RotatingFrameChart& chart) {
  Eigen::MatrixXd T = Eigen::MatrixXd::Zero(chart.size(), 6);
  for (int i = 0; i < 2; ++i) T.block<6, 6>(chart.craft_offset(i), 0).setIdentity();
  return T;
}

/// A free particle seen from a frame spinning at Ω about axis 3: c̈ = −2 Ω×ċ − Ω×(Ω×c).
Eigen::MatrixXd free_particle_in_rotating_frame(double spin) {
  Eigen::Matrix3d W;
  W << 0, -spin, 0, spin, 0, 0, 0, 0, 0;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6, 6);
  A.topRightCorner<3, 3>().setIdentity();
  A.bottomLeftCorner<3, 3>() = -W * W;
  A.bottomRightCorner<3, 3>() = -2.0 * W;
  return A;
}

struct Comparison {
  model::TwoCraftParameters p;
  model::RotatingFrameChart chart;
  RotatingFrameLinearization free;
  Linearization paper;
  Eigen::MatrixXd T;       // ∂z/∂x_paper, 26 × 22
  Eigen::VectorXd zs, xs;  // scales
};

Comparison make_comparison(const model::TwoCraftParameters& p) {
  model::RotatingFrameChart chart = model::paper_steady_spin_chart(p);
  const model::TwoCraftModel paper_model(p);
  Linearization paper = linearize_about_steady_spin(paper_model, 0.0);
  const Eigen::VectorXd u0 = model::to_n_craft_input(paper.trim.input());
  RotatingFrameLinearization free = linearize_in_rotating_frame(chart, u0);
  Eigen::MatrixXd T = paper_to_rotating_frame_tangent(chart, paper.trim.state(0.0), 0.0);
  const Eigen::VectorXd zs = chart.natural_scales(p.radius_m);
  const Eigen::VectorXd xs = paper_scales(p.radius_m, std::abs(p.spin_rate_rad_s));
  return {p, std::move(chart), std::move(free), std::move(paper), std::move(T), zs, xs};
}

TEST(RotatingFrameLinearization, HasTheExpectedSizeAndANominalAtRest) {
  const Comparison s = make_comparison(test_support::paper_table2());
  // Per craft: 3 + 3 positions and velocities, 3 tangent-space angles, 3 body rates, RW-3 (RW-1/2 are torque
  // sources with no state): 13, so 26 against the paper's 22 (18 + two wheel angles + two wheel rates).
  EXPECT_EQ(s.chart.size(), 26);
  EXPECT_LE(s.free.equilibrium_residual, 1e-12);
}

TEST(RotatingFrameLinearization, ThePaperLinearizationEmbedsExactly) {
  // ż = T ẋ along any solution, so to first order A_free T = T A_paper and B_free P = T B_paper (P orders the
  // paper's inputs as the N-craft model's). Checked in scaled coordinates, on every parameter set.
  for (const auto& named : test_support::parameter_sets()) {
    const Comparison s = make_comparison(named.parameters);
    const Eigen::MatrixXd Zi = s.zs.cwiseInverse().asDiagonal();
    const Eigen::MatrixXd X = s.xs.asDiagonal();
    const Eigen::MatrixXd lhs = Zi * s.free.A * s.T * X;
    const Eigen::MatrixXd rhs = Zi * s.T * s.paper.full.A * X;
    EXPECT_LE((lhs - rhs).norm(), 1e-11 * rhs.norm()) << named.name;

    Eigen::MatrixXd P = Eigen::MatrixXd::Zero(12, 12);
    for (int j = 0; j < 12; ++j) {
      model::InputVector<double> e = model::InputVector<double>::Zero();
      e(j) = 1.0;
      P.col(j) = model::to_n_craft_input(e);
    }
    const Eigen::MatrixXd b_free = Zi * s.free.B * P;
    const Eigen::MatrixXd b_paper = Zi * s.T * s.paper.full.B;
    EXPECT_LE((b_free - b_paper).norm(), 1e-11 * b_paper.norm()) << named.name;
  }
}

TEST(RotatingFrameLinearization, TheTangentMapIsTimeInvariantAndHasFullRank) {
  const Comparison s = make_comparison(test_support::paper_table2());
  const Eigen::MatrixXd later = paper_to_rotating_frame_tangent(s.chart, s.paper.trim.state(1234.5), 1234.5);
  EXPECT_LE((later - s.T).norm(), 1e-12 * s.T.norm());
  // The wheel angles do not exist in the free model; every other paper state maps to an independent direction.
  EXPECT_EQ(s.T.col(model::kDelta3).norm(), 0.0);
  EXPECT_EQ(s.T.col(model::kEpsilon3).norm(), 0.0);
  Eigen::MatrixXd scaled = s.zs.cwiseInverse().asDiagonal() * s.T * s.xs.asDiagonal();
  scaled.col(model::kDelta3).setZero();
  scaled.col(model::kEpsilon3).setZero();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled);
  EXPECT_EQ(svd.setThreshold(1e-10).rank(), 20);
}

TEST(RotatingFrameLinearization, TheCentreOfMassIsAFreeParticleInTheRotatingFrame) {
  const Comparison s = make_comparison(test_support::paper_table2());
  const Eigen::MatrixXd C = centre_of_mass_subspace(s.chart);
  const Eigen::MatrixXd Zi = s.zs.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd A_com = free_particle_in_rotating_frame(s.p.spin_rate_rad_s);
  const Eigen::MatrixXd lhs = Zi * s.free.A * C, rhs = Zi * C * A_com;
  EXPECT_LE((lhs - rhs).norm(), 1e-11 * rhs.norm());
}

std::vector<std::complex<double>> eigenvalues_of(const Eigen::MatrixXd& A) {
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues();
  std::vector<std::complex<double>> out(ev.data(), ev.data() + ev.size());
  return out;
}

TEST(RotatingFrameLinearization, SpectrumIsThePapersPlusWheelRatesPlusTheCentreOfMass) {
  // The paper's 20 states without the cyclic wheel angles, plus the centre of mass, span the free model's 26:
  // with V = [T without the δ3, ε3 columns, C], A_free V = V blockdiag(A_paper(20), A_com) and V is invertible, so
  // the free spectrum is exactly the paper's 18 eigenvalues, two zeros of the decoupled RW-3 rates, and the centre
  // of mass's 0, 0 (axial drift, a Jordan block) and ±iΩ, ±iΩ (in-plane drift seen from G, Jordan blocks).
  const Comparison s = make_comparison(test_support::paper_table2());
  std::vector<int> kept;
  for (int i = 0; i < kNumStates; ++i) {
    if (i != model::kDelta3 && i != model::kEpsilon3) kept.push_back(i);
  }
  Eigen::MatrixXd V(s.chart.size(), 26);
  for (int j = 0; j < 20; ++j)
    V.col(j) = s.T.col(kept[static_cast<std::size_t>(j)]) * s.xs(kept[static_cast<std::size_t>(j)]);
  V.rightCols(6) = centre_of_mass_subspace(s.chart);
  V.rightCols(6).leftCols(3) *= s.p.radius_m;                      // the centre of mass moved by r0
  V.rightCols(3) *= std::abs(s.p.spin_rate_rad_s) * s.p.radius_m;  // … or moving at Ω r0
  const Eigen::MatrixXd Vs = s.zs.cwiseInverse().asDiagonal() * V;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Vs);
  const double condition = svd.singularValues()(0) / svd.singularValues()(25);
  EXPECT_LT(condition, 10.0);  // scaled, V is far from singular: it is a change of coordinates

  // The spectrum, eigenvalue by eigenvalue: the simple eigenvalues of A_paper(18) to rounding, and clusters at
  // the multiple ones. A defective eigenvalue of multiplicity k moves by ~(ε‖A‖)^(1/k) under rounding, so the
  // clusters are counted within a radius, not matched one to one.
  const Eigen::MatrixXd A18 = s.paper.A;
  const double spin = std::abs(s.p.spin_rate_rad_s);
  const Eigen::MatrixXd As = s.zs.cwiseInverse().asDiagonal() * s.free.A * s.zs.asDiagonal();
  const auto free_ev = eigenvalues_of(As);
  const auto paper_ev = eigenvalues_of(A18);
  auto count_near = [](const std::vector<std::complex<double>>& ev, std::complex<double> at, double radius) {
    return std::count_if(ev.begin(), ev.end(), [&](auto l) { return std::abs(l - at) < radius; });
  };
  const double cluster = 1e-2 * spin;  // well below the 0.18 Ω between iΩ and the nearest other mode (7.1e-4 i)
  const std::complex<double> i_spin(0.0, spin);
  EXPECT_EQ(count_near(paper_ev, 0.0, cluster), 2);
  EXPECT_EQ(count_near(free_ev, 0.0, cluster), 2 + 2 + 2);
  EXPECT_EQ(count_near(paper_ev, i_spin, cluster), 2);
  EXPECT_EQ(count_near(free_ev, i_spin, cluster), 2 + 2);
  EXPECT_EQ(count_near(free_ev, -i_spin, cluster), 2 + 2);
  int simple = 0;
  for (const auto& l : paper_ev) {
    if (std::abs(l) < cluster || std::abs(l - i_spin) < cluster || std::abs(l + i_spin) < cluster) continue;
    ++simple;
    double nearest = 1e300;
    for (const auto& f : free_ev) nearest = std::min(nearest, std::abs(f - l));
    EXPECT_LE(nearest, 1e-10 * std::max(std::abs(l), spin)) << "paper eigenvalue " << l;
  }
  EXPECT_EQ(simple, 18 - 2 - 4);
}

}  // namespace
}  // namespace emff::linear
