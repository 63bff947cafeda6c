// Coil sizing (Sec. VI) checked against the dipole physics it is built on and the paper's worked example.
#include "emff/sizing/coil_sizing.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "emff/physics/dipole.hpp"

namespace emff::sizing {
namespace {

TEST(CoilSizing, Eq83IsTheCoaxialDipoleForceOfEq82Coils) {
  // Independent route: μ = n i π R² with the coil's turns and current from Eq. 82, then the far-field force of
  // Eq. 25 between coaxial dipoles.
  const double technology = 16250.0, mass = 30.0, radius = 1.0, d = 40.0;
  const double wire_area = 1e-6, density = 6000.0;       // any consistent wire: only Ic/ρc matters
  const double critical_density = technology * density;  // Ic
  const double turns = mass / (2.0 * std::numbers::pi * radius * wire_area * density);
  const double current = critical_density * wire_area;
  const double mu = turns * current * std::numbers::pi * radius * radius;
  EXPECT_NEAR(coil_dipole_Am2(technology, mass * radius), mu, 1e-12 * mu);
  const Eigen::Vector3d F =
      physics::far_field_force<double>(Eigen::Vector3d(mu, 0, 0), Eigen::Vector3d(mu, 0, 0), Eigen::Vector3d(d, 0, 0));
  EXPECT_NEAR(axial_force_N(technology, mass * radius, mass * radius, d), -F(0), 1e-12 * std::abs(F(0)));
}

TEST(CoilSizing, PapersWorkedExample) {
  // Sec. VI: 10 mN between 1 m coils of 30 kg: "a separation of 43 m" with today's wire (rounded to the metre),
  // and "approximately 77 m" with 3× better wire, read off Fig. 12b (so only to a few percent).
  const double today = separation_for_force_m(kPaperWireTechnology_A_m_per_kg, 30.0, 0.01);
  const double better = separation_for_force_m(3.0 * kPaperWireTechnology_A_m_per_kg, 30.0, 0.01);
  EXPECT_NEAR(today, 43.0, 0.5);
  EXPECT_NEAR(better, 77.0, 0.05 * 77.0);
  // The law itself: d ∝ (Ic/ρc)^(1/2), so 3× better wire reaches √3 times farther.
  EXPECT_NEAR(better / today, std::sqrt(3.0), 1e-12);
}

TEST(CoilSizing, PapersCommercialCoilGivesAbout1e5Am2) {
  // Sec. V: 100 A through 600 turns of 0.75 m radius "would yield a magnetic moment of ~1e5 A·m²" (Eq. 19).
  const double mu = 600.0 * 100.0 * std::numbers::pi * 0.75 * 0.75;
  EXPECT_GT(mu, 0.5e5);
  EXPECT_LT(mu, 2e5);
}

TEST(CoilSizing, RefusesNonPhysicalInput) {
  EXPECT_THROW(separation_for_force_m(-1.0, 30.0, 0.01), std::invalid_argument);
  EXPECT_THROW(axial_force_N(16250.0, 30.0, 30.0, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace emff::sizing
