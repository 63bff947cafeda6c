// Steady spins of N craft: the least-norm dipoles meet the centripetal forces, the wheels hold the
// attitudes, and the result is a relative equilibrium of the inertial N-craft model to rounding. The paper's pair is
// checked against the paper's closed forms (Eqs. 49, 56), not against emff's two-craft trim.
#include "emff/model/formation_trim.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "emff/model/two_craft_mapping.hpp"
#include "emff/physics/constants.hpp"
#include "support/formation_setup.hpp"
#include "support/parameter_sets.hpp"

namespace emff::model {
namespace {

FreeCraftParameters paper_like_craft() { return n_craft_parameters(test_support::paper_table2()).front(); }

FormationTrimRequest collinear(int count, double spacing_m, double spin) {
  FormationTrimRequest r;
  for (int i = 0; i < count; ++i) {
    r.craft.push_back(paper_like_craft());
    r.positions_m.emplace_back((i - 0.5 * (count - 1)) * spacing_m, 0.0, 0.0);
  }
  r.spin_rate_rad_s = spin;
  return r;
}

/// ẋ of a rigid rotation at Ω about axis 3 with every body fixed in G: ṙ = Ω×r, v̇ = Ω×v, q̇ = ½ q ⊗ (0, ω), and
/// constant body and wheel rates.
Eigen::VectorXd rigid_rotation_derivative(const Eigen::VectorXd& x, double spin) {
  Eigen::VectorXd d = Eigen::VectorXd::Zero(x.size());
  const Eigen::Vector3d w_N(0, 0, spin);
  using L = CraftStateLayout;
  for (int o = 0; o < x.size(); o += L::kSize) {
    d.segment<3>(o + L::kPosition) = w_N.cross(Eigen::Vector3d(x.segment<3>(o + L::kPosition)));
    d.segment<3>(o + L::kVelocity) = w_N.cross(Eigen::Vector3d(x.segment<3>(o + L::kVelocity)));
    const Eigen::Vector4d q = x.segment<4>(o + L::kQuaternion);
    const Eigen::Vector3d w = x.segment<3>(o + L::kBodyRate);
    d.segment<4>(o + L::kQuaternion) << -q(1) * w(0) - q(2) * w(1) - q(3) * w(2),
        q(0) * w(0) + q(2) * w(2) - q(3) * w(1), q(0) * w(1) - q(1) * w(2) + q(3) * w(0),
        q(0) * w(2) + q(1) * w(1) - q(2) * w(0);
    d.segment<4>(o + L::kQuaternion) *= 0.5;
  }
  return d;
}

/// Rounding in a sum of terms is relative to the terms, not to the sum: the gross far-field force and torque on
/// craft i, Σ_j 3μ_vac|μ_i||μ_j|·8/(4π d⁴) and Σ_j μ_vac|μ_i||μ_j|·3/(4π d³), bound the terms that cancel in them.
struct GrossLoads {
  std::vector<double> force_N, torque_Nm;
};
GrossLoads gross_loads(const FormationTrim& trim) {
  GrossLoads g;
  const double k = physics::kVacuumPermeability_T_m_per_A / (4 * std::numbers::pi);
  for (std::size_t i = 0; i < trim.positions_m.size(); ++i) {
    double f = 0, t = 0;
    for (std::size_t j = 0; j < trim.positions_m.size(); ++j) {
      if (i == j) continue;
      const double d = (trim.positions_m[i] - trim.positions_m[j]).norm();
      const double mm = trim.dipole_G_Am2[i].norm() * trim.dipole_G_Am2[j].norm();
      f += 24 * k * mm / std::pow(d, 4);
      t += 3 * k * mm / std::pow(d, 3);
    }
    g.force_N.push_back(f);
    g.torque_Nm.push_back(t);
  }
  return g;
}

/// max over states of |model ẋ − rigid-rotation ẋ| / (the size of the terms in it), at several times: |Ω| times
/// each state's natural size, or for the accelerations the gross loads per unit mass or inertia when larger.
double inertial_trim_residual(const FormationTrimRequest& request, const FormationTrim& trim) {
  const NCraftModel model(request.craft);
  double reach = 1.0, wheel = 0.0;
  for (const auto& p : trim.positions_m) reach = std::max(reach, p.norm());
  for (const auto& w : trim.wheel_rate_rad_s) wheel = std::max(wheel, w.cwiseAbs().maxCoeff());
  const double spin = std::abs(trim.spin_rate_rad_s);
  const GrossLoads gross = gross_loads(trim);
  double worst = 0.0;
  for (double t : {0.0, 1234.5, 0.37 * 2 * std::numbers::pi / spin}) {
    const Eigen::VectorXd x = trim.state_at(t);
    Eigen::VectorXd xdot;
    model.state_derivative<double>(x, trim.input, xdot);
    const Eigen::VectorXd difference = xdot - rigid_rotation_derivative(x, trim.spin_rate_rad_s);
    using L = CraftStateLayout;
    for (int i = 0; i < model.craft_count(); ++i) {
      const int o = L::start(i);
      const FreeCraftParameters& c = request.craft[static_cast<std::size_t>(i)];
      const double inertia = *std::min_element(c.inertia_kg_m2.begin(), c.inertia_kg_m2.end());
      const double angular = std::max(spin * spin, gross.torque_Nm[static_cast<std::size_t>(i)] / inertia);
      auto scaled = [&](int at, int size, double rate_scale) {
        worst = std::max(worst, difference.segment(o + at, size).cwiseAbs().maxCoeff() / rate_scale);
      };
      scaled(L::kPosition, 3, spin * reach);
      scaled(L::kVelocity, 3, std::max(spin * spin * reach, gross.force_N[static_cast<std::size_t>(i)] / c.mass_kg));
      scaled(L::kQuaternion, 4, spin);
      scaled(L::kBodyRate, 3, angular);
      scaled(L::kWheelRate, 3, std::max(spin * std::max(wheel, spin), angular));
    }
  }
  return worst;
}

TEST(FormationTrim, ThePairIsThePapersTrim) {
  // Eq. 49: μ0 = √(32π m r0⁵ φ̇0² / (3 μ_vac)) on both coils along the line; Eq. 56: δ̇3,0 = −φ̇0 (I3A + I3D + m r0²)/I3D.
  for (const auto& named : test_support::parameter_sets()) {
    const TwoCraftParameters& p = named.parameters;
    FormationTrimRequest request;
    request.craft = n_craft_parameters(p);
    request.positions_m = {Eigen::Vector3d(p.radius_m, 0, 0), Eigen::Vector3d(-p.radius_m, 0, 0)};
    request.spin_rate_rad_s = p.spin_rate_rad_s;
    const FormationTrim trim = trim_formation(request);
    const double m = p.craft_a.body_mass_kg + p.craft_a.wheel_mass_kg, r0 = p.radius_m, w = p.spin_rate_rad_s;
    const double mu0 =
        std::sqrt(32 * std::numbers::pi * m * std::pow(r0, 5) * w * w / (3 * physics::kVacuumPermeability_T_m_per_A));
    const double wheel0 = -w * (p.craft_a.body_inertia_kg_m2[2] + p.craft_a.wheel_inertia_kg_m2[2] + m * r0 * r0) /
                          p.craft_a.wheel_inertia_kg_m2[2];
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector3d mu = trim.dipole_G_Am2[static_cast<std::size_t>(i)];
      EXPECT_NEAR(std::abs(mu.x()), mu0, 1e-10 * mu0) << named.name;
      EXPECT_LE(mu.tail<2>().norm(), 1e-10 * mu0) << named.name;
      EXPECT_NEAR(trim.wheel_rate_rad_s[static_cast<std::size_t>(i)].z(), wheel0, 1e-10 * std::abs(wheel0))
          << named.name;
      EXPECT_LE(trim.motor_torque_Nm[static_cast<std::size_t>(i)].norm(), 1e-14) << named.name;
    }
    EXPECT_GT(trim.dipole_G_Am2[0].dot(trim.dipole_G_Am2[1]), 0.0) << "coaxial and parallel: attracting";
    EXPECT_LE(trim.total_angular_momentum_Nms.norm(), 1e-10 * m * r0 * r0 * std::abs(w)) << named.name;
    EXPECT_LE(inertial_trim_residual(request, trim), 1e-13) << named.name;
  }
}

TEST(FormationTrim, CollinearArraysAreRelativeEquilibria) {
  for (int count : {3, 5}) {
    const FormationTrimRequest request = collinear(count, 10.0, 2 * std::numbers::pi / 7200);
    const FormationTrim trim = trim_formation(request);
    EXPECT_LE(trim.force_residual, 1e-12) << count;
    EXPECT_LE(inertial_trim_residual(request, trim), 1e-13) << count;
  }
}

TEST(FormationTrim, RandomPlanarArrays) {
  std::mt19937_64 generator(7);
  std::uniform_real_distribution<double> coordinate(-20.0, 20.0);
  for (int trial = 0; trial < 6; ++trial) {
    FormationTrimRequest request;
    const int count = 3 + trial % 3;
    for (int i = 0; i < count; ++i) {
      FreeCraftParameters c = paper_like_craft();
      c.wheel_axial_inertia_kg_m2 = {0.0, 0.0, 0.0};
      c.mass_kg = 400 + 50 * i;
      request.craft.push_back(c);
      request.positions_m.emplace_back(coordinate(generator), coordinate(generator), 0.0);
    }
    request.spin_rate_rad_s = 1e-3;
    const FormationTrim trim = trim_formation(request);
    EXPECT_LE(trim.force_residual, 1e-12);
    EXPECT_LE(inertial_trim_residual(request, trim), 1e-13);
  }
}

}  // namespace
}  // namespace emff::model

