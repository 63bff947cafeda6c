// The N-craft model with near-field coils (NCraftModel::with_near_field), each check against something that does not
// share the model's assembly of the loads:
//  - for the paper's pair, the N-craft accelerations are those implied by the paper model's near-field loads
//    (TwoCraftModel::with_near_field: spherical coordinates, Euler angles, a dependent craft B);
//  - far apart, its forces and torques tend to the point dipoles', the difference falling as (R/d)²;
//  - an open-loop run conserves momentum, angular momentum and the vector potential's energy to the bound that the
//    quadrature's own error estimate (coil_triad_loads_with_error) sets;
//  - its exact AutoDiff Jacobian matches central differences;
//  - bad coils are refused.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <limits>
#include <random>
#include <unsupported/Eigen/AutoDiff>
#include <vector>

#include "emff/model/n_craft_model.hpp"
#include "emff/model/steady_spin.hpp"
#include "emff/model/two_craft_mapping.hpp"
#include "emff/model/two_craft_model.hpp"
#include "emff/physics/coil_triad.hpp"
#include "emff/physics/rotations.hpp"
#include "emff/sim/formation_simulation.hpp"
#include "support/parameter_sets.hpp"

// A namespace of its own: the unity build joins this file with n_craft_model_test.cpp and others.
namespace emff::model::n_craft_near_field_test {
namespace {

using L = CraftStateLayout;
using I = CraftInputLayout;

constexpr double kCoilRadius_m = 0.75;  // the paper's coils (Sec. V)

CoilGeometry coils(int nodes, CoilQuadratureRule rule = CoilQuadratureRule::kGaussLegendre) {
  CoilGeometry c;
  c.radius_m = kCoilRadius_m;
  c.quadrature_nodes = nodes;
  c.rule = rule;
  return c;
}

/// Three craft that are not alike.
std::vector<FreeCraftParameters> three_craft() {
  std::vector<FreeCraftParameters> craft(3);
  craft[0].mass_kg = 420.0;
  craft[0].inertia_kg_m2 = {6.1, 7.3, 9.8};
  craft[1].mass_kg = 515.0;
  craft[1].inertia_kg_m2 = {7.9, 6.4, 10.6};
  craft[1].wheel_axial_inertia_kg_m2 = {0.0, 0.0, 0.1};  // RW-1 and RW-2 as torque sources, like the paper's
  craft[2].mass_kg = 608.9;
  craft[2].inertia_kg_m2 = {7.08, 7.08, 10.0};
  craft[2].wheel_axial_inertia_kg_m2 = {0.08, 0.1, 0.12};
  return craft;
}

/// A state of `model` with craft i at centres[i], random attitudes and dipoles on every coil; rates scaled by `rates`.
struct Configuration {
  Eigen::VectorXd x, u;
};
Configuration random_configuration(const NCraftModel& model, const std::vector<Eigen::Vector3d>& centres, unsigned seed,
                                   double dipole_Am2, double rates) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Configuration c{Eigen::VectorXd::Zero(model.state_size()), Eigen::VectorXd::Zero(model.input_size())};
  for (int i = 0; i < model.craft_count(); ++i) {
    const int o = L::start(i);
    c.x.segment<3>(o + L::kPosition) = centres[static_cast<std::size_t>(i)];
    // One draw per statement: the order of a constructor's arguments' evaluation is unspecified.
    for (int k = 0; k < 3; ++k) c.x(o + L::kVelocity + k) = 1e-3 * rates * unit(rng);
    Eigen::Vector4d q;
    for (int k = 0; k < 4; ++k) q(k) = unit(rng);
    c.x.segment<4>(o + L::kQuaternion) = q.normalized();
    for (int k = 0; k < 3; ++k) c.x(o + L::kBodyRate + k) = 1e-2 * rates * unit(rng);
    for (int k = 0; k < 3; ++k) c.x(o + L::kWheelRate + k) = 10.0 * rates * unit(rng);
    for (int k = 0; k < 3; ++k) c.u(I::start(i) + I::kDipole + k) = dipole_Am2 * (0.3 + 0.7 * std::abs(unit(rng)));
    for (int k = 0; k < 3; ++k) {
      if (unit(rng) < 0) c.u(I::start(i) + I::kDipole + k) *= -1.0;
    }
  }
  return c;
}

Eigen::VectorXd rates_of(const NCraftModel& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
  Eigen::VectorXd xdot;
  model.state_derivative<double>(x, u, xdot);
  return xdot;
}

/// Craft i's pose for the coil functions, read from an N-craft state.
physics::CoilTriadPose<double> pose(const Eigen::VectorXd& x, const Eigen::VectorXd& u, int i) {
  return {dcm_from_quaternion<double>(Eigen::Vector4d(x.segment<4>(L::start(i) + L::kQuaternion))),
          x.segment<3>(L::start(i) + L::kPosition), u.segment<3>(I::start(i) + I::kDipole), kCoilRadius_m};
}

// ---------------------------------------------------------------------------------------------------------------
// 1. The paper's pair: a second formulation of the same loads.

TEST(NCraftNearField, ThePaperPairsAccelerationsAreThoseOfTheTwoCraftModelsNearFieldLoads) {
  const TwoCraftParameters p = test_support::paper_table2();
  const TwoCraftModel paper = TwoCraftModel(p).with_near_field(coils(16));
  const NCraftModel free_far(n_craft_parameters(p));
  const NCraftModel free = free_far.with_near_field(coils(16));
  const SteadySpin trim = steady_spin(p);
  const std::vector<FreeCraftParameters>& craft = free.craft();
  // Off-nominal attitudes, an out-of-plane position, dipoles on all three coils of both craft and motor torques, at
  // the paper's 20 R and at 4 R (r = 1.5 m), where the near field differs from the dipoles by tens of percent.
  struct Case {
    double radius_m, psi, time_s;
    Eigen::Vector3d alpha, beta;
    double mu[6];
  };
  const Case cases[] = {
      {7.5, 0.0, 0.0, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {1.0, 0.0, 0.0, 1.0, 0.0, 0.0}},  // the trim itself
      {7.5, 0.12, 345.0, {0.31, -0.22, 0.57}, {-0.41, 0.26, 1.13}, {1.0, 0.31, -0.42, 0.83, -0.57, 0.24}},
      {6.1, -0.3, 1800.0, {-1.2, 0.45, -2.1}, {0.7, -0.6, 2.9}, {-0.35, 0.9, 0.6, 0.2, 0.75, -1.1}},
      {1.5, 0.05, 10.0, {0.9, 0.33, 0.1}, {-0.25, -0.8, -0.4}, {0.55, -0.7, 0.45, -0.9, 0.3, 0.65}},
  };
  double worst_force = 0.0, worst_force_to_bar = 0.0, worst_torque = 0.0, smallest_far_difference = 1.0;
  for (const Case& k : cases) {
    StateVector<double> x = trim.state(k.time_s);
    x(kR) = k.radius_m;
    x(kPsi) = k.psi;
    x.segment<3>(kAlpha1) += k.alpha;
    x.segment<3>(kBeta1) += k.beta;
    x(kNumCoordinates + kPsi) = 3e-4;
    x(kNumCoordinates + kAlpha1) = 2e-3;
    x(kNumCoordinates + kBeta2) = -1.5e-3;
    InputVector<double> u = InputVector<double>::Zero();
    for (int j = 0; j < 6; ++j) u(j) = k.mu[j] * trim.dipole_Am2;
    u(kTAm1) = 2e-3;
    u(kTAm3) = -0.01;
    u(kTBm2) = 5e-3;
    u(kTBm3) = 0.02;

    // The expected loads, from the paper's model (A's force in [e_r e_φ e_ψ], both torques in body components)
    // and, for B's force, which that model never computes, from the coil functions with B placed at −r_A.
    const ElectromagneticLoads<double> loads = paper.electromagnetic_loads<double>(x.head<kNumCoordinates>(), u);
    const Eigen::Matrix3d C_GS = physics::dcm_spherical<double>(x(kPhi), x(kPsi));
    const Eigen::Vector3d force_A_N = C_GS * loads.force_on_A_spherical_N;
    const physics::CoilTriadPose<double> a{physics::dcm_321<double>(x.segment<3>(kAlpha1)), x(kR) * C_GS.col(0),
                                           u.segment<3>(kMuA1), kCoilRadius_m};
    const physics::CoilTriadPose<double> b{physics::dcm_321<double>(x.segment<3>(kBeta1)), -x(kR) * C_GS.col(0),
                                           u.segment<3>(kMuB1), kCoilRadius_m};
    const Eigen::Vector3d force_B_N = physics::coil_triad_loads(b, a, physics::circle_gauss_legendre(16)).force_G_N;
    const Eigen::Vector3d expected_force[2] = {force_A_N, force_B_N};
    const Eigen::Vector3d expected_torque[2] = {loads.torque_on_A_body_Nm, loads.torque_on_B_body_Nm};

    // What the N-craft model implies: m v̇ = F, and the body's law J ω̇ = T − T_m − ω × H read backwards,
    // T = J ω̇ + T_m + ω × (J ω + I_w (ω + Ω)).
    const Eigen::VectorXd xn = to_n_craft_state(x), un = to_n_craft_input(u);
    const Eigen::VectorXd xdot = rates_of(free, xn, un), xdot_far = rates_of(free_far, xn, un);
    const double force_scale = force_A_N.norm();
    const double torque_scale = loads.torque_on_A_body_Nm.norm() + loads.torque_on_B_body_Nm.norm();
    for (int i = 0; i < 2; ++i) {
      const FreeCraftParameters& c = craft[static_cast<std::size_t>(i)];
      const int o = L::start(i);
      const Eigen::Vector3d force = c.mass_kg * xdot.segment<3>(o + L::kVelocity);
      const Eigen::Vector3d w = xn.segment<3>(o + L::kBodyRate), wheel = xn.segment<3>(o + L::kWheelRate);
      const Eigen::Vector3d J(c.inertia_kg_m2[0], c.inertia_kg_m2[1], c.inertia_kg_m2[2]);
      const Eigen::Vector3d Iw(c.wheel_axial_inertia_kg_m2[0], c.wheel_axial_inertia_kg_m2[1],
                               c.wheel_axial_inertia_kg_m2[2]);
      const Eigen::Vector3d H = J.cwiseProduct(w) + Iw.cwiseProduct(w + wheel);
      const Eigen::Vector3d gyroscopic = w.cross(H);
      const Eigen::Vector3d motor = un.segment<3>(I::start(i) + I::kMotorTorque);
      const Eigen::Vector3d torque = J.cwiseProduct(xdot.segment<3>(o + L::kBodyRate)) + motor + gyroscopic;
      // Rounding: the two formulations build the same geometry through different rotations (Euler angles against a
      // quaternion recovered from their DCM), so their wire points differ in the last bits and each field value's
      // rounding (a few ε) is made independently. A loop's net force is about R/d of its wire's individual
      // contributions, which cancel, so the force keeps about (d/R) · 450 ε of it; the torque does not cancel so.
      // The motor and gyroscopic terms are added back in, so their own rounding counts too.
      const double separation_in_radii = 2.0 * k.radius_m / kCoilRadius_m;
      const double force_bar = 1e-13 * separation_in_radii;
      constexpr double kTorqueRounding = 1e-12;
      EXPECT_LE((force - expected_force[i]).norm(), force_bar * force_scale) << "r = " << k.radius_m << ", craft " << i;
      EXPECT_LE((torque - expected_torque[i]).norm(),
                kTorqueRounding * (torque_scale + gyroscopic.norm() + motor.norm()))
          << "r = " << k.radius_m << ", craft " << i;
      // The check can fail: the far field differs by more than 1e-3 of the load (1.2 % at the trim), 5e8 times the bar.
      const Eigen::Vector3d force_far = c.mass_kg * xdot_far.segment<3>(o + L::kVelocity);
      EXPECT_GT((force_far - expected_force[i]).norm(), 1e-3 * force_scale) << "r = " << k.radius_m;
      worst_force_to_bar = std::max(worst_force_to_bar, (force - expected_force[i]).norm() / (force_bar * force_scale));
      worst_force = std::max(worst_force, (force - expected_force[i]).norm() / force_scale);
      worst_torque = std::max(worst_torque,
                              (torque - expected_torque[i]).norm() / (torque_scale + gyroscopic.norm() + motor.norm()));
      smallest_far_difference = std::min(smallest_far_difference, (force_far - expected_force[i]).norm() / force_scale);
    }
  }
  std::printf(
      "largest differences: force %.2e (%.2f of its bar), torque %.2e (relative to the loads); far field at least "
      "%.2e away\n",
      worst_force, worst_force_to_bar, worst_torque, smallest_far_difference);
}

// ---------------------------------------------------------------------------------------------------------------
// 2. The far-field limit.

/// Least-squares slope of log y against log x.
double log_log_slope(const std::vector<double>& x, const std::vector<double>& y) {
  double mx = 0, my = 0;
  const auto n = static_cast<double>(x.size());
  for (std::size_t k = 0; k < x.size(); ++k) {
    mx += std::log(x[k]) / n;
    my += std::log(y[k]) / n;
  }
  double sxy = 0, sxx = 0;
  for (std::size_t k = 0; k < x.size(); ++k) {
    sxy += (std::log(x[k]) - mx) * (std::log(y[k]) - my);
    sxx += (std::log(x[k]) - mx) * (std::log(x[k]) - mx);
  }
  return sxy / sxx;
}

TEST(NCraftNearField, FarApartTheLoadsTendToTheDipolesAsTheSquareOfRadiusOverDistance) {
  const NCraftModel far(three_craft());
  const NCraftModel near = far.with_near_field(coils(32));
  // A scalene triangle out of any plane of symmetry, scaled so that its shortest side is d.
  const std::vector<Eigen::Vector3d> shape = {{0.0, 0.0, 0.0}, {1.0, 0.23, -0.11}, {0.34, 1.27, 0.42}};
  double shortest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) shortest = std::min(shortest, (shape[i] - shape[j]).norm());
  }
  const std::vector<double> d_over_r = {20.0, 40.0, 80.0};
  std::vector<double> r_over_d;
  std::vector<std::vector<double>> force_error(3), torque_error(3);
  for (double ratio : d_over_r) {
    std::vector<Eigen::Vector3d> centres;
    for (const Eigen::Vector3d& s : shape) centres.push_back(s * (ratio * kCoilRadius_m / shortest));
    // The same attitudes and dipoles at every scale (same seed); no rates, so J ω̇ is the torque itself.
    const Configuration c = random_configuration(near, centres, 7, 2e4, 0.0);
    const Eigen::VectorXd xdot_near = rates_of(near, c.x, c.u), xdot_far = rates_of(far, c.x, c.u);
    r_over_d.push_back(1.0 / ratio);
    for (int i = 0; i < 3; ++i) {
      const int o = L::start(i);
      const Eigen::Vector3d a_near = xdot_near.segment<3>(o + L::kVelocity),
                            a_far = xdot_far.segment<3>(o + L::kVelocity);
      const Eigen::Vector3d w_near = xdot_near.segment<3>(o + L::kBodyRate),
                            w_far = xdot_far.segment<3>(o + L::kBodyRate);
      force_error[static_cast<std::size_t>(i)].push_back((a_near - a_far).norm() / a_far.norm());  // m cancels
      const Eigen::Vector3d J(far.craft()[static_cast<std::size_t>(i)].inertia_kg_m2[0],
                              far.craft()[static_cast<std::size_t>(i)].inertia_kg_m2[1],
                              far.craft()[static_cast<std::size_t>(i)].inertia_kg_m2[2]);
      torque_error[static_cast<std::size_t>(i)].push_back((J.cwiseProduct(w_near - w_far)).norm() /
                                                          J.cwiseProduct(w_far).norm());
    }
  }
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const double force_order = log_log_slope(r_over_d, force_error[k]);
    const double torque_order = log_log_slope(r_over_d, torque_error[k]);
    EXPECT_NEAR(force_order, 2.0, 0.05) << "craft " << i;
    EXPECT_NEAR(torque_order, 2.0, 0.05) << "craft " << i;
    RecordProperty("force_order_craft_" + std::to_string(i), std::to_string(force_order));
    RecordProperty("torque_order_craft_" + std::to_string(i), std::to_string(torque_order));
    std::printf("craft %d: force error %.3e %.3e %.3e (order %.4f), torque error %.3e %.3e %.3e (order %.4f)\n", i,
                force_error[k][0], force_error[k][1], force_error[k][2], force_order, torque_error[k][0],
                torque_error[k][1], torque_error[k][2], torque_order);
  }
}

