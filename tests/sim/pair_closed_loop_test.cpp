// The nonlinear closed-loop right-hand side: on the nominal it reproduces the steady spin, its exact Jacobian
// there is A − BK of the independent linearization path, and saturation clamps as documented.
#include "emff/sim/pair_closed_loop.hpp"

#include <gtest/gtest.h>

#include "support/paper_design.hpp"

namespace emff::sim {
namespace {

using Fixture = test_support::PaperDesign;

TEST(PairClosedLoop, NominalSpinIsASolution) {
  Fixture f;
  const PairClosedLoop loop(f.model, f.gain);
  for (double t : {0.0, 1000.0, 54321.0}) {
    const model::StateVector<double> x0 = loop.trim().state(t);
    EXPECT_LE(loop.deviation(t, x0).norm(), 1e-12 * (1 + t * 1e-3));
    const model::StateVector<double> xdot = loop.state_derivative(t, x0);
    // ẋ0 = [q̇0; 0]: constant rates.
    EXPECT_LE((xdot.head<model::kNumCoordinates>() - x0.tail<model::kNumCoordinates>()).norm(), 1e-15);
    EXPECT_LE(xdot.tail<model::kNumCoordinates>().cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(PairClosedLoopJacobian, EqualsAMinusBKOnTheNominal) {
  // A second path: A and B come from linear::jacobians (34-direction AutoDiff of the open-loop model), K from the
  // Riccati solve; the closed loop's own 22-direction AutoDiff must give A − BK on the paper states.
  Fixture f;
  const PairClosedLoop loop(f.model, f.gain);
  const auto J = loop.jacobian(777.0, loop.trim().state(777.0));
  const auto index = linear::paper_state_indices();
  Eigen::MatrixXd J18(18, 18);
  for (int i = 0; i < 18; ++i)
    for (int j = 0; j < 18; ++j) J18(i, j) = J(index[i], index[j]);
  const Eigen::MatrixXd expected = f.lin.A - f.lin.B * f.design.lqr.K;
  EXPECT_LE((J18 - expected).cwiseAbs().maxCoeff(), 1e-9 * expected.cwiseAbs().maxCoeff());
}

TEST(PairClosedLoop, SaturationClampsEachCoilAndMotor) {
  Fixture f;
  const double dipole_limit = 2e4, torque_limit = 0.01;
  const PairClosedLoop loop(f.model, f.gain, ActuatorLimits{dipole_limit, torque_limit, std::nullopt, "", {}});
  model::StateVector<double> x = loop.trim().state(0.0);
  x(model::kR) *= 1.4;  // far off: the linear law asks for more than the limits
  const model::InputVector<double> u = loop.input(0.0, x);
  EXPECT_LE(u.head<6>().cwiseAbs().maxCoeff(), dipole_limit);
  EXPECT_LE(u.tail<6>().cwiseAbs().maxCoeff(), torque_limit);
  const PairClosedLoop unlimited(f.model, f.gain);
  EXPECT_GT(unlimited.input(0.0, x).head<6>().cwiseAbs().maxCoeff(), dipole_limit);
}

}  // namespace
}  // namespace emff::sim