namespace emff::model {
namespace {

TEST(FormationTrim, CollinearAndSymmetricArraysGetTheSymmetricSolution) {
  // On a line the least-norm coils lie along it (no torques), mirror-symmetric; on an equilateral triangle they
  // circulate, equal in size. Neither is imposed: both come out of the search.
  for (int count : {3, 5}) {
    const FormationTrim trim = trim_formation(collinear(count, 15.0, 2 * std::numbers::pi / 7200));
    for (int i = 0; i < count; ++i) {
      const Eigen::Vector3d& mu = trim.dipole_G_Am2[static_cast<std::size_t>(i)];
      const Eigen::Vector3d& mirror = trim.dipole_G_Am2[static_cast<std::size_t>(count - 1 - i)];
      EXPECT_LE(mu.tail<2>().norm(), 1e-9 * mu.norm());
      EXPECT_NEAR(std::abs(mu.x()), std::abs(mirror.x()), 1e-9 * mu.norm());
      EXPECT_LE(trim.torque_G_Nm[static_cast<std::size_t>(i)].norm(), 1e-12);
    }
  }
  FormationTrimRequest triangle;
  for (int i = 0; i < 3; ++i) {
    triangle.craft.push_back(paper_like_craft());
    const double a = 2 * std::numbers::pi * i / 3;
    triangle.positions_m.emplace_back(10 * std::cos(a), 10 * std::sin(a), 0.0);
  }
  triangle.spin_rate_rad_s = 1e-3;
  const FormationTrim trim = trim_formation(triangle);
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d radial = triangle.positions_m[static_cast<std::size_t>(i)].normalized();
    const Eigen::Vector3d& mu = trim.dipole_G_Am2[static_cast<std::size_t>(i)];
    EXPECT_NEAR(mu.norm(), trim.dipole_G_Am2[0].norm(), 1e-9 * mu.norm());
    EXPECT_LE(std::abs(mu.dot(radial)), 1e-9 * mu.norm()) << "tangential";
  }
  EXPECT_LE(inertial_trim_residual(triangle, trim), 1e-13);
}

TEST(FormationTrim, TheCentreOfMassIsTheSpinCentre) {
  FormationTrimRequest request = collinear(3, 15.0, 1e-3);
  for (auto& p : request.positions_m) p += Eigen::Vector3d(100.0, -50.0, 0.0);
  request.craft[0].mass_kg = 900.0;
  const FormationTrim trim = trim_formation(request);
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < 3; ++i) moment += request.craft[i].mass_kg * trim.positions_m[i];
  EXPECT_LE(moment.norm(), 1e-9);
  const double m = request.craft[1].mass_kg;  // craft 0 (at −15 m) made heavier
  EXPECT_NEAR(trim.centre_of_mass_shift_m.x(), 100.0 + (900.0 * -15.0 + m * 15.0) / (900.0 + 2 * m), 1e-9);
  EXPECT_NEAR(trim.centre_of_mass_shift_m.y(), -50.0, 1e-9);
  EXPECT_LE(inertial_trim_residual(request, trim), 1e-13);
}

