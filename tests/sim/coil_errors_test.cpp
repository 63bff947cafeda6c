// The coils as built: a coil gain g scales every far-field load by g² (the law of two dipoles is bilinear), and a
// misaligned triad applies the rotated dipole, here rotated a second way (Rodrigues' formula written out) and fed
// to the model directly; both plants, and the plant is then one that differs from its design.
#include "emff/sim/coil_errors.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/io/scenario.hpp"
#include "emff/io/scenario_overrides.hpp"
#include "emff/model/n_craft_model.hpp"
#include "emff/sim/formation_plant.hpp"
#include "emff/sim/pair_closed_loop.hpp"
#include "support/paper_design.hpp"

namespace emff::sim {
namespace {

ActuatorLimits coils(double gain_a, std::array<double, 3> misalignment_a, double gain_b) {
  ActuatorLimits limits;
  limits.craft.resize(2);
  limits.craft[0].coil_gain = gain_a;
  limits.craft[0].coil_misalignment_rad = misalignment_a;
  limits.craft[1].coil_gain = gain_b;
  return limits;
}

TEST(CoilErrors, AGainOnBothCoilsScalesThePairsRadialLoadByItsSquare) {
  const test_support::PaperDesign d;
  const model::StateVector<double> x0 = model::steady_spin(d.model.parameters()).state(0.0);
  const int r_ddot = model::kNumCoordinates + model::kR;
  // The centripetal part alone: the trim without its dipoles.
  model::InputVector<double> no_dipoles = model::steady_spin(d.model.parameters()).input();
  no_dipoles.head<6>().setZero();
  const double centripetal = d.model.state_derivative(x0, no_dipoles)(r_ddot);
  ASSERT_GT(std::abs(centripetal), 1e-9);
  for (const double g : {0.9, 1.0, 1.05}) {
    const PairClosedLoop loop(d.model, PairClosedLoop::Gain::Zero(), coils(g, {0, 0, 0}, g));
    EXPECT_EQ(loop.plant_differs_from_design(), g != 1.0);
    // r̈(g) = centripetal − g² (the dipoles' pull, which balances it at g = 1).
    EXPECT_NEAR(loop.state_derivative(0.0, x0)(r_ddot), (1.0 - g * g) * centripetal, 1e-12 * std::abs(centripetal))
        << g;
  }
}

TEST(CoilErrors, AMisalignedTriadAppliesTheRotatedDipole) {
  const test_support::PaperDesign d;
  const model::SteadySpin trim = model::steady_spin(d.model.parameters());
  const model::StateVector<double> x0 = trim.state(0.0);
  const std::array<double, 3> phi = {0.02, -0.05, 0.01};
  const PairClosedLoop loop(d.model, PairClosedLoop::Gain::Zero(), coils(1.02, phi, 1.0));
  // R = I + sin θ [k]× + (1 − cos θ) [k]×², k = φ/θ.
  const Eigen::Vector3d axis = Eigen::Vector3d(phi[0], phi[1], phi[2]).normalized();
  const double theta = Eigen::Vector3d(phi[0], phi[1], phi[2]).norm();
  Eigen::Matrix3d k;
  k << 0, -axis(2), axis(1), axis(2), 0, -axis(0), -axis(1), axis(0), 0;
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() + std::sin(theta) * k + (1 - std::cos(theta)) * k * k;
  model::InputVector<double> applied = trim.input();
  applied.head<3>() = 1.02 * R * trim.input().head<3>();
  const model::StateVector<double> expected = d.model.state_derivative(x0, applied);
  const model::StateVector<double> got = loop.state_derivative(0.0, x0);
  for (int i = 0; i < model::kNumStates; ++i)
    EXPECT_NEAR(got(i), expected(i), 1e-12 * (1 + std::abs(expected(i)))) << i;
  // The law's command is the trim's: the error is the coils', after the law.
  EXPECT_EQ(loop.demand(0.0, x0), trim.input());
}

TEST(CoilErrors, AGainOnEveryCraftOfAFormationScalesEveryAccelerationByItsSquare) {
  const std::string path = std::string(EMFF_SOURCE_DIR) + "/scenarios/collinear_three.toml";
  const ensemble::ClosedLoopCase nominal = ensemble::prepare_case(io::load_scenario(path), "");
  std::vector<io::Override> overrides;
  for (const char* name : {"west", "centre", "east"}) {
    overrides.push_back(io::number_override(std::string("spacecraft.") + name + ".coil_gain", 1.1, "test"));
  }
  const ensemble::ClosedLoopCase built = ensemble::with_scenario(nominal, io::load_scenario(path, overrides));
  EXPECT_FALSE(nominal.plant->plant_differs_from_design());
  EXPECT_TRUE(built.plant->plant_differs_from_design());
  const Eigen::VectorXd x0 = nominal.plant->initial_state(Eigen::VectorXd::Zero(nominal.plant->start_size()));
  Eigen::VectorXd f1(x0.size()), f2(x0.size());
  nominal.plant->system().rhs(0.0, x0, f1);
  built.plant->system().rhs(0.0, x0, f2);
  // The centre craft of the line feels no net force (to rounding): the scale is the outer craft's acceleration.
  auto acceleration = [](const Eigen::VectorXd& f, int i) -> Eigen::Vector3d {
    return f.segment<3>(model::CraftStateLayout::start(i) + model::CraftStateLayout::kVelocity);
  };
  const double scale = std::max(acceleration(f1, 0).norm(), acceleration(f1, 2).norm());
  ASSERT_GT(scale, 0.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT((acceleration(f2, i) - 1.21 * acceleration(f1, i)).norm(), 1e-12 * scale) << i;
  }
}

}  // namespace
}  // namespace emff::sim

