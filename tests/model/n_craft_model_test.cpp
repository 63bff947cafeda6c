// The N-spacecraft inertial model: conservation of linear momentum, angular momentum
// (orbits, bodies, wheels) and energy, instantaneously (AutoDiff along the flow) and over long CVODE runs, N = 3, 4.
#include "emff/model/n_craft_model.hpp"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <random>
#include <unsupported/Eigen/AutoDiff>

#include "emff/sim/cvode_integrator.hpp"

namespace emff::model {
namespace {

using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;  // the type the model instantiates

struct Configuration {
  NCraftModel model;
  Eigen::VectorXd x, u;
};

/// N craft on a ring of radius 10 m with random attitudes, rates, wheel rates and dipoles; not identical.
Configuration random_configuration(int n, unsigned seed, double dipole_Am2, double motor_Nm) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<FreeCraftParameters> craft;
  for (int i = 0; i < n; ++i) {
    FreeCraftParameters p;
    p.mass_kg = 400.0 + 100.0 * i;
    p.inertia_kg_m2 = {6.0 + unit(rng), 7.0 + unit(rng), 10.0 + unit(rng)};
    p.wheel_axial_inertia_kg_m2 = {0.08, 0.1, 0.12};
    craft.push_back(p);
  }
  Configuration c{NCraftModel(craft), Eigen::VectorXd::Zero(16 * n), Eigen::VectorXd::Zero(6 * n)};
  for (int i = 0; i < n; ++i) {
    const double angle = 2.0 * std::numbers::pi * i / n;
    const int o = 16 * i;
    c.x.segment<3>(o) = Eigen::Vector3d(10.0 * std::cos(angle), 10.0 * std::sin(angle), 0.5 * unit(rng));
    c.x.segment<3>(o + 3) = 1e-3 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    Eigen::Vector4d q(unit(rng), unit(rng), unit(rng), unit(rng));
    c.x.segment<4>(o + 6) = q.normalized();
    c.x.segment<3>(o + 10) = 1e-2 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    c.x.segment<3>(o + 13) = 10.0 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    c.u.segment<3>(6 * i) = dipole_Am2 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
    c.u.segment<3>(6 * i + 3) = motor_Nm * Eigen::Vector3d(unit(rng), unit(rng), unit(rng));
  }
  return c;
}

/// Values and time derivatives (AutoDiff seeded with ẋ) of P, H and E.
struct Rates {
  Eigen::Vector3d P_dot, H_dot;
  double E_dot;
};
Rates rates(const Configuration& c) {
  Eigen::VectorXd xdot;
  c.model.state_derivative<double>(c.x, c.u, xdot);
  Eigen::Matrix<AD, Eigen::Dynamic, 1> x(c.x.size()), u(c.u.size());
  for (Eigen::Index i = 0; i < c.x.size(); ++i) x(i) = AD(c.x(i), Eigen::Matrix<double, 1, 1>(xdot(i)));
  for (Eigen::Index i = 0; i < c.u.size(); ++i) u(i) = AD(c.u(i), Eigen::Matrix<double, 1, 1>::Zero());
  const auto P = c.model.linear_momentum<AD>(x);
  const auto H = c.model.angular_momentum<AD>(x);
  const AD E = c.model.energy<AD>(x, u);
  Rates r;
  for (int k = 0; k < 3; ++k) {
    r.P_dot(k) = P(k).derivatives()(0);
    r.H_dot(k) = H(k).derivatives()(0);
  }
  r.E_dot = E.derivatives()(0);
  return r;
}

TEST(NCraftModel, MomentaAreConstantAlongTheFlowForAnyInternalLoads) {
  for (int n : {2, 3, 4}) {
    for (unsigned seed = 1; seed <= 5; ++seed) {
      // Dipoles and wheel motor torques are internal: P and H are conserved whatever they are.
      const Configuration c = random_configuration(n, seed, 2e4, 0.05);
      const Rates r = rates(c);
      // Scales: a dipole force ~3μ0μ²/(4πd⁴) ~ 1e-2 N, a torque ~ 0.1 N·m.
      EXPECT_LE(r.P_dot.norm(), 1e-14) << "N=" << n;
      EXPECT_LE(r.H_dot.norm(), 1e-13) << "N=" << n;
    }
  }
}

TEST(NCraftModel, EnergyIsConstantAlongTheFlowWithIdleMotors) {
  for (int n : {2, 3, 4}) {
    for (unsigned seed = 11; seed <= 15; ++seed) {
      const Configuration c = random_configuration(n, seed, 2e4, 0.0);
      EXPECT_LE(std::abs(rates(c).E_dot), 1e-14) << "N=" << n;
    }
  }
}

TEST(NCraftModel, LongRunsConserveMomentumAndEnergyToTheTolerance) {
  // Many body rotations (|ω| ~ 1e-2 rad/s over 5000 s) and wheel turns (10 rad/s): CVODE BDF, rtol 1e-11.
  for (int n : {3, 4}) {
    const Configuration c = random_configuration(n, 42 + static_cast<unsigned>(n), 2e3, 0.0);
    sim::OdeSystem system;
    system.size = c.model.state_size();
    system.rhs = [&](double, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> xdot) {
      Eigen::VectorXd out;
      c.model.state_derivative<double>(Eigen::VectorXd(x), c.u, out);
      xdot = out;
    };
    sim::IntegratorOptions options;
    options.relative_tolerance = 1e-11;
    options.absolute_tolerance = Eigen::VectorXd::Constant(system.size, 1e-13);
    options.max_steps = 1'000'000;
    std::vector<double> times;
    for (int k = 0; k <= 50; ++k) times.push_back(100.0 * k);
    const sim::IntegrationResult run = sim::integrate(system, c.x, times, options);
    ASSERT_TRUE(run.ok()) << run.message;
    const Eigen::Vector3d P0 = c.model.linear_momentum<double>(c.x), H0 = c.model.angular_momentum<double>(c.x);
    const double E0 = c.model.energy<double>(c.x, c.u);
    double kinetic = 0;  // energy scale: the rotational kinetic energy dominates
    for (int i = 0; i < n; ++i) kinetic += 0.5 * 0.1 * c.x.segment<3>(16 * i + 13).squaredNorm();
    for (Eigen::Index j = 0; j < run.states.cols(); ++j) {
      const Eigen::VectorXd x = run.states.col(j);
      EXPECT_LE((c.model.linear_momentum<double>(x) - P0).norm(), 1e-9) << "N=" << n << " t=" << run.times[j];
      EXPECT_LE((c.model.angular_momentum<double>(x) - H0).norm(), 1e-8 * (H0.norm() + 1)) << "N=" << n;
      EXPECT_LE(std::abs(c.model.energy<double>(x, c.u) - E0), 1e-8 * kinetic) << "N=" << n;
      for (int i = 0; i < n; ++i) EXPECT_NEAR(x.segment<4>(16 * i + 6).norm(), 1.0, 1e-9);
    }
  }
}

TEST(NCraftModel, TorqueSourceWheelsApplyAnExternalTorqueAndKeepTheirRate) {
  // Zero axial inertia on some wheels: their motor torque reaches the body with no reaction anywhere in the model,
  // so dH/dt = −Σ C_NB T_m over those wheels (the momentum wheels' torques stay internal), P stays constant, and the
  // torque-source wheel rates do not change.
  for (int n : {2, 3}) {
    Configuration c = random_configuration(n, 7 + static_cast<unsigned>(n), 2e4, 0.05);
    std::vector<FreeCraftParameters> craft = c.model.craft();
    for (auto& p : craft) p.wheel_axial_inertia_kg_m2 = {0.0, 0.0, 0.1};
    c.model = NCraftModel(craft);
    Eigen::Vector3d external = Eigen::Vector3d::Zero();
    for (int i = 0; i < n; ++i) {
      const Eigen::Matrix3d C = dcm_from_quaternion<double>(Eigen::Vector4d(c.x.segment<4>(16 * i + 6)));
      external -= C * Eigen::Vector3d(c.u(6 * i + 3), c.u(6 * i + 4), 0.0);
    }
    const Rates r = rates(c);
    EXPECT_LE(r.P_dot.norm(), 1e-14);
    EXPECT_LE((r.H_dot - external).norm(), 1e-13 + 1e-12 * external.norm()) << "N=" << n;
    Eigen::VectorXd xdot;
    c.model.state_derivative<double>(c.x, c.u, xdot);
    for (int i = 0; i < n; ++i) {
      EXPECT_EQ(xdot(16 * i + 13), 0.0);
      EXPECT_EQ(xdot(16 * i + 14), 0.0);
      EXPECT_NE(xdot(16 * i + 15), 0.0);
    }
  }
}

TEST(NCraftModel, RefusesBadParameters) {
  EXPECT_THROW(NCraftModel({FreeCraftParameters{}}), std::invalid_argument);
  FreeCraftParameters bad;
  bad.mass_kg = -1.0;
  EXPECT_THROW(NCraftModel({FreeCraftParameters{}, bad}), std::invalid_argument);
  FreeCraftParameters negative_wheel;
  negative_wheel.wheel_axial_inertia_kg_m2[1] = -0.1;
  EXPECT_THROW(NCraftModel({FreeCraftParameters{}, negative_wheel}), std::invalid_argument);
}

}  // namespace
}  // namespace emff::model

