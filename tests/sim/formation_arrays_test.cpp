// Arrays beyond a line, as users write them: a triangle typed to six decimals, weights left to the array (Bryson's
// rule), and the closed loop from a start off the nominal.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "emff/control/formation_default_weights.hpp"
#include "emff/sim/closed_loop_run.hpp"
#include "support/formation_setup.hpp"

namespace emff::sim {
namespace {

using test_support::numbered_craft;

/// Three paper craft on an equilateral triangle of `side_m` sides, each coordinate rounded to `decimals` (or exact).
model::FormationTrimRequest triangle(double side_m, int decimals = -1) {
  return test_support::paper_craft_on_a_polygon(3, side_m, decimals);
}

/// Every family left to the array.
control::FormationLqrWeights weights_from_the_array(int craft) {
  control::FormationLqrWeights w;
  w.craft.assign(static_cast<std::size_t>(craft), control::CraftLqrWeights{});
  w.given.assign(static_cast<std::size_t>(craft), control::CraftWeightsGiven{});
  w.cost_levels = {{"cheap", 1e-2}, {"reasonable", 1.0}, {"expensive", 1e2}};
  return w;
}

TEST(FormationArrays, ATriangleTypedToSixDecimalsHasTheExactTrianglesDesign) {
  // Rounding moves each craft by up to 5e-7 m of 5.8 m: 1e-7 relative. The least-norm dipoles of the forces alone
  // then leave a spin-axis torque of 2.5e-9 of the gross dipole torque, which no RW-3 can hold; the trim's torque
  // rows choose dipoles without it. Trim and gain follow the positions to the rounding's order.
  const auto exact = sim::design_formation(triangle(10.0), weights_from_the_array(3), "reasonable");
  const auto typed = sim::design_formation(triangle(10.0, 6), weights_from_the_array(3), "reasonable");
  EXPECT_LE(typed->trim.torque_residual, 1e-12);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(typed->trim.dipole_B_Am2[i].norm(), exact->trim.dipole_B_Am2[i].norm(),
                1e-6 * exact->trim.dipole_B_Am2[i].norm());
  }
  const Eigen::MatrixXd& K = exact->design.lqr.K;
  const double change = (typed->design.lqr.K - K).norm() / K.norm();
  EXPECT_LE(change, 1e-5) << "gain change " << change << " for a 1e-7 change of the positions";
}

TEST(FormationArrays, BrysonsRuleIsOneOverEachLargestValueSquared) {
  // The paper's pair, 15 m apart: the trim dipole is Eq. 49's, (32π m r0⁵ Ω² / (3 μ0))^½ with r0 = 7.5 m.
  const model::FormationTrimRequest pair = test_support::paper_craft_on_a_line(2, 15.0);
  const model::FormationTrim trim = model::trim_formation(pair);
  const double m = pair.craft[0].mass_kg, spin = pair.spin_rate_rad_s, mu0 = 4e-7 * std::numbers::pi;
  const double eq49_Am2 = std::sqrt(32 * std::numbers::pi * m * std::pow(7.5, 5) * spin * spin / (3 * mu0));
  control::CraftActuatorMaxima limited;
  limited.dipole_Am2 = {1e4, std::nullopt, std::nullopt};  // below the trim dipole on coil 1 only
  limited.motor_torque_Nm = {std::nullopt, std::nullopt, 0.05};
  const auto maxima = control::array_bryson_maxima(trim, pair.craft, {limited, {}});
  const control::CraftLqrWeights a = control::bryson_weights(maxima[0]), b = control::bryson_weights(maxima[1]);
  EXPECT_NEAR(a.position_per_m2.x(), 1.0 / (1.5 * 1.5), 1e-12);  // 10 % of 15 m
  EXPECT_NEAR(a.velocity_s2_per_m2.y(), 1.0 / std::pow(1.5 * spin, 2), 1e-6 / std::pow(1.5 * spin, 2));
  EXPECT_NEAR(a.attitude_per_rad2.z(), 100.0, 1e-12);
  EXPECT_NEAR(b.dipole_per_A2m4.x(), 1.0 / (eq49_Am2 * eq49_Am2), 1e-9 / (eq49_Am2 * eq49_Am2));
  EXPECT_NEAR(a.dipole_per_A2m4.x(), 1e-8, 1e-20);  // the limit, where it is below the trim dipole
  EXPECT_NEAR(a.dipole_per_A2m4.y(), b.dipole_per_A2m4.y(), 1e-20);
  EXPECT_NEAR(a.motor_torque_per_N2m2.z(), 400.0, 1e-9);              // 1 / 0.05²
  EXPECT_NEAR(b.motor_torque_per_N2m2.z(), 1 / (0.14 * 0.14), 1e-9);  // the paper's wheels
  // The rate a motor at its largest reaches turning J through 0.1 rad from rest: θ̇ = √(T θ / (2 J)).
  const double J3 = pair.craft[0].inertia_kg_m2[2];
  EXPECT_NEAR(b.attitude_rate_s2_per_rad2.z(), 2 * J3 / (0.14 * 0.1), 1e-9);
}

TEST(FormationArrays, ThePlanarAndTheTiltedTriangleConvergeAtTheirDefaultsFromFivePercentAndATilt) {
  // 5 % of the spacing outward on one craft, 0.03 rad roll on it, the seeded perturbation on: every cost level.
  model::FormationTrimRequest tilted = triangle(10.0, 6);
  tilted.positions_m[0].z() = 3.0;  // craft 1 raised 3 m out of the others' plane
  for (const auto& [name, request] : {std::pair{"triangle", triangle(10.0, 6)}, std::pair{"tilted", tilted}}) {
    for (const char* level : {"cheap", "reasonable", "expensive"}) {
      std::shared_ptr<const DesignedFormation> design =
          sim::design_formation(request, weights_from_the_array(static_cast<int>(request.craft.size())), level);
      const FormationPlant plant(design, numbered_craft(static_cast<int>(request.craft.size())), {}, {});
      RunOptions o;
      o.start = plant.start({{"sc1.offset_x_m", 0.5}, {"sc1.attitude_x_rad", 0.03}});
      o.horizon_s = 36000;
      const RunResult r = run_closed_loop(plant, o);
      EXPECT_EQ(r.outcome.verdict, Verdict::kConverged) << name << " " << level << ": " << to_string(r.outcome.verdict);
    }
  }
}

}  // namespace
}  // namespace emff::sim

