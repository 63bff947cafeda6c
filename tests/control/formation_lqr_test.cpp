// The N-craft design against the paper's: the paper's pair, trimmed, linearized and designed through the
// formation path with Table 3's weights mapped onto each craft, has the paper design's closed-loop spectrum, plus the
// modes the mapping predicts (the centre of mass's six and the two RW-3 rates' zeros).
#include "emff/control/formation_lqr.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <complex>
#include <numbers>

#include "emff/control/steady_spin_lqr.hpp"
#include "emff/linear/linearize.hpp"
#include "emff/model/formation_trim.hpp"
#include "emff/model/two_craft_mapping.hpp"
#include "support/formation_setup.hpp"
#include "support/parameter_sets.hpp"

namespace emff::control {
namespace {

struct Pair {
  model::TwoCraftParameters p;
  model::NCraftModel model;
  model::FormationTrim trim;
  model::RotatingFrameChart chart;
  linear::FormationLinearization lin;
};

Pair pair_through_the_formation_path(const model::TwoCraftParameters& p) {
  model::FormationTrimRequest request;
  request.craft = model::n_craft_parameters(p);
  request.positions_m = {Eigen::Vector3d(p.radius_m, 0, 0), Eigen::Vector3d(-p.radius_m, 0, 0)};
  request.spin_rate_rad_s = p.spin_rate_rad_s;
  model::NCraftModel model(request.craft);
  model::FormationTrim trim = model::trim_formation(request);
  model::RotatingFrameChart chart = linear::formation_chart(model, trim);
  linear::FormationLinearization lin =
      linear::linearize_formation(chart, trim.input, linear::formation_input_scale(model, trim));
  return {p, std::move(model), std::move(trim), std::move(chart), std::move(lin)};
}

TEST(FormationLinearization, ThePairReducesToThePapersEighteenStates) {
  const Pair s = pair_through_the_formation_path(test_support::paper_table2());
  EXPECT_EQ(s.chart.size(), 26);
  ASSERT_EQ(s.lin.dropped.size(), 2u);  // the RW-3 rates
  EXPECT_EQ(s.chart.coordinate_name(s.lin.dropped[0]), "sc1.dwheel_3");
  EXPECT_EQ(s.chart.coordinate_name(s.lin.dropped[1]), "sc2.dwheel_3");
  EXPECT_EQ(s.lin.A.rows(), 18);
  EXPECT_LE(s.lin.centre_of_mass_residual, 1e-12);
  EXPECT_LE(s.lin.invariance_residual, 1e-12);
  EXPECT_TRUE(s.lin.controllability.controllable);
  // The reduced open loop is the paper's: the same 18 eigenvalues (simple ones to rounding).
  const linear::Linearization paper = linear::linearize_about_steady_spin(model::TwoCraftModel(s.p), 0.0);
  const Eigen::VectorXcd mine = Eigen::EigenSolver<Eigen::MatrixXd>(s.lin.A, false).eigenvalues();
  const Eigen::VectorXcd theirs = Eigen::EigenSolver<Eigen::MatrixXd>(paper.A, false).eigenvalues();
  const double spin = std::abs(s.p.spin_rate_rad_s);
  for (Eigen::Index k = 0; k < theirs.size(); ++k) {
    double nearest = 1e300;
    for (Eigen::Index j = 0; j < mine.size(); ++j) nearest = std::min(nearest, std::abs(mine(j) - theirs(k)));
    // Simple eigenvalues agree to rounding; the defective double ones (the two at 0, and the out-of-plane pair at
    // ±8.73e-4i, docs/derivation.md §3.5) move by about √(ε ρ(A) |λ|) in either matrix, so they get 1e-7 ρ(A).
    const double radius = theirs.cwiseAbs().maxCoeff();
    bool multiple = false;
    for (Eigen::Index j = 0; j < theirs.size(); ++j)
      multiple |= j != k && std::abs(theirs(j) - theirs(k)) < 1e-6 * radius;
    EXPECT_LE(nearest, multiple ? 1e-7 * radius : 1e-10 * std::max(std::abs(theirs(k)), spin)) << theirs(k);
  }
}

TEST(FormationLqr, ThePairsSpectrumIsThePapersAtEveryCostLevel) {
  for (const auto& named : test_support::parameter_sets()) {
    const Pair s = pair_through_the_formation_path(named.parameters);
    const linear::Linearization paper = linear::linearize_about_steady_spin(model::TwoCraftModel(s.p), 0.0);
    const FormationLqrWeights weights = test_support::paper_weights_per_craft(2, s.p.radius_m);
    for (const std::string level : {"cheap", "reasonable", "expensive"}) {
      const SteadySpinLqr paper_design = design_steady_spin_lqr(paper, paper_lqr_weights(), level);
      const FormationLqr design = design_formation_lqr(s.lin, s.chart, weights, level);
      const Eigen::VectorXcd& theirs = paper_design.lqr.closed_loop_eigenvalues;
      const Eigen::VectorXcd& full = design.closed_loop_eigenvalues;
      ASSERT_EQ(full.size(), 26);
      std::vector<bool> used(static_cast<std::size_t>(full.size()), false);
      for (Eigen::Index k = 0; k < theirs.size(); ++k) {
        Eigen::Index best = -1;
        double nearest = 1e300;
        for (Eigen::Index j = 0; j < full.size(); ++j) {
          if (!used[static_cast<std::size_t>(j)] && std::abs(full(j) - theirs(k)) < nearest) {
            nearest = std::abs(full(j) - theirs(k));
            best = j;
          }
        }
        used[static_cast<std::size_t>(best)] = true;
        EXPECT_LE(nearest, 1e-10 * std::abs(theirs(k))) << named.name << " " << level << " " << theirs(k);
      }
      // The other eight: the centre of mass's 0, 0, ±iΩ, ±iΩ and the RW-3 rates' 0, 0.
      const double spin = std::abs(s.p.spin_rate_rad_s);
      int zeros = 0, plus = 0, minus = 0;
      for (Eigen::Index j = 0; j < full.size(); ++j) {
        if (used[static_cast<std::size_t>(j)]) continue;
        const std::complex<double> l = full(j) / spin;
        if (std::abs(l) < 1e-12) ++zeros;
        if (std::abs(l - std::complex<double>(0, 1)) < 1e-12) ++plus;
        if (std::abs(l + std::complex<double>(0, 1)) < 1e-12) ++minus;
      }
      EXPECT_EQ(zeros, 4) << named.name << " " << level;
      EXPECT_EQ(plus, 2) << named.name << " " << level;
      EXPECT_EQ(minus, 2) << named.name << " " << level;
      EXPECT_LE(design.accounting_error, 1e-10) << named.name << " " << level;
    }
  }
}

}  // namespace
}  // namespace emff::control