/// `count` paper-like craft at seeded random places in a plane, every wheel storing momentum (no torque source).
FormationTrimRequest random_planar_array_without_torque_sources(int count, unsigned seed) {
  FormationTrimRequest request;
  std::mt19937_64 generator(seed);
  std::uniform_real_distribution<double> coordinate(-20.0, 20.0);
  for (int i = 0; i < count; ++i) {
    FreeCraftParameters c = paper_like_craft();
    c.wheel_axial_inertia_kg_m2 = {0.1, 0.1, 0.1};
    request.craft.push_back(c);
    request.positions_m.emplace_back(coordinate(generator), coordinate(generator), 0.0);
  }
  request.spin_rate_rad_s = 1e-3;
  return request;
}

TEST(FormationTrim, ChoosesDipolesWhoseTorquesTheWheelsCanHold) {
  // Every wheel storing momentum: nothing balances a dipole torque about the spin axis. Four craft: 12 dipole
  // components against 9 force equations and 3 independent spin-axis torques (the fourth follows: the centripetal
  // forces and the internal torques exert none in all), so the family of dipoles that meet the forces still holds
  // some whose spin-axis torques vanish, although the least-norm dipoles of the forces alone leave torques there.
  const FormationTrimRequest request = random_planar_array_without_torque_sources(4, 11);
  const FormationTrim trim = trim_formation(request);
  EXPECT_LE(trim.force_residual, 1e-12);
  EXPECT_LE(trim.torque_residual, 1e-10);
  for (const Eigen::Vector3d& torque : trim.torque_G_Nm) EXPECT_LE(std::abs(torque.z()), 1e-12);  // of ~1e-2 N·m
  // The second formulation: the inertial model at rest in G, started on the trim, has no acceleration beyond rounding.
  EXPECT_LE(inertial_trim_residual(request, trim), 1e-12);
}

