// The rotating-frame deviation chart of the N-craft model: it is a chart (round trips), its dynamics g are the
// model's seen from the spinning frame (the same trajectories as the inertial integration), and g is time invariant.
#include "emff/model/rotating_frame.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <numbers>
#include <random>

#include "emff/model/steady_spin.hpp"
#include "emff/model/two_craft_mapping.hpp"
#include "emff/sim/cvode_integrator.hpp"
#include "support/parameter_sets.hpp"

namespace emff::model {
namespace {

/// A deviation of moderate size: 0.5 m, 1e-3 m/s, 0.1 rad, 1e-3 rad/s, 1 rad/s on the wheels.
Eigen::VectorXd random_deviation(const RotatingFrameChart& chart, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Eigen::VectorXd z(chart.size());
  for (int i = 0; i < chart.model().craft_count(); ++i) {
    const int o = chart.craft_offset(i);
    const int end = i + 1 < chart.model().craft_count() ? chart.craft_offset(i + 1) : chart.size();
    const double scale[4] = {0.5, 1e-3, 0.1, 1e-3};
    for (int k = o; k < o + 12; ++k) z(k) = scale[(k - o) / 3] * unit(rng);
    for (int k = o + 12; k < end; ++k) z(k) = unit(rng);
  }
  return z;
}

/// Three unequal craft at rest on a ring in the spinning frame (not an equilibrium; the chart does not need one).
RotatingFrameChart three_craft_chart() {
  std::vector<FreeCraftParameters> craft(3);
  craft[1].mass_kg = 450.0;
  craft[2].wheel_axial_inertia_kg_m2 = {0.0, 0.12, 0.1};
  const double spin = 2.0 * std::numbers::pi / 3600.0;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(48);
  for (int i = 0; i < 3; ++i) {
    const double angle = 2.0 * std::numbers::pi * i / 3.0;
    const Eigen::Vector3d r(10.0 * std::cos(angle), 10.0 * std::sin(angle), 0.3 * i);
    x.segment<3>(16 * i) = r;
    x.segment<3>(16 * i + 3) = Eigen::Vector3d(0, 0, spin).cross(r);
    const Eigen::Quaterniond q(Eigen::AngleAxisd(angle + 0.2 * i, Eigen::Vector3d(0.3, -0.2, 1.0).normalized()));
    x.segment<4>(16 * i + 6) = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z());
    x.segment<3>(16 * i + 10) = q.toRotationMatrix().transpose() * Eigen::Vector3d(0, 0, spin);
    x.segment<3>(16 * i + 13) = Eigen::Vector3d(5.0, -3.0, 100.0 * (i + 1));
  }
  return RotatingFrameChart(NCraftModel(craft), x, spin);
}

TEST(RotatingFrameChart, IsAChart) {
  for (const RotatingFrameChart& chart : {paper_steady_spin_chart(test_support::paper_table2()), three_craft_chart()}) {
    EXPECT_EQ(chart.size(), chart.model().craft_count() == 2 ? 26 : 3 * 15 - 1);
    for (unsigned seed = 1; seed <= 5; ++seed) {
      for (double t : {0.0, 777.7}) {
        const Eigen::VectorXd z = random_deviation(chart, seed);
        const Eigen::VectorXd x = chart.state<double>(z, t);
        EXPECT_LE((chart.deviation(x, t) - z).cwiseAbs().maxCoeff(), 1e-12) << "seed " << seed << " t " << t;
      }
    }
    EXPECT_EQ(chart.coordinate_name(0), "sc1.drho_x");
    EXPECT_EQ(chart.coordinate_name(chart.size() - 1),
              chart.model().craft_count() == 2 ? "sc2.dwheel_3" : "sc3.dwheel_3");
  }
}

TEST(RotatingFrameChart, RefusesAnAttitudeErrorOfPi) {
  const RotatingFrameChart chart = paper_steady_spin_chart(test_support::paper_table2());
  Eigen::VectorXd x = chart.state<double>(Eigen::VectorXd::Zero(chart.size()), 0.0);
  const Eigen::Vector4d q = x.segment<4>(6);  // turn craft 1 by π about body axis 1: q ⊗ (0, 1, 0, 0)
  x.segment<4>(6) = Eigen::Vector4d(-q(1), q(0), q(3), -q(2));
  EXPECT_THROW(chart.deviation(x, 0.0), std::domain_error);
}

TEST(RotatingFrameChart, DynamicsAreTimeInvariant) {
  const RotatingFrameChart chart = three_craft_chart();
  // Dipoles ~1e4 A·m² and motor torques ~1e-2 N·m; each kind of rate compared at its own size.
  Eigen::VectorXd u(18);
  for (int i = 0; i < 3; ++i) {
    u.segment<3>(6 * i) = Eigen::Vector3d(1.0, -0.5, 0.3 * i) * 1e4;
    u.segment<3>(6 * i + 3) = Eigen::Vector3d(0.01, -0.02, 0.005 * i);
  }
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const Eigen::VectorXd z = random_deviation(chart, seed);
    const Eigen::VectorXd g0 = chart.deviation_derivative<double>(z, u, 0.0);
    const Eigen::VectorXd g1 = chart.deviation_derivative<double>(z, u, 4321.0);
    for (int i = 0; i < 3; ++i) {
      for (int block = 0; block < 4; ++block) {
        const Eigen::Index o = chart.craft_offset(i) + 3 * block;
        EXPECT_LE((g1.segment<3>(o) - g0.segment<3>(o)).norm(), 1e-13 * g0.segment<3>(o).norm())
            << "craft " << i << " block " << block;
      }
    }
  }
}