// ---------------------------------------------------------------------------------------------------------------
// 3. Conservation over an open-loop run.

TEST(NCraftNearField, AnOpenLoopRunConservesWhatTheQuadraturesErrorEstimateAllows) {
  // Three craft 5.8 R to 6.9 R apart (4.4 m to 5.2 m; no closer than 4.0 m during the run) with constant dipoles on
  // every coil and idle motors: the near field differs from the dipoles by about a tenth (14 % at 5.55 R for the
  // trim's arrangement, docs/near-field.md). With 16 Gauss–Legendre nodes the loads' quadrature error is far above the
  // integrator's, so the bars below are the quadrature's (the drift falls with the node count: P drifted 2.8e-5,
  // 3.8e-7, 7.9e-9 and 2.3e-10 N·s with 12, 16, 20 and 24 nodes, 0.05 to 0.24 of the bar each time).
  const NCraftModel far(three_craft());
  const int nodes = 16;
  const NCraftModel near = far.with_near_field(coils(nodes));
  const std::vector<Eigen::Vector3d> centres = {{0.0, 0.0, 0.0}, {4.3, 0.6, 0.4}, {1.2, 4.6, -0.7}};
  const Configuration c = random_configuration(near, centres, 11, 1e3, 1.0);
  Eigen::VectorXd u = c.u;
  for (int i = 0; i < 3; ++i) u.segment<3>(I::start(i) + I::kMotorTorque).setZero();

  sim::FormationSimulationOptions options;
  options.horizon_s = 600.0;
  options.output_interval_s = 2.0;
  options.integrator.method = sim::Method::kAdams;
  options.integrator.relative_tolerance = 1e-11;
  options.close_approach_m = 2.0 * kCoilRadius_m;  // the coils' spheres touch
  const sim::FormationSimulationResult run = sim::simulate_formation(near, c.x, u, options);
  ASSERT_FALSE(run.solver_failed) << run.solver_message;
  ASSERT_FALSE(run.close_approach.has_value());
  ASSERT_DOUBLE_EQ(run.times_s.back(), options.horizon_s);

  // Along the run, the rates at which the computed loads can create momentum, angular momentum and energy: each
  // load's quadrature error is bounded by its estimate |L_n − L_2n| (within 25 %, tests/physics/coil_triad_test.cpp),
  // and the exact loads conserve all three (F = −∇W, T = −∂W/∂θ for the exact W).
  //   dP/dt = Σ_pairs (F_ij + F_ji)                                ≤ Σ e_F,ij + e_F,ji
  //   dH/dt = Σ_pairs (r_i × F_ij + T_ij + r_j × F_ji + T_ji)     ≤ Σ |r_i| e_F,ij + e_T,ij + (i ↔ j)
  //   d(K + W_exact)/dt = Σ (F − F_exact)·v + (T − T_exact)·ω      ≤ Σ |v_i| e_F,ij + |ω_i| e_T,ij + (i ↔ j)
  // and the recorded energy K + W_n differs from K + W_exact by the energy's own quadrature error |W_n − W_2n|.
  const physics::CircleQuadrature rule = physics::circle_gauss_legendre(nodes),
                                  doubled = physics::circle_gauss_legendre(2 * nodes);
  const auto samples = run.times_s.size();
  std::vector<double> rate_P(samples), rate_H(samples), rate_E(samples), energy_error(samples), far_energy(samples);
  for (std::size_t k = 0; k < samples; ++k) {
    const Eigen::VectorXd x = run.states.col(static_cast<Eigen::Index>(k));
    far_energy[k] = far.energy<double>(x, u);
    for (int i = 0; i < 3; ++i) {
      for (int j = i + 1; j < 3; ++j) {
        const physics::CoilTriadPose<double> pi = pose(x, u, i), pj = pose(x, u, j);
        const physics::CoilLoadsEstimate on_i = physics::coil_triad_loads_with_error(pi, pj, rule, doubled);
        const physics::CoilLoadsEstimate on_j = physics::coil_triad_loads_with_error(pj, pi, rule, doubled);
        const double r_i = pi.centre_G_m.norm(), r_j = pj.centre_G_m.norm();
        const double v_i = x.segment<3>(L::start(i) + L::kVelocity).norm(),
                     v_j = x.segment<3>(L::start(j) + L::kVelocity).norm();
        const double w_i = x.segment<3>(L::start(i) + L::kBodyRate).norm(),
                     w_j = x.segment<3>(L::start(j) + L::kBodyRate).norm();
        rate_P[k] += on_i.force_error_N + on_j.force_error_N;
        rate_H[k] += r_i * on_i.force_error_N + on_i.torque_error_Nm + r_j * on_j.force_error_N + on_j.torque_error_Nm;
        rate_E[k] += v_i * on_i.force_error_N + w_i * on_i.torque_error_Nm + v_j * on_j.force_error_N +
                     w_j * on_j.torque_error_Nm;
        energy_error[k] += std::abs(physics::coil_triad_interaction_energy(pi, pj, rule) -
                                    physics::coil_triad_interaction_energy(pi, pj, doubled));
      }
    }
  }
  // The bars: twice the estimates' integral (the estimate's 25 %, and the trapezoidal sum over 2 s samples of rates
  // that change over tens of seconds), plus the integrator's share, rtol-sized over the run's steps: 1e-9 of each
  // quantity's scale (the far field's own 5000 s runs at rtol 1e-11 drift below 1e-8, docs/n-craft-model.md §2).
  constexpr double kEstimateMargin = 2.0;
  constexpr double kIntegratorShare = 1e-9;
  double integral_P = 0, integral_H = 0, integral_E = 0;
  double worst_P = 0, worst_H = 0, worst_E = 0, quadrature_share_E = 0, far_energy_change = 0;
  for (std::size_t k = 0; k < samples; ++k) {
    if (k > 0) {
      const double dt = run.times_s[k] - run.times_s[k - 1];
      integral_P += 0.5 * dt * (rate_P[k] + rate_P[k - 1]);
      integral_H += 0.5 * dt * (rate_H[k] + rate_H[k - 1]);
      integral_E += 0.5 * dt * (rate_E[k] + rate_E[k - 1]);
    }
    const auto j = static_cast<Eigen::Index>(k);
    const double bar_P = kEstimateMargin * integral_P + kIntegratorShare * run.linear_momentum_drift.scale;
    const double bar_H = kEstimateMargin * integral_H + kIntegratorShare * run.angular_momentum_drift.scale;
    const double quadrature_E = kEstimateMargin * (integral_E + energy_error[k] + energy_error[0]);
    const double bar_E = quadrature_E + kIntegratorShare * run.energy_drift.scale;
    const double dP = (run.linear_momentum_Ns.col(j) - run.linear_momentum_Ns.col(0)).norm();
    const double dH = (run.angular_momentum_kg_m2_s.col(j) - run.angular_momentum_kg_m2_s.col(0)).norm();
    const double dE = std::abs(run.energy_J(j) - run.energy_J(0));
    EXPECT_LE(dP, bar_P) << "t = " << run.times_s[k];
    EXPECT_LE(dH, bar_H) << "t = " << run.times_s[k];
    EXPECT_LE(dE, bar_E) << "t = " << run.times_s[k];
    worst_P = std::max(worst_P, dP / bar_P);
    worst_H = std::max(worst_H, dH / bar_H);
    worst_E = std::max(worst_E, dE / bar_E);
    quadrature_share_E = std::max(quadrature_share_E, quadrature_E);
    // The far field's energy along the same run, which the near-field dynamics do not conserve.
    far_energy_change = std::max(far_energy_change, std::abs(far_energy[k] - far_energy[0]));
  }
  // The energy check can fail: the dipoles' energy changes by far more than the bar, and the kinetic energy that the
  // coils exchange is far larger still.
  const double bar_E_end = kEstimateMargin * (integral_E + energy_error.back() + energy_error[0]) +
                           kIntegratorShare * run.energy_drift.scale;
  EXPECT_GT(far_energy_change, 100.0 * bar_E_end);
  std::printf(
      "P: drift %.3e N s, bar %.3e (quadrature %.3e), scale %.3e; worst drift/bar %.3f\n"
      "H: drift %.3e kg m2/s, bar %.3e (quadrature %.3e), scale %.3e; worst drift/bar %.3f\n"
      "E: drift %.3e J, bar %.3e (quadrature %.3e), scale %.3e; worst drift/bar %.3f; far-field energy change %.3e J\n"
      "steps %ld, rhs %ld, wall %.2f s\n",
      run.linear_momentum_drift.max_change,
      kEstimateMargin * integral_P + kIntegratorShare * run.linear_momentum_drift.scale, kEstimateMargin * integral_P,
      run.linear_momentum_drift.scale, worst_P, run.angular_momentum_drift.max_change,
      kEstimateMargin * integral_H + kIntegratorShare * run.angular_momentum_drift.scale, kEstimateMargin * integral_H,
      run.angular_momentum_drift.scale, worst_H, run.energy_drift.max_change, bar_E_end, quadrature_share_E,
      run.energy_drift.scale, worst_E, far_energy_change, static_cast<long>(run.statistics.steps),
      static_cast<long>(run.statistics.rhs_evaluations), run.wall_time_s);
}