TEST(FormationTrim, GivenDipolesAreTheTrimWhenTheyHoldTheArrayAndRefusedWhenNot) {
  FormationTrimRequest request = random_planar_array_without_torque_sources(4, 11);
  const FormationTrim searched = trim_formation(request);
  request.dipoles_G_Am2 = searched.dipole_G_Am2;
  const FormationTrim given = trim_formation(request);
  EXPECT_EQ(given.dipole_choice, "given");
  EXPECT_LE(given.force_residual, 1e-12);
  EXPECT_LE(inertial_trim_residual(request, given), 1e-12);
  request.dipoles_G_Am2[1] *= 1.001;  // a 0.1 % stronger coil: the forces no longer balance
  EXPECT_THROW(trim_formation(request), FormationTrimError);
}

TEST(FormationTrim, RefusesWhatCannotBeHeld) {
  // Six craft: 18 dipole components against 15 force equations and 5 independent spin-axis torques. No dipoles meet
  // them all (generically), and the refusal names a craft whose torque is left over.
  FormationTrimRequest request = random_planar_array_without_torque_sources(6, 11);
  request.names = {"a", "b", "c", "d", "e", "f"};
  try {
    trim_formation(request);
    ADD_FAILURE() << "a torque about the spin axis was balanced without a torque source";
  } catch (const FormationTrimError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot hold its attitude"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("spacecraft \""), std::string::npos) << "named: " << e.what();
  }
  request.spin_rate_rad_s = 0.0;
  EXPECT_THROW(trim_formation(request), std::invalid_argument);
  request.spin_rate_rad_s = 1e-3;
  request.positions_m.pop_back();
  EXPECT_THROW(trim_formation(request), std::invalid_argument);
}

