// The AutoDiff linearization about the steady spin, checked against independent sources: central finite
// differences, the hand derivation in docs/closed-form-linearization.md (tests/support/closed_form_linearization.hpp),
// the paper's surviving constants c0..c5 (Eqs. 63-65), Eq. 70 and the closed-form eigenvalues (Eqs. 71-74).
#include "emff/linear/linearize.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "emff/linear/modal_analysis.hpp"
#include "emff/linear/physical_scales.hpp"
#include "support/closed_form_linearization.hpp"
#include "support/closed_form_of_model.hpp"
#include "support/parameter_sets.hpp"

namespace emff::linear {
namespace {

using test_support::ClosedFormParameters;

/// Entries of exact derivatives computed two ways agree to rounding of the largest term (~1e-16 × 1e3 terms).
constexpr double kExactAgreement = 1e-12;
/// Central differences with the per-variable steps below: truncation h² ~ 1e-12, rounding ε/h ~ 1e-10.
constexpr double kFiniteDifferenceAgreement = 1e-7;
/// Eigenvalue iteration on an 18×18 with two defective pairs (0 and ±iφ̇0): those split by ~√ε‖A‖.
constexpr double kEigenvalueAgreementRelativeToRadius = 1e-7;

using test_support::closed_form_parameters;

/// Every set of test_support::parameter_sets, with and without momentum storage, plus unequal I1A, I2A.
std::vector<test_support::NamedParameters> all_cases() {
  std::vector<test_support::NamedParameters> cases;
  auto sets = test_support::parameter_sets();
  sets.push_back({"asymmetric_body", test_support::asymmetric_body()});
  for (auto set : sets) {
    cases.push_back(set);
    set.parameters.wheel_stores_momentum = false;
    set.name += "_lumped_wheel";
    cases.push_back(set);
  }
  return cases;
}

/// Eqs. 63-64 write c2, c3 = −φ̇0 √(…) for φ̇0 > 0; the nominal dipole (Eq. 49) is |φ̇0| √(…) whatever the spin
/// sense, so for a clockwise spin c2 and c3 take the magnitude −|φ̇0| √(…) (docs/derivation.md §5).
test_support::PaperConstants paper_constants_for_either_spin_sense(const ClosedFormParameters& p) {
  auto c = test_support::paper_eq63_65_constants(p);
  if (p.spin_rate_rad_s < 0) {
    c.c2 = -c.c2;
    c.c3 = -c.c3;
  }
  return c;
}

double max_abs(const Eigen::MatrixXd& m) { return m.cwiseAbs().maxCoeff(); }

TEST(Linearize, IsTimeInvariantAlongTheNominal) {
  for (const auto& set : all_cases()) {
    const model::TwoCraftModel model(set.parameters);
    const double period = 2.0 * std::numbers::pi / std::abs(set.parameters.spin_rate_rad_s);
    const Linearization at0 = linearize_about_steady_spin(model, 0.0);
    for (double t : {0.21 * period, 0.5 * period, 7.3 * period}) {
      const Linearization at_t = linearize_about_steady_spin(model, t);
      // Angles of up to 46 rad enter sin/cos: allow their argument rounding (46 × 1e-16) on top.
      EXPECT_LE(max_abs(at_t.A - at0.A), 1e-11 * max_abs(at0.A)) << set.name << " t=" << t;
      EXPECT_LE(max_abs(at_t.B - at0.B), 1e-11 * max_abs(at0.B)) << set.name << " t=" << t;
    }
  }
}

TEST(Linearize, AgreesWithCentralFiniteDifferences) {
  for (const auto& set : all_cases()) {
    const model::TwoCraftModel model(set.parameters);
    const Linearization lin = linearize_about_steady_spin(model, 1234.5);
    const model::StateVector<double> x0 = lin.trim.state(1234.5);
    const model::InputVector<double> u0 = lin.trim.input();
    const PhysicalScales scales = physical_scales(lin.trim);
    // Per-variable steps: 1e-6 of each variable's physical scale (the wheel's rate scale is its own rate).
    model::StateVector<double> state_step;
    const auto index = paper_state_indices();
    for (int i = 0; i < kPaperStates; ++i) state_step(index[i]) = 1e-6 * scales.state(i);
    state_step(model::kDelta3) = state_step(model::kEpsilon3) = 1e-6;
    state_step(model::kNumCoordinates + model::kDelta3) = state_step(model::kNumCoordinates + model::kEpsilon3) =
        1e-6 * std::max(std::abs(lin.trim.wheel_rate_rad_s), std::abs(lin.trim.spin_rate_rad_s));
    // Compare in scaled units so every column has the same weight.
    Eigen::VectorXd full_scale(model::kNumStates);
    for (int i = 0; i < model::kNumStates; ++i) full_scale(i) = state_step(i) * 1e6;
    double worst = 0.0;
    for (int j = 0; j < model::kNumStates; ++j) {
      model::StateVector<double> plus = x0, minus = x0;
      plus(j) += state_step(j);
      minus(j) -= state_step(j);
      const Eigen::VectorXd column =
          (model.state_derivative(plus, u0) - model.state_derivative(minus, u0)) / (2.0 * state_step(j));
      const Eigen::VectorXd difference = (column - lin.full.A.col(j)).cwiseQuotient(full_scale) * full_scale(j);
      worst = std::max(worst, difference.cwiseAbs().maxCoeff());
    }
    for (int j = 0; j < model::kNumInputs; ++j) {
      const double h = 1e-6 * scales.input(j);
      model::InputVector<double> plus = u0, minus = u0;
      plus(j) += h;
      minus(j) -= h;
      const Eigen::VectorXd column = (model.state_derivative(x0, plus) - model.state_derivative(x0, minus)) / (2.0 * h);
      const Eigen::VectorXd difference = (column - lin.full.B.col(j)).cwiseQuotient(full_scale) * scales.input(j);
      worst = std::max(worst, difference.cwiseAbs().maxCoeff());
    }
    const Eigen::MatrixXd A_scaled = full_scale.cwiseInverse().asDiagonal() * lin.full.A * full_scale.asDiagonal();
    EXPECT_LE(worst, kFiniteDifferenceAgreement * max_abs(A_scaled)) << set.name;
  }
}

TEST(Linearize, SecondOrderFormMatchesTheHandDerivation) {
  for (const auto& set : all_cases()) {
    const model::TwoCraftModel model(set.parameters);
    const Linearization lin = linearize_about_steady_spin(model, 500.0);
    const auto expected = test_support::closed_form_second_order(closed_form_parameters(set.parameters));
    EXPECT_LE(max_abs(lin.second_order.M - expected.M), kExactAgreement * max_abs(expected.M)) << set.name;
    EXPECT_LE(max_abs(lin.second_order.C - expected.C), kExactAgreement * max_abs(expected.C)) << set.name;
    // K mixes N·m/rad rows with m²/s² rows: compare row by row.
    for (int i = 0; i < kPaperDofs; ++i) {
      const double row_scale = expected.K.row(i).cwiseAbs().maxCoeff();
      EXPECT_LE((lin.second_order.K.row(i) - expected.K.row(i)).cwiseAbs().maxCoeff(), 1e-10 * row_scale)
          << set.name << " K row " << i;
      const double f_scale = expected.F.row(i).cwiseAbs().maxCoeff();
      EXPECT_LE((lin.second_order.F.row(i) - expected.F.row(i)).cwiseAbs().maxCoeff(), kExactAgreement * f_scale)
          << set.name << " F row " << i;
    }
  }
}

TEST(Linearize, FirstOrderFormIsBuiltFromTheSecondOrderForm) {
  // Eqs. 67-68: A = [0 I; −M⁻¹K −M⁻¹C], B = [0; M⁻¹F] (Eq. 68 prints −M⁻¹F; with F on the right of Eq. 58 the
  // sign is +, docs/derivation.md §5).
  for (const auto& set : all_cases()) {
    const model::TwoCraftModel model(set.parameters);
    const Linearization lin = linearize_about_steady_spin(model, 0.0);
    const auto& so = lin.second_order;
    Eigen::MatrixXd A(kPaperStates, kPaperStates);
    A << Eigen::MatrixXd::Zero(9, 9), Eigen::MatrixXd::Identity(9, 9), -so.M.inverse() * so.K, -so.M.inverse() * so.C;
    Eigen::MatrixXd B(kPaperStates, model::kNumInputs);
    B << Eigen::MatrixXd::Zero(9, 12), so.M.inverse() * so.F;
    EXPECT_LE(max_abs(lin.A - A), kExactAgreement * max_abs(A)) << set.name;
    EXPECT_LE(max_abs(lin.B - B), kExactAgreement * max_abs(B)) << set.name;
  }
}

TEST(Linearize, GyrostiffeningAppearsAsSkewPlusMinusC4InTheDampingMatrix) {
  // Eq. 65: c4 = (2(I1A + I1D) + m r0²) φ̇0 in C(α1, α̇2) = −c4, C(α2, α̇1) = +c4, same for B (paper, after Eq. 65).
  for (const auto& set : test_support::parameter_sets()) {
    const model::TwoCraftModel model(set.parameters);
    const Linearization lin = linearize_about_steady_spin(model, 0.0);
    const auto c = test_support::paper_eq63_65_constants(closed_form_parameters(set.parameters));
    const auto& C = lin.second_order.C;
    for (int first : {model::kAlpha1, model::kBeta1}) {
      EXPECT_NEAR(C(first, first + 1), -c.c4, kExactAgreement * std::abs(c.c4)) << set.name;
      EXPECT_NEAR(C(first + 1, first), c.c4, kExactAgreement * std::abs(c.c4)) << set.name;
    }
    // The whole rotational block of C is skew-symmetric (gyroscopic), as is the translational one after
    // scaling rows by m (Coriolis): C(r, φ̇) = −2 r0 φ̇0, C(φ, ṙ) = +2 r0 φ̇0.
    const Eigen::MatrixXd rotational = C.bottomRightCorner<6, 6>();
    EXPECT_LE(max_abs(rotational + rotational.transpose()), kExactAgreement * std::abs(c.c4));
    const double coriolis = 2.0 * set.parameters.radius_m * set.parameters.spin_rate_rad_s;
    EXPECT_NEAR(C(model::kR, model::kPhi), -coriolis, kExactAgreement * std::abs(coriolis));
    EXPECT_NEAR(C(model::kPhi, model::kR), coriolis, kExactAgreement * std::abs(coriolis));
  }
}

TEST(Linearize, StiffnessMatchesTheSurvivingEntriesOfEq61) {
  // Eq. 61 as printed, with the two dimensional corrections documented in docs/derivation.md §5:
  // K(r,r) = −5 φ̇0² (printed −5 φ̇0) and every −c5 reads −c5 φ̇0.
  for (const auto& set : test_support::parameter_sets()) {
    const model::TwoCraftModel model(set.parameters);
    const Linearization lin = linearize_about_steady_spin(model, 0.0);
    const auto c = test_support::paper_eq63_65_constants(closed_form_parameters(set.parameters));
    const double spin = set.parameters.spin_rate_rad_s;
    const auto& K = lin.second_order.K;
    using namespace model;
    auto expect = [&](int i, int j, double value) {
      EXPECT_NEAR(K(i, j), value, 1e-10 * std::abs(value)) << set.name << " K(" << i << "," << j << ")";
    };
    expect(kR, kR, -5.0 * spin * spin);
    expect(kPhi, kPhi, -2.0 * c.c1);
    expect(kPhi, kAlpha3, c.c1);
    expect(kPhi, kBeta3, c.c1);
    expect(kPsi, kPsi, -4.0 * c.c1);
    expect(kPsi, kAlpha2, -c.c1);
    expect(kPsi, kBeta2, -c.c1);
    expect(kAlpha1, kAlpha1, -c.c5 * spin);
    expect(kAlpha2, kPsi, -3.0 * c.c0);
    expect(kAlpha2, kAlpha2, -(c.c5 * spin + 2.0 * c.c0));
    expect(kAlpha2, kBeta2, -c.c0);
    expect(kAlpha3, kPhi, 3.0 * c.c0);
    expect(kAlpha3, kAlpha3, -2.0 * c.c0);
    expect(kAlpha3, kBeta3, -c.c0);
    expect(kBeta1, kBeta1, -c.c5 * spin);
  }
}

TEST(Linearize, InputMatrixUsesTheConstantsC2AndC3) {
  // Eqs. 63-64: c2 is the radial force per unit mass per A·m², c3 the yaw/pitch torque per A·m².
  for (const auto& set : test_support::parameter_sets()) {
    const model::TwoCraftModel model(set.parameters);
    const Linearization lin = linearize_about_steady_spin(model, 0.0);
    const auto c = paper_constants_for_either_spin_sense(closed_form_parameters(set.parameters));
    const auto& F = lin.second_order.F;
    using namespace model;
    EXPECT_NEAR(F(kR, kMuA1), c.c2, kExactAgreement * std::abs(c.c2));
    EXPECT_NEAR(F(kR, kMuB1), c.c2, kExactAgreement * std::abs(c.c2));
    EXPECT_NEAR(F(kAlpha3, kMuA2), 2.0 * c.c3, kExactAgreement * std::abs(c.c3));
    EXPECT_NEAR(F(kAlpha3, kMuB2), c.c3, kExactAgreement * std::abs(c.c3));
    EXPECT_NEAR(F(kBeta3, kMuB2), 2.0 * c.c3, kExactAgreement * std::abs(c.c3));
    EXPECT_NEAR(F(kAlpha1, kTAm1), -1.0, kExactAgreement);
  }
}

TEST(Linearize, WheelSubsystemIsEq70AndDoesNotFeedBack) {
  for (const auto& set : test_support::parameter_sets()) {
    const model::TwoCraftModel model(set.parameters);
    const Linearization lin = linearize_about_steady_spin(model, 100.0);
    const auto cf = closed_form_parameters(set.parameters);
    const auto c = paper_constants_for_either_spin_sense(cf);
    const double ratio = cf.I3D / cf.I3A;
    const double c0p = c.c0 * ratio, c3p = c.c3 * ratio, I3p = (cf.I3A + cf.I3D) / cf.I3A;
    Eigen::Matrix<double, 2, 3> stiffness;
    stiffness << -3 * c0p, 2 * c0p, c0p, -3 * c0p, c0p, 2 * c0p;
    Eigen::Matrix<double, 2, 4> input;
    input << -2 * c3p, -c3p, I3p, 0, -c3p, -2 * c3p, 0, I3p;
    EXPECT_LE(max_abs(lin.wheels.stiffness - stiffness), kExactAgreement * max_abs(stiffness)) << set.name;
    EXPECT_LE(max_abs(lin.wheels.input - input), kExactAgreement * max_abs(input)) << set.name;
    // Eq. 70 has no other terms: the rest of the wheel rows vanish.
    Eigen::Matrix<double, 2, kPaperStates> other_states = lin.wheels.state_coupling;
    for (int col : {model::kPhi, model::kAlpha3, model::kBeta3}) other_states.col(col).setZero();
    EXPECT_LE(max_abs(other_states), kExactAgreement * max_abs(stiffness)) << set.name;
    // The spacecraft's 18 states do not depend on the wheel states (text after Eq. 69): exactly zero at the
    // nominal because the wheel momentum multiplies ω1, ω2, which vanish there.
    EXPECT_EQ(lin.wheel_to_spacecraft_coupling, 0.0) << set.name;
  }
}

/// Greedy nearest matching of two spectra; returns the worst distance.
double worst_match(std::vector<std::complex<double>> expected, std::vector<std::complex<double>> actual) {
  double worst = 0.0;
  for (const auto& e : expected) {
    auto best = std::min_element(actual.begin(), actual.end(),
                                 [&](auto a, auto b) { return std::abs(a - e) < std::abs(b - e); });
    worst = std::max(worst, std::abs(*best - e));
    actual.erase(best);
  }
  return worst;
}

TEST(Linearize, EigenvaluesMatchTheClosedForms) {
  for (const auto& set : all_cases()) {
    if (set.name.rfind("asymmetric", 0) == 0) continue;  // closed forms assume I1A = I2A
    const model::TwoCraftModel model(set.parameters);
    const Linearization lin = linearize_about_steady_spin(model, 0.0);
    const auto cf = closed_form_parameters(set.parameters);
    const auto expected = test_support::closed_form_eigenvalues(cf);
    Eigen::EigenSolver<Eigen::MatrixXd> solver(lin.A);
    std::vector<std::complex<double>> actual(solver.eigenvalues().data(), solver.eigenvalues().data() + kPaperStates);
    std::vector<std::complex<double>> wanted(expected.data(), expected.data() + kPaperStates);
    const double radius = solver.eigenvalues().cwiseAbs().maxCoeff();
    EXPECT_LE(worst_match(wanted, actual), kEigenvalueAgreementRelativeToRadius * radius) << set.name;
    // Sharper and free of the eigensolver's defective-pair error: each closed-form λ makes the quadratic
    // pencil λ²M + λC + K of the AutoDiff matrices singular.
    const auto& so = lin.second_order;
    for (const auto& lambda : wanted) {
      const Eigen::MatrixXcd pencil = lambda * lambda * so.M.cast<std::complex<double>>() +
                                      lambda * so.C.cast<std::complex<double>>() + so.K.cast<std::complex<double>>();
      // Row-equilibrate (rows mix units) before measuring singularity.
      Eigen::VectorXd row_norm(kPaperDofs);
      for (int i = 0; i < kPaperDofs; ++i) {
        row_norm(i) = std::abs(lambda) * std::abs(lambda) * so.M.row(i).cwiseAbs().sum() +
                      std::abs(lambda) * so.C.row(i).cwiseAbs().sum() + so.K.row(i).cwiseAbs().sum();
      }
      const Eigen::MatrixXcd equilibrated = row_norm.cwiseInverse().asDiagonal() * pencil;
      Eigen::JacobiSVD<Eigen::MatrixXcd> svd(equilibrated);
      EXPECT_LE(svd.singularValues().minCoeff(), 1e-12 * svd.singularValues().maxCoeff())
          << set.name << " λ=" << lambda;
    }
  }
}

TEST(Linearize, PaperEqs73And74HoldAndEq72NeedsI3A) {
  // Eq. 73 (the real pair) and Eq. 74 are right as printed. Eq. 72 prints I2A; the mode is the differential
  // yaw α3 − β3 about axis 3, so its inertia is I3A: raising I2A leaves it unchanged (limiting-case evidence).
  for (const auto& set : test_support::parameter_sets()) {
    const model::TwoCraftModel model(set.parameters);
    const Linearization lin = linearize_about_steady_spin(model, 0.0);
    const auto cf = closed_form_parameters(set.parameters);
    const auto printed = test_support::paper_eq72_74_eigenvalues(cf);
    Eigen::EigenSolver<Eigen::MatrixXd> solver(lin.A);
    std::vector<std::complex<double>> actual(solver.eigenvalues().data(), solver.eigenvalues().data() + kPaperStates);
    const double radius = solver.eigenvalues().cwiseAbs().maxCoeff();
    EXPECT_LE(worst_match({printed(2), printed(3), printed(4), printed(5)}, actual),
              kEigenvalueAgreementRelativeToRadius * radius)
        << set.name;
    const double corrected =
        std::abs(set.parameters.radius_m * set.parameters.spin_rate_rad_s) * std::sqrt(cf.mass_kg / (3.0 * cf.I3A));
    EXPECT_LE(worst_match({{0, corrected}, {0, -corrected}}, actual), kEigenvalueAgreementRelativeToRadius * radius);

    auto stiffer = set.parameters;
    stiffer.craft_a.body_inertia_kg_m2[1] = stiffer.craft_b.body_inertia_kg_m2[1] *= 1.3;
    Eigen::EigenSolver<Eigen::MatrixXd> solver2(linearize_about_steady_spin(model::TwoCraftModel(stiffer), 0.0).A);
    std::vector<std::complex<double>> actual2(solver2.eigenvalues().data(),
                                              solver2.eigenvalues().data() + kPaperStates);
    EXPECT_LE(worst_match({{0, corrected}}, actual2), kEigenvalueAgreementRelativeToRadius * radius);
  }
}

TEST(Linearize, SpectrumHasThePapersShape) {
  // Sec. IV.A: two at the origin, one strictly stable real, one strictly unstable real, the rest on the
  // imaginary axis, for the paper's parameters and the variations (and without momentum storage).
  for (const auto& set : all_cases()) {
    const model::TwoCraftModel model(set.parameters);
    const Linearization lin = linearize_about_steady_spin(model, 0.0);
    std::vector<std::string> names;
    for (int i = 0; i < kPaperDofs; ++i) names.push_back(model::coordinate_name(i));
    const ModalAnalysis modes = analyze_modes(lin.A, names, physical_scales(lin.trim).state);
    EXPECT_EQ(modes.count(ModeClass::kZero), 2) << set.name;
    EXPECT_EQ(modes.count(ModeClass::kUnstableReal), 1) << set.name;
    EXPECT_EQ(modes.count(ModeClass::kStableReal), 1) << set.name;
    EXPECT_EQ(modes.count(ModeClass::kOscillatory), 14) << set.name;
    // The unstable mode is the in-plane one the paper names: r with φ, α3, β3 (Sec. V, "radial divergence").
    for (const auto& mode : modes.modes) {
      if (mode.classification != ModeClass::kUnstableReal) continue;
      std::vector<std::string> dofs;
      for (const auto& p : mode.dominant) dofs.push_back(p.dof);
      EXPECT_NE(std::find(dofs.begin(), dofs.end(), "r"), dofs.end()) << set.name;
      EXPECT_EQ(std::find(dofs.begin(), dofs.end(), "psi"), dofs.end()) << set.name;
    }
  }
}

TEST(Linearize, EigenvaluesScaleLinearlyWithSpinRate) {
  // Sec. IV.A: "the 16 nonzero eigenvalues increase in magnitude as the spin rate increases". In fact every
  // term of A scales with φ̇0 (μ0² ∝ φ̇0², wheel rate ∝ φ̇0), so the spectrum is exactly proportional.
  const auto base = test_support::paper_table2();
  auto doubled = base;
  doubled.spin_rate_rad_s *= 2.0;
  Eigen::EigenSolver<Eigen::MatrixXd> s1(linearize_about_steady_spin(model::TwoCraftModel(base), 0.0).A);
  Eigen::EigenSolver<Eigen::MatrixXd> s2(linearize_about_steady_spin(model::TwoCraftModel(doubled), 0.0).A);
  std::vector<std::complex<double>> scaled, actual;
  for (int i = 0; i < kPaperStates; ++i) {
    scaled.push_back(2.0 * s1.eigenvalues()(i));
    actual.push_back(s2.eigenvalues()(i));
  }
  EXPECT_LE(worst_match(scaled, actual), kEigenvalueAgreementRelativeToRadius * s2.eigenvalues().cwiseAbs().maxCoeff());
}

TEST(Linearize, UnstableRateFallsTowardTheSpinRateAsTheRadiusGrows) {
  // Sec. IV.A says the unstable pole "increases in frequency as the nominal separation distance is increased".
  // At a fixed spin rate Eq. 73 itself says the opposite: λ15/φ̇0 → 1 from above as m r0² grows
  // (docs/derivation.md §7). Check the model's largest real eigenvalue at three radii against Eq. 73.
  double previous = INFINITY;
  for (double radius : {1.0, 7.5, 20.0}) {
    auto p = test_support::paper_table2();
    p.radius_m = radius;
    Eigen::EigenSolver<Eigen::MatrixXd> solver(linearize_about_steady_spin(model::TwoCraftModel(p), 0.0).A);
    const double unstable = solver.eigenvalues().real().maxCoeff() / p.spin_rate_rad_s;
    const double eq73 =
        test_support::paper_eq72_74_eigenvalues(closed_form_parameters(p))(2).real() / p.spin_rate_rad_s;
    EXPECT_NEAR(unstable, eq73, 1e-9);
    EXPECT_GT(unstable, 1.0);
    EXPECT_LT(unstable, previous);
    previous = unstable;
  }
}

TEST(Linearize, RemovingStoredMomentumRemovesTheGyrostiffening) {
  // Without RW-3 momentum the skew coefficient is the rigid body's (J3 − J1 − J2) φ̇0 with J = I_A + I_D,
  // docs/closed-form-linearization.md §7.2; the fast nutation pair (|λ| ≈ c4/J') disappears.
  auto p = test_support::paper_table2();
  p.wheel_stores_momentum = false;
  const Linearization lin = linearize_about_steady_spin(model::TwoCraftModel(p), 0.0);
  const auto& I = p.craft_a.body_inertia_kg_m2;
  const auto& D = p.craft_a.wheel_inertia_kg_m2;
  const double rigid = ((I[2] + D[2]) - (I[0] + D[0]) - (I[1] + D[1])) * p.spin_rate_rad_s;
  EXPECT_NEAR(lin.second_order.C(model::kAlpha1, model::kAlpha2), rigid, kExactAgreement * std::abs(rigid));
  EXPECT_EQ(lin.trim.wheel_rate_rad_s, 0.0);
  const auto stored = linearize_about_steady_spin(model::TwoCraftModel(test_support::paper_table2()), 0.0);
  const double c4 = test_support::paper_eq63_65_constants(closed_form_parameters(test_support::paper_table2())).c4;
  const double nutation = c4 / (I[0] + D[0]);
  Eigen::EigenSolver<Eigen::MatrixXd> with(stored.A), without(lin.A);
  EXPECT_NEAR(with.eigenvalues().cwiseAbs().maxCoeff(), nutation, 1e-3 * nutation);
  EXPECT_LT(without.eigenvalues().cwiseAbs().maxCoeff(), 0.02 * nutation);
}

TEST(Linearize, RefusesAPointThatIsNotAnEquilibrium) {
  // Drake's rule: a "linearization" about a non-equilibrium is meaningless. 1 % too much dipole is not a trim.
  const model::TwoCraftModel model(test_support::paper_table2());
  const model::SteadySpin trim = model::steady_spin(model.parameters());
  EXPECT_NO_THROW(require_relative_equilibrium(model, trim.state(10.0), trim.input()));
  model::InputVector<double> strong = trim.input();
  strong(model::kMuA1) *= 1.01;
  EXPECT_THROW(require_relative_equilibrium(model, trim.state(10.0), strong), std::logic_error);
}

}  // namespace
}  // namespace emff::linear