namespace emff::sim {
namespace {

model::FormationTrimRequest polygon(int craft) { return test_support::paper_craft_on_a_polygon(craft, 10.0); }

linear::FormationLinearization least_norm_linearization(const model::FormationTrimRequest& request) {
  const model::NCraftModel model(request.craft);
  const model::FormationTrim trim = model::trim_formation(request);
  const model::RotatingFrameChart chart = linear::formation_chart(model, trim);
  return linear::linearize_formation(chart, trim.input, linear::formation_input_scale(model, trim));
}

TEST(FormationArrays, TheStaircaseAndEveryEigenvaluesPbhAgreeOnTheSquaresUnreachableModes) {
  // The 10 m square's least-norm trim leaves modes no input reaches (docs/n-craft-control.md §5). The staircase
  // (what a large array's design uses) and the PBH test at every eigenvalue (what a small one's uses) must name the
  // same eigenvalues.
  const linear::FormationLinearization lin = least_norm_linearization(polygon(4));
  const auto test = [&](linear::ControllabilityTest t) {
    return linear::analyze_controllability(lin.A, lin.B, lin.reduced_scale, lin.input_scale, 1e-10, 1e-10, 1e-8, t);
  };
  const linear::ControllabilityReport stair = test(linear::ControllabilityTest::kStaircase);
  const linear::ControllabilityReport every = test(linear::ControllabilityTest::kEveryEigenvalue);
  EXPECT_FALSE(every.stabilizable);
  EXPECT_EQ(stair.stabilizable, every.stabilizable);
  ASSERT_EQ(stair.uncontrollable_eigenvalues.size(), every.uncontrollable_eigenvalues.size());
  EXPECT_EQ(stair.rank, lin.A.rows() - static_cast<Eigen::Index>(every.uncontrollable_eigenvalues.size()));
  const double spin = polygon(4).spin_rate_rad_s;
  for (const auto& lambda : every.uncontrollable_eigenvalues) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const auto& mu : stair.uncontrollable_eigenvalues) nearest = std::min(nearest, std::abs(mu - lambda));
    EXPECT_LT(nearest, 1e-6 * spin) << lambda;
  }
}

TEST(FormationArrays, TheStaircaseAndEveryEigenvaluesPbhAgreeOnAControllableTenCraftLine) {
  // 10 craft on a line, wheels at rest: 114 reduced states, above the automatic limit, so the design took the
  // staircase; the PBH test at every eigenvalue agrees that every mode is reached.
  model::FormationTrimRequest line = test_support::paper_craft_on_a_line(10, 7.5);
  line.wheel_momentum = model::WheelMomentumRule::kRestRelativeToBody;
  const linear::FormationLinearization lin = least_norm_linearization(line);
  ASSERT_GT(lin.A.rows(), linear::kEveryEigenvalueStateLimit);
  EXPECT_EQ(lin.controllability.test, linear::ControllabilityTest::kStaircase);
  EXPECT_TRUE(lin.controllability.controllable);
  EXPECT_EQ(lin.controllability.rank, lin.A.rows());
  const linear::ControllabilityReport every =
      linear::analyze_controllability(lin.A, lin.B, lin.reduced_scale, lin.input_scale, 1e-10, 1e-10, 1e-8,
                                      linear::ControllabilityTest::kEveryEigenvalue);
  EXPECT_TRUE(every.controllable);
}

}  // namespace
}  // namespace emff::sim
