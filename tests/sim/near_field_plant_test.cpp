// The closed loop with a near-field plant : the controller designed on the far field, the plant's loads from
// the coils' exact fields. Over a run the total angular momentum changes only by the external impulse (the loads are
// internal), and with the feedback off and the dipoles held the energy from the vector potential is conserved: both
// check the near-field forces and torques against each other through the integrated motion.
#include <gtest/gtest.h>

#include <cmath>

#include "emff/control/lqr_weights.hpp"
#include "emff/control/steady_spin_lqr.hpp"
#include "emff/linear/linearize.hpp"
#include "emff/sim/closed_loop_run.hpp"
#include "emff/sim/initial_deviation.hpp"
#include "emff/sim/pair_plant.hpp"
#include "support/limit_use_checks.hpp"
#include "support/parameter_sets.hpp"

namespace emff::sim {
namespace {

struct NearFieldSystem {
  model::TwoCraftModel model{test_support::paper_table2()};
  linear::Linearization lin = linear::linearize_about_steady_spin(model, 0.0);
  model::CoilGeometry coils{0.75, 16, model::CoilQuadratureRule::kGaussLegendre};
};

TEST(NearFieldPlant, AngularMomentumChangesOnlyByTheExternalImpulseOverARun) {
  NearFieldSystem s;
  const auto design = control::design_steady_spin_lqr(s.lin, control::paper_lqr_weights(), "cheap");
  const PairPlant loop(s.model, s.lin, design.lqr.K, {}, s.coils);
  ASSERT_EQ(loop.loop().model().force_model(), model::ForceModel::kNearField);
  RunOptions o;
  o.start = Eigen::VectorXd::Zero(kInitialDeviations);
  o.start(model::kR) = 0.05 * s.lin.trim.radius_m;
  o.start(model::kBeta1) = 0.03;
  o.start(model::kPsi) = 0.01;
  o.horizon_s = 7200.0;
  o.linear = false;
  const RunResult r = run_closed_loop(loop, o);
  ASSERT_FALSE(r.outcome.solver_failed()) << r.outcome.solver_message;
  const AngularMomentumBudget& H = r.angular_momentum;
  EXPECT_GT(H.external_impulse_Nms.head<2>().norm(), 1e-4 * H.scale_Nms);
  EXPECT_LT(H.residual_Nms, 1e-8 * H.scale_Nms);
}

TEST(NearFieldPlant, WithTheDipolesHeldTheEnergyIsConserved) {
  NearFieldSystem s;
  const PairPlant off(s.model, s.lin, PairClosedLoop::Gain::Zero(), {}, s.coils);
  RunOptions o;
  o.start = InitialDeviation::radial(0.02 * s.lin.trim.radius_m).values;
  o.start(model::kAlpha3) = 0.03;  // in-plane attitude: the slow modes (the 4.2 rad/s nutation would need
                                   // a thousand times more steps)
  o.start(model::kBeta3) = -0.04;
  o.horizon_s = 3600.0;
  o.output_interval_s = 100.0;
  o.linear = false;
  o.integrator.relative_tolerance = 1e-12;
  o.perturbation.size = 0.0;
  o.bounds.separation_fraction = 0.95;
  const RunResult r = run_closed_loop(off, o);
  ASSERT_FALSE(r.outcome.solver_failed()) << r.outcome.solver_message;
  const model::StateVector<double> x0 = r.states.col(0);
  const double E0 = off.loop().model().total_energy<double>(x0, s.lin.trim.input());
  const double orbital = 2.0 * s.model.parameters().craft_a.total_mass_kg() * std::pow(s.lin.trim.radius_m, 2) *
                         s.lin.trim.spin_rate_rad_s * s.lin.trim.spin_rate_rad_s;  // 2 m r0² φ̇0², the energy's scale
  double worst = 0.0;
  for (Eigen::Index j = 0; j < r.states.cols(); ++j) {
    const model::StateVector<double> x = r.states.col(j);
    worst = std::max(worst, std::abs(off.loop().model().total_energy<double>(x, s.lin.trim.input()) - E0));
  }
  EXPECT_LT(worst, 1e-8 * orbital);
  // The near field's energy is not the far field's: the check above would fail on the wrong potential.
  EXPECT_GT(std::abs(s.model.total_energy<double>(x0, s.lin.trim.input()) - E0), 1e-4 * orbital);
}

}  // namespace
}  // namespace emff::sim

namespace emff::sim {
namespace {

TEST(Saturation, TheSummaryTimesMatchTheAppliedSignalsOnAFineGrid) {
  // The monitor counts time beyond each limit from the demand on its dense samples; a second count reads the applied
  // (clamped) input off a 0.25 s output grid: saturated where |u| sits on the limit. They must agree to a few samples.
  NearFieldSystem s;
  const auto design = control::design_steady_spin_lqr(s.lin, control::paper_lqr_weights(), "reasonable");
  ActuatorLimits limits;
  limits.dipole_Am2 = 1e5;
  limits.torque_Nm = 0.05;
  const PairPlant loop(s.model, s.lin, design.lqr.K, limits);
  RunOptions o;
  o.start = InitialDeviation::radial(0.35 * s.lin.trim.radius_m).values;
  o.horizon_s = 1200.0;
  o.initial_output_interval_s = 0.25;
  o.initial_output_until_s = 1200.0;
  const RunResult r = run_closed_loop(loop, o);
  ASSERT_FALSE(r.outcome.solver_failed());
  ASSERT_EQ(r.limit_use.size(), 12U);
  int saturated = 0;
  for (std::size_t a = 0; a < r.limit_use.size(); ++a) {
    const LimitUse& use = r.limit_use[a];
    if (test::expect_consistent_limit_use(r, static_cast<Eigen::Index>(a), use)) ++saturated;
  }
  EXPECT_GE(saturated, 4);  // both craft's coil 1 and RW-3 at least (the paper's 35 % run needs 4.4e5 A·m²)
  // The linear loop is not clamped: its demand exceeds the same limits, and its applied input does too.
  ASSERT_EQ(r.linear_limit_use.size(), 12U);
  EXPECT_GT(r.linear_limit_use[0].time_beyond_s, 0.0);
  EXPECT_GT(r.linear_inputs.row(0).cwiseAbs().maxCoeff(), *limits.dipole_Am2);
}

}  // namespace
}  // namespace emff::sim