namespace emff::model {
namespace {

TEST(NCraftModel, TheExactJacobianMatchesCentralDifferences) {
  // A second route to ∂ẋ/∂x: central differences with steps of 1e-6 of each state's size. Their truncation error is
  // O(h²) and their rounding O(ε/h), so they agree with the exact Jacobian to about 1e-8 of each column's size.
  for (int n : {2, 3, 5}) {
    const Configuration c = random_configuration(n, 20 + n, 2e4, 1e-2);
    NCraftJacobianWorkspace workspace(c.model);
    Eigen::MatrixXd J(c.model.state_size(), c.model.state_size());
    c.model.state_jacobian(c.x, c.u, J, workspace);
    for (int k = 0; k < c.model.state_size(); ++k) {
      const double size = std::max(std::abs(c.x(k)), k % 16 < 3    ? 10.0
                                                     : k % 16 < 6  ? 1e-3
                                                     : k % 16 < 10 ? 1.0
                                                     : k % 16 < 13 ? 1e-2
                                                                   : 10.0);
      const double h = 1e-6 * size;
      Eigen::VectorXd plus = c.x, minus = c.x, f_plus, f_minus;
      plus(k) += h;
      minus(k) -= h;
      c.model.state_derivative<double>(plus, c.u, f_plus);
      c.model.state_derivative<double>(minus, c.u, f_minus);
      const Eigen::VectorXd difference = (f_plus - f_minus) / (2 * h);
      const double scale = std::max(J.col(k).cwiseAbs().maxCoeff(), difference.cwiseAbs().maxCoeff());
      EXPECT_LE((J.col(k) - difference).cwiseAbs().maxCoeff(), 1e-6 * scale + 1e-14) << "N = " << n << ", column " << k;
    }
  }
}

TEST(NCraftModel, AReusedWorkspaceGivesTheSameDerivative) {
  const Configuration c = random_configuration(4, 9, 2e4, 1e-2);
  Eigen::VectorXd expected;
  c.model.state_derivative<double>(c.x, c.u, expected);
  NCraftWorkspace<double> workspace(c.model);
  Eigen::VectorXd xdot(c.model.state_size());
  c.model.state_derivative<double>(c.x, c.u, xdot, workspace);
  c.model.state_derivative<double>(c.x, c.u, xdot, workspace);  // a reused workspace gives the same
  EXPECT_EQ((xdot - expected).cwiseAbs().maxCoeff(), 0.0);
  Eigen::VectorXd wrong(3);
  EXPECT_THROW(c.model.state_derivative<double>(wrong, c.u, expected), std::invalid_argument);
}

}  // namespace
}  // namespace emff::model