#include "emff/sim/closed_loop_run.hpp"
#include "emff/sim/initial_deviation.hpp"
#include "emff/sim/pair_plant.hpp"

namespace emff::sim {
namespace {

// Coils off the centre of mass: the loads act between the coils' centres, and each craft's torque about its centre of
// mass gains its force's moment. The loads stay internal, so the total angular momentum is conserved exactly (in the
// far field, a dipole pair's torques about any point balance): a missing or wrong lever-arm moment breaks the budget.
TEST(CoilOffsets, ThePairsAngularMomentumIsConservedWithItsCoilsOffTheCentreOfMass) {
  const test_support::PaperDesign d;
  ActuatorLimits limits;
  limits.craft.resize(2);
  limits.craft[0].coil_offset_m = {0.2, -0.1, 0.05};
  limits.craft[1].coil_offset_m = {-0.05, 0.15, 0.0};
  const PairPlant plain(d.model, d.lin, d.gain);
  const PairPlant offset(d.model, d.lin, d.gain, limits);
  EXPECT_TRUE(offset.plant_differs_from_design());
  RunOptions o;
  o.start = InitialDeviation::radial(0.05 * 7.5).values;
  o.start(model::kAlpha1) = 0.02;
  o.horizon_s = 7200.0;
  o.linear = false;
  const RunResult r = run_closed_loop(offset, o), reference = run_closed_loop(plain, o);
  ASSERT_FALSE(r.outcome.solver_failed()) << r.outcome.solver_message;
  // H(end) − H(start) − the transverse motors' impulse (RW-1 and RW-2 are torque sources, outside the array).
  EXPECT_LT(r.angular_momentum.residual_Nms, 1e-8 * r.angular_momentum.scale_Nms);
  // And the offsets change the run (the lever arms' moments are felt), while zero offsets change nothing.
  EXPECT_GT((r.final_state - reference.final_state).norm(), 1e-6);
  ActuatorLimits zero;
  zero.craft.resize(2);
  const PairPlant none(d.model, d.lin, d.gain, zero);
  EXPECT_FALSE(none.plant_differs_from_design());
  EXPECT_EQ(run_closed_loop(none, o).final_state, reference.final_state);
}

TEST(CoilOffsets, AFormationsAngularAndLinearMomentaAreConservedWithItsCoilsOffTheCentreOfMass) {
  const std::string path = std::string(EMFF_SOURCE_DIR) + "/scenarios/triangle.toml";
  const ensemble::ClosedLoopCase nominal = ensemble::prepare_case(io::load_scenario(path), "");
  // The triangle's file gives no coil_offset_m: the whole arrays, b's the other way.
  std::vector<io::Override> whole;
  for (const char* name : {"a", "b", "c"}) {
    const double sign = name[0] == 'b' ? -1.0 : 1.0;
    whole.push_back(io::parse_override(
        fmt::format("spacecraft.{}.coil_offset_m=[{},{},{}]", name, 0.1 * sign, 0.2 * sign, 0.3 * sign)));
  }
  const ensemble::ClosedLoopCase c = ensemble::with_scenario(nominal, io::load_scenario(path, whole));
  EXPECT_TRUE(c.plant->plant_differs_from_design());
  RunOptions o = c.run_options();
  o.start = c.scenario_start();
  o.horizon_s = 3600.0;
  o.linear = false;
  const RunResult r = run_closed_loop(*c.plant, o);
  ASSERT_FALSE(r.outcome.solver_failed()) << r.outcome.solver_message;
  EXPECT_LT(r.angular_momentum.residual_Nms, 1e-8 * r.angular_momentum.scale_Nms);
  ASSERT_TRUE(r.linear_momentum.has_value());
  EXPECT_LT(r.linear_momentum->change_Ns, 1e-8 * r.linear_momentum->scale_Ns);
}

}  // namespace
}  // namespace emff::sim