// ---------------------------------------------------------------------------------------------------------------
// 4. The exact Jacobian.

TEST(NCraftNearField, TheExactJacobianMatchesCentralDifferences) {
  const NCraftModel near = NCraftModel(three_craft()).with_near_field(coils(16));
  const std::vector<Eigen::Vector3d> centres = {{0.0, 0.0, 0.0}, {2.9, 0.8, 0.3}, {0.7, 3.2, -0.9}};  // 4.0 R to 4.6 R
  Configuration c = random_configuration(near, centres, 5, 2e4, 1.0);
  c.u(I::start(1) + I::kDipole + 2) = 0.0;  // an idle coil, which the coil functions skip
  NCraftJacobianWorkspace workspace(near);
  Eigen::MatrixXd J(near.state_size(), near.state_size());
  near.state_jacobian(c.x, c.u, J, workspace);
  // Central differences, Richardson-extrapolated from steps h and 2h: plain central differences err by O(h²) times the
  // third derivative, which the largest entries of a row set, and that exceeds 1e-6 of its small entries (an entry 1e-4
  // of its row's largest was off by 1.9e-6 at h = 1e-4, converging as h²; the AD value is the limit).
  double worst_relative = 0.0, worst_to_bar = 0.0;
  for (int j = 0; j < near.state_size(); ++j) {
    // h = 1e-4 of each kind's scale: within 1e-4 R of a coil's axis the field is its expansion about the axis, and just
    // outside, the closed form has lost up to 1e-8 of B_rho to cancellation; a smaller h amplifies that noise, a larger
    // one the truncation.
    const int kind = j % kCraftStates;
    const double h = kind < L::kVelocity ? 1e-4 : kind < L::kQuaternion ? 1e-7 : kind < L::kBodyRate ? 1e-4 : 1e-6;
    Eigen::VectorXd floor_h, floor_2h;
    auto central = [&](double step, Eigen::VectorXd& floor) {
      Eigen::VectorXd plus = c.x, minus = c.x;
      plus(j) += step;
      minus(j) -= step;
      const Eigen::VectorXd plus_rate = rates_of(near, plus, c.u), minus_rate = rates_of(near, minus, c.u);
      // The difference's own rounding, about ε |ẋ_i| / step.
      floor = 1e-15 * (plus_rate.cwiseAbs() + minus_rate.cwiseAbs()) / step;
      return Eigen::VectorXd((plus_rate - minus_rate) / (2 * step));
    };
    const Eigen::VectorXd d_h = central(h, floor_h), d_2h = central(2 * h, floor_2h);
    const Eigen::VectorXd difference = (4.0 * d_h - d_2h) / 3.0;
    for (int i = 0; i < near.state_size(); ++i) {
      const double rounding = (4.0 * floor_h(i) + floor_2h(i)) / 3.0;
      const double bar = 1e-6 * std::abs(difference(i)) + rounding + 1e-15;
      EXPECT_NEAR(J(i, j), difference(i), bar) << i << " " << j;
      worst_to_bar = std::max(worst_to_bar, std::abs(J(i, j) - difference(i)) / bar);
      if (rounding + 1e-15 < 1e-8 * std::abs(difference(i))) {  // where the relative part is the bar
        worst_relative = std::max(worst_relative, std::abs(J(i, j) - difference(i)) / std::abs(difference(i)));
      }
    }
  }
  std::printf("largest difference: %.2f of the bar; relative, where the rounding floor is below 1e-8: %.2e\n",
              worst_to_bar, worst_relative);
  // The electromagnetic part is really there: the acceleration of craft 0 depends on craft 1's position.
  const Eigen::Matrix3d coupling = J.block<3, 3>(L::start(0) + L::kVelocity, L::start(1) + L::kPosition);
  EXPECT_GT(coupling.norm(), 0.0);
}