TEST(RotatingFrameChart, ReducedDynamicsFollowTheInertialIntegration) {
  // From one perturbed state of the paper's array, integrate the inertial model and, separately, g in the chart;
  // map the inertial states into the chart at each output time: the two agree to the integration tolerance.
  const auto p = test_support::paper_table2();
  const RotatingFrameChart chart = paper_steady_spin_chart(p);
  const SteadySpin trim = steady_spin(p);
  Eigen::VectorXd u = to_n_craft_input(trim.input());
  u(1) += 0.05 * trim.dipole_Am2;  // transverse dipole on A
  u(5) = 2e-3;                     // RW-3 motor torque on A
  const Eigen::VectorXd z0 = 0.2 * random_deviation(chart, 3);

  std::vector<double> times;
  for (int k = 0; k <= 10; ++k) times.push_back(200.0 * k);
  sim::IntegratorOptions options;
  options.relative_tolerance = 1e-11;
  options.max_steps = 1'000'000;

  sim::OdeSystem inertial;
  inertial.size = chart.model().state_size();
  inertial.rhs = [&](double, Eigen::Ref<const Eigen::VectorXd> x, Eigen::Ref<Eigen::VectorXd> xdot) {
    Eigen::VectorXd out;
    chart.model().state_derivative<double>(Eigen::VectorXd(x), u, out);
    xdot = out;
  };
  options.absolute_tolerance = Eigen::VectorXd::Constant(inertial.size, 1e-13);
  const auto a = sim::integrate(inertial, chart.state<double>(z0, 0.0), times, options);
  ASSERT_TRUE(a.ok()) << a.message;

  sim::OdeSystem rotating;
  rotating.size = chart.size();
  rotating.rhs = [&](double, Eigen::Ref<const Eigen::VectorXd> z, Eigen::Ref<Eigen::VectorXd> zdot) {
    zdot = chart.deviation_derivative<double>(Eigen::VectorXd(z), u);
  };
  options.absolute_tolerance = Eigen::VectorXd::Constant(rotating.size, 1e-13);
  const auto b = sim::integrate(rotating, z0, times, options);
  ASSERT_TRUE(b.ok()) << b.message;

  for (std::size_t j = 0; j < times.size(); ++j) {
    const Eigen::VectorXd mapped =
        chart.deviation(Eigen::VectorXd(a.states.col(static_cast<Eigen::Index>(j))), times[j]);
    const Eigen::VectorXd direct = b.states.col(static_cast<Eigen::Index>(j));
    for (int i = 0; i < 2; ++i) {
      const int o = chart.craft_offset(i);
      EXPECT_LE((mapped.segment<3>(o) - direct.segment<3>(o)).norm(), 1e-7) << "t=" << times[j];          // m
      EXPECT_LE((mapped.segment<3>(o + 3) - direct.segment<3>(o + 3)).norm(), 1e-9) << "t=" << times[j];  // m/s
      EXPECT_LE((mapped.segment<3>(o + 6) - direct.segment<3>(o + 6)).norm(), 1e-7) << "t=" << times[j];  // rad
      EXPECT_LE((mapped.segment<3>(o + 9) - direct.segment<3>(o + 9)).norm(), 5e-9) << "t=" << times[j];  // rad/s
      EXPECT_NEAR(mapped(o + 12), direct(o + 12), 1e-8 * std::abs(trim.wheel_rate_rad_s)) << "t=" << times[j];
    }
  }
}

}  // namespace
}  // namespace emff::model
