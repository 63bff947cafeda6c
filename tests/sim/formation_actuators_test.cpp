// A formation's actuators as built, through the same engine as the pair's (the pair's checks are in
// near_field_plant_test.cpp): per-craft limits clamp each coil and motor and are reported per actuator, the times
// beyond them agree with a second reading off the applied inputs, and with the coils' exact fields the total angular
// momentum still changes only by the torque sources' impulse.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "emff/sim/closed_loop_run.hpp"
#include "support/formation_setup.hpp"
#include "support/limit_use_checks.hpp"

namespace emff::sim {
namespace {

using test_support::formation_plant;
using test_support::paper_craft_on_a_line;

/// The pair's weights on three craft 15 m apart, the centre craft's RW-3 10⁴ times cheaper
/// (formation_closed_loop_test).
control::FormationLqrWeights three_craft_weights() {
  auto w = test_support::paper_weights_per_craft(3, 15.0);
  w.craft[1].motor_torque_per_N2m2.z() = 3e-4;
  return w;
}

/// The first craft 1.5 m outward, every attitude 10 mrad off.
Eigen::VectorXd outward_start(const FormationPlant& plant) {
  return plant.start({{"sc1.offset_x_m", -1.5},
                      {"sc1.attitude_x_rad", 0.01},
                      {"sc2.attitude_z_rad", 0.01},
                      {"sc3.attitude_y_rad", -0.01}});
}

TEST(FormationSaturation, EachCraftsLimitsClampItsActuatorsAndTheTimesMatchTheAppliedSignals) {
  ActuatorLimits limits;
  limits.dipole_Am2 = 5e4;  // the array's coils
  limits.craft.resize(3);
  limits.craft[1].torque_Nm = {0.05, 0.05, 0.5};  // the centre craft's own motors
  const FormationPlant plant =
      formation_plant(paper_craft_on_a_line(3, 15.0), three_craft_weights(), "reasonable", limits);
  RunOptions o;
  o.start = outward_start(plant);
  o.horizon_s = 600.0;
  o.initial_output_interval_s = 0.25;
  o.initial_output_until_s = 600.0;
  const RunResult r = run_closed_loop(plant, o);
  ASSERT_FALSE(r.outcome.solver_failed()) << r.outcome.solver_message;
  // Nine coils with the array's limit and the centre's three motors: twelve limited actuators, named by craft.
  ASSERT_EQ(r.limit_use.size(), 12u);
  int saturated = 0;
  for (const LimitUse& use : r.limit_use) {
    const auto channel = std::find_if(plant.input_channels().begin(), plant.input_channels().end(),
                                      [&](const InputChannel& c) { return c.name == use.actuator; });
    ASSERT_NE(channel, plant.input_channels().end()) << use.actuator;
    const auto row = static_cast<Eigen::Index>(channel - plant.input_channels().begin());
    EXPECT_EQ(use.limit, channel->kind == ActuatorKind::kDipole ? 5e4 : (channel->axis == 2 ? 0.5 : 0.05));
    if (channel->kind == ActuatorKind::kMotorTorque) {
      EXPECT_EQ(use.actuator.rfind("sc2.", 0), 0u) << use.actuator;
    }
    if (test::expect_consistent_limit_use(r, row, use)) ++saturated;
  }
  EXPECT_GE(saturated, 3)
      << "the 1.5 m start asks more than 5e4 A·m² of several coils and 0.5 N·m of the centre's RW-3";
  // The linear loop is not clamped: its demand passes the same limits.
  ASSERT_EQ(r.linear_limit_use.size(), 12u);
  EXPECT_GT(r.linear_inputs.cwiseAbs().maxCoeff(), 5e4);
}

TEST(FormationNearField, MomentumChangesOnlyByTheExternalImpulseUpToTheQuadraturesError) {
  // Each craft's near-field loads are integrated over its own wires, so Newton's third law holds only to the
  // quadrature's accuracy (docs/n-craft-model.md §6): the momentum budgets close to that, and tighten with the nodes.
  // Measured over this 1200 s run: H residual 1.2e-2 N·m·s with 8 nodes, 1.0e-8 with 16 (the default), against a
  // scale of 478; P drifts by 7.1e-4 and 5.1e-10 N·s against 16.7.
  std::vector<double> residual, drift;
  for (const int nodes : {8, 16}) {
    const model::CoilGeometry coils{0.75, nodes, model::CoilQuadratureRule::kGaussLegendre};
    const FormationPlant plant =
        formation_plant(paper_craft_on_a_line(3, 15.0), three_craft_weights(), "reasonable", {}, coils);
    ASSERT_EQ(plant.model().force_model(), model::ForceModel::kNearField);
    ASSERT_EQ(plant.description().force_model, model::ForceModel::kNearField);
    RunOptions o;
    o.start = outward_start(plant);
    o.horizon_s = 1200.0;
    o.linear = false;
    const RunResult r = run_closed_loop(plant, o);
    ASSERT_FALSE(r.outcome.solver_failed()) << r.outcome.solver_message;
    const AngularMomentumBudget& H = r.angular_momentum;
    EXPECT_GT(H.external_impulse_Nms.norm(), 1e-4 * H.scale_Nms);  // the RW-1/2 torque sources worked
    ASSERT_TRUE(r.linear_momentum.has_value());
    residual.push_back(H.residual_Nms / H.scale_Nms);
    drift.push_back(r.linear_momentum->change_Ns / r.linear_momentum->scale_Ns);
  }
  EXPECT_LT(residual[1], 1e-9);  // 16 nodes: the integration's own level
  EXPECT_LT(drift[1], 1e-9);
  EXPECT_GT(residual[0] / residual[1], 1e3);  // the residual was the quadrature's: doubling the nodes removes it
  EXPECT_GT(drift[0] / drift[1], 1e3);
}

}  // namespace
}  // namespace emff::sim