// ---------------------------------------------------------------------------------------------------------------
// 5. The option itself.

TEST(NCraftNearField, BadCoilsAreRefused) {
  const NCraftModel far(three_craft());
  for (double radius :
       {0.0, -0.75, std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    CoilGeometry c = coils(16);
    c.radius_m = radius;
    EXPECT_THROW((void)far.with_near_field(c), std::invalid_argument) << radius;
  }
  for (int nodes : {-3, 0, 1, 513})
    EXPECT_THROW((void)far.with_near_field(coils(nodes)), std::invalid_argument) << nodes;
  for (int nodes : {2, 512}) EXPECT_NO_THROW((void)far.with_near_field(coils(nodes, CoilQuadratureRule::kTrapezoid)));
  try {
    (void)far.with_near_field(coils(600));
    ADD_FAILURE() << "600 nodes accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("[2, 512]"), std::string::npos) << e.what();
  }
}

TEST(NCraftNearField, TheForceModelIsReportedAndTheFarFieldIsRestoredExactly) {
  const NCraftModel far(three_craft());
  const NCraftModel near = far.with_near_field(coils(16));
  EXPECT_EQ(far.force_model(), ForceModel::kFarField);
  EXPECT_FALSE(far.coils().has_value());
  EXPECT_EQ(near.force_model(), ForceModel::kNearField);
  ASSERT_TRUE(near.coils().has_value());
  EXPECT_EQ(*near.coils(), coils(16));
  const NCraftModel copy = near;  // copies keep the coils (and share the rule)
  EXPECT_EQ(copy.force_model(), ForceModel::kNearField);
  const NCraftModel back = near.far_field();
  EXPECT_EQ(back.force_model(), ForceModel::kFarField);
  EXPECT_FALSE(back.coils().has_value());

  const std::vector<Eigen::Vector3d> centres = {{0.0, 0.0, 0.0}, {4.3, 0.6, 0.4}, {1.2, 4.6, -0.7}};
  const Configuration c = random_configuration(far, centres, 3, 2e4, 1.0);
  const Eigen::VectorXd xdot_far = rates_of(far, c.x, c.u), xdot_back = rates_of(back, c.x, c.u);
  const Eigen::VectorXd xdot_near = rates_of(near, c.x, c.u), xdot_copy = rates_of(copy, c.x, c.u);
  EXPECT_EQ(xdot_back, xdot_far);  // bit for bit: the far-field path is the original one
  EXPECT_EQ(xdot_copy, xdot_near);
  EXPECT_GT((xdot_near - xdot_far).norm(), 1e-3 * xdot_far.norm());
  EXPECT_EQ(back.energy<double>(c.x, c.u), far.energy<double>(c.x, c.u));
  // The near-field energy is the coils' from the vector potential: its pairs' sum, computed here one by one.
  double coils_energy = 0.0;
  const physics::CircleQuadrature rule = physics::circle_gauss_legendre(16);
  for (int i = 0; i < 3; ++i) {
    for (int j = i + 1; j < 3; ++j) {
      coils_energy += physics::coil_triad_interaction_energy(pose(c.x, c.u, i), pose(c.x, c.u, j), rule);
    }
  }
  const Eigen::VectorXd u_off = Eigen::VectorXd::Zero(c.u.size());
  const double kinetic = far.energy<double>(c.x, u_off);  // no dipoles: kinetic energy alone
  EXPECT_NEAR(near.energy<double>(c.x, c.u), kinetic + coils_energy,
              1e-14 * (std::abs(kinetic) + std::abs(coils_energy)));
  // In AutoDiff the near-field energy is refused, not silently the far field's.
  const Eigen::Matrix<AutoDiffDirectional, Eigen::Dynamic, 1> x_ad = c.x.cast<AutoDiffDirectional>(),
                                                              u_ad = c.u.cast<AutoDiffDirectional>();
  EXPECT_THROW((void)near.energy<AutoDiffDirectional>(x_ad, u_ad), std::logic_error);
  EXPECT_NO_THROW((void)far.energy<AutoDiffDirectional>(x_ad, u_ad));
}

}  // namespace
}  // namespace emff::model::n_craft_near_field_test