/// `count` paper craft (RW-3 storing momentum) on a regular polygon of 10 m sides, spinning once in 2 h, each
/// coordinate rounded to `decimals` (or exact).
FormationTrimRequest regular_polygon(int count, int decimals = -1) {
  return test_support::paper_craft_on_a_polygon(count, 10.0, decimals);
}

TEST(FormationTrim, SevenCraftHaveATrimOnlyAtSpecialPositions) {
  // Seven craft with only RW-1 and RW-2 as torque sources: 24 independent equations (18 forces, 6 spin-axis
  // torques) for 21 dipole components. The exact heptagon's symmetry makes every spin-axis torque vanish; typed to
  // six decimals it is refused, with the count and the rounding named; its RW-3 made a torque source holds it.
  const FormationTrim exact = trim_formation(regular_polygon(7));
  EXPECT_LE(exact.force_residual, 1e-12);
  EXPECT_LE(exact.torque_residual, 1e-9);
  EXPECT_LE(inertial_trim_residual(regular_polygon(7), exact), 1e-12);
  FormationTrimRequest typed = regular_polygon(7, 6);
  try {
    trim_formation(typed);
    ADD_FAILURE() << "the rounded heptagon's spin-axis torques were held without a torque source";
  } catch (const FormationTrimError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("24 independent equations"), std::string::npos) << what;
    EXPECT_NE(what.find("21 components"), std::string::npos) << what;
    EXPECT_NE(what.find("full precision"), std::string::npos) << what;
  }
  for (auto& c : typed.craft) c.wheel_axial_inertia_kg_m2[2] = 0.0;
  const FormationTrim held = trim_formation(typed);
  EXPECT_LE(held.force_residual, 1e-12);
  EXPECT_LE(inertial_trim_residual(typed, held), 1e-12);
}

TEST(FormationTrim, AnArrayFarFromSymmetricIsRefusedAsSuch) {
  const FormationTrimRequest request = random_planar_array_without_torque_sources(6, 11);
  try {
    trim_formation(request);
    ADD_FAILURE() << "six craft at random places were held without a torque source on the spin axis";
  } catch (const FormationTrimError& e) {
    EXPECT_NE(std::string(e.what()).find("not near one"), std::string::npos) << e.what();
  }
}

TEST(FormationTrim, TheFamilysDimensionIsTheCountOrThePairsDerivation) {
  // The pair about Eq. 49's trim, μ_A = a x̂, μ_B = b x̂ on the x axis: to first order the forces ask
  // b δa_x + a δb_x = 0, b δa_y + a δb_y = 0, b δa_z + a δb_z = 0, and the spin-axis torques 2b δa_y + a δb_y = 0
  // (the other is implied), so δa_y = δb_y = 0: rank 4 of 6, a family of dimension 2 (one coil stronger and the
  // other weaker; both tilted out of the plane oppositely).
  FormationTrimRequest pair = collinear(2, 15.0, 2 * std::numbers::pi / 7200);
  EXPECT_EQ(trim_formation(pair).family_dimension, 2);
  // Generic arrays, every torque source but RW-3: 3N components against 3(N − 1) forces and N − 1 independent
  // spin-axis torques. Three craft: 9 − 8 = 1; four: 12 − 12 = 0, an isolated trim.
  EXPECT_EQ(trim_formation(random_planar_array_without_torque_sources(3, 5)).family_dimension, 1);
  EXPECT_EQ(trim_formation(random_planar_array_without_torque_sources(4, 11)).family_dimension, 0);
  // With every axis a torque source no torque constrains the dipoles: 3N − 3(N − 1) = 3 at three craft.
  FormationTrimRequest sources = random_planar_array_without_torque_sources(3, 5);
  for (auto& c : sources.craft) c.wheel_axial_inertia_kg_m2 = {0.0, 0.0, 0.0};
  EXPECT_EQ(trim_formation(sources).family_dimension, 3);
  // Given dipoles get the family they lie in.
  FormationTrimRequest given = pair;
  given.dipoles_G_Am2 = trim_formation(pair).dipole_G_Am2;
  EXPECT_EQ(trim_formation(given).family_dimension, 2);
}

}  // namespace
}  // namespace emff::model
