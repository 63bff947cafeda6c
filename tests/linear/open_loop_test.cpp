// Open-loop analysis of the paper's system (Sec. IV.A-B): the paper reports rank 18 (Eq. 76) and hence
// stabilizability; the mode classes follow Sec. IV.A. Checked for Table 2, the variations, and without stored
// momentum.
#include "emff/linear/open_loop.hpp"

#include <gtest/gtest.h>

#include "support/parameter_sets.hpp"

namespace emff::linear {
namespace {

TEST(OpenLoop, PaperSystemIsControllableWithRank18) {
  auto sets = test_support::parameter_sets();
  auto lumped = test_support::paper_table2();
  lumped.wheel_stores_momentum = false;
  sets.push_back({"table2_lumped_wheel", lumped});
  for (const auto& set : sets) {
    const OpenLoopAnalysis a = analyze_open_loop(model::TwoCraftModel(set.parameters));
    EXPECT_EQ(a.controllability.rank, 18) << set.name;
    EXPECT_TRUE(a.controllability.controllable) << set.name;
    EXPECT_TRUE(a.controllability.stabilizable) << set.name;
    EXPECT_TRUE(a.controllability.uncontrollable_eigenvalues.empty()) << set.name;
    EXPECT_EQ(a.controllability.pbh.size(), 18u) << set.name;
    // The closest call must still be orders of magnitude above the stated tolerance, or "controllable" would
    // hang on the tolerance choice.
    double smallest = INFINITY;
    for (const auto& t : a.controllability.pbh) smallest = std::min(smallest, t.relative_margin);
    EXPECT_GT(smallest, 1e3 * kOpenLoopPbhTolerance) << set.name;
  }
}

TEST(OpenLoop, RadialInputsAloneCannotStabilizeTheYawModes) {
  // A negative case the PBH test must catch: with only the two radial coils (μA1, μB1) the differential yaw
  // α3 − β3 feels no first-order torque (the torque of Eq. 26 needs a transverse dipole component), so that mode
  // is uncontrollable; the rigid rotation about z (zero eigenvalues) is also out of reach.
  const OpenLoopAnalysis a = analyze_open_loop(model::TwoCraftModel(test_support::paper_table2()));
  Eigen::MatrixXd B_radial = Eigen::MatrixXd::Zero(kPaperStates, 2);
  B_radial.col(0) = a.linearization.B.col(model::kMuA1);
  B_radial.col(1) = a.linearization.B.col(model::kMuB1);
  const ControllabilityReport r =
      analyze_controllability(a.linearization.A, B_radial, a.scales.state, a.scales.input.head(2),
                              kOpenLoopPbhTolerance, kOpenLoopRankTolerance);
  EXPECT_FALSE(r.controllable);
  EXPECT_FALSE(r.stabilizable);
  EXPECT_LT(r.rank, 18);
  // The differential yaw frequency r0 φ̇0 √(m/(3 I3A)) (Eq. 72 corrected) is among the uncontrollable ones.
  const auto& p = test_support::paper_table2();
  const double yaw =
      p.radius_m * p.spin_rate_rad_s * std::sqrt(p.craft_a.total_mass_kg() / (3.0 * p.craft_a.body_inertia_kg_m2[2]));
  bool found = false;
  for (const auto& e : r.uncontrollable_eigenvalues) found = found || std::abs(std::abs(e.imag()) - yaw) < 1e-9 * yaw;
  EXPECT_TRUE(found);
}

TEST(OpenLoop, ModesNameTheirDegreesOfFreedom) {
  const OpenLoopAnalysis a = analyze_open_loop(model::TwoCraftModel(test_support::paper_table2()));
  ASSERT_EQ(a.modes.modes.size(), 18u);
  for (const auto& m : a.modes.modes) {
    ASSERT_FALSE(m.dominant.empty());
    double total = 0;
    for (const auto& p : m.dominant) total += p.share;
    EXPECT_LE(total, 1.0 + 1e-12);
    // The differential yaw mode involves only α3 and β3 (antisymmetric in-plane, closed-form-linearization.md §9.2).
    const auto& table2 = test_support::paper_table2();  // r0 φ̇0 √(m/(3 I3A)), closed-form-linearization.md §9.2
    const double yaw = table2.radius_m * table2.spin_rate_rad_s *
                       std::sqrt(table2.craft_a.total_mass_kg() / (3.0 * table2.craft_a.body_inertia_kg_m2[2]));
    if (std::abs(std::abs(m.eigenvalue.imag()) - yaw) < 1e-6 * yaw) {
      ASSERT_EQ(m.dominant.size(), 2u);
      for (const auto& p : m.dominant) EXPECT_TRUE(p.dof == "alpha3" || p.dof == "beta3") << p.dof;
    }
  }
}

}  // namespace
}  // namespace emff::linear
