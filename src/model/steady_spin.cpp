#include "emff/model/steady_spin.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "emff/physics/constants.hpp"

namespace emff::model {

SteadySpin steady_spin(const TwoCraftParameters& unchecked) {
  const TwoCraftParameters& p = validated(unchecked);
  const double m = p.craft_a.total_mass_kg();
  const double r0 = p.radius_m;
  const double spin = p.spin_rate_rad_s;
  const double mu0 = physics::kVacuumPermeability_T_m_per_A;
  SteadySpin trim{};
  trim.radius_m = r0;
  trim.spin_rate_rad_s = spin;
  // Eq. 49: (m_A + m_D) r0 φ̇0² = 3 μ0 μ² / (32 π r0⁴).
  trim.dipole_Am2 = std::sqrt(m * 32.0 * std::numbers::pi * std::pow(r0, 5) * spin * spin / (3.0 * mu0));
  const double I3A = p.craft_a.body_inertia_kg_m2[2];
  const double I3D = p.craft_a.wheel_inertia_kg_m2[2];
  // Eq. 56: I3D (δ̇3,0 + φ̇0) + (I3A + m r0²) φ̇0 = 0.
  trim.wheel_rate_rad_s = p.wheel_stores_momentum ? -spin * ((I3A + I3D) + m * r0 * r0) / I3D : 0.0;
  trim.centripetal_force_N = m * r0 * spin * spin;
  trim.em_torque_stiffness_Nm = m * r0 * r0 * spin * spin / 3.0;
  return trim;
}

StateVector<double> SteadySpin::state(double time_s) const {
  StateVector<double> x = StateVector<double>::Zero();
  x(kR) = radius_m;
  x(kPhi) = x(kAlpha3) = x(kBeta3) = spin_rate_rad_s * time_s;
  x(kDelta3) = x(kEpsilon3) = wheel_rate_rad_s * time_s;
  x(kNumCoordinates + kPhi) = x(kNumCoordinates + kAlpha3) = x(kNumCoordinates + kBeta3) = spin_rate_rad_s;
  x(kNumCoordinates + kDelta3) = x(kNumCoordinates + kEpsilon3) = wheel_rate_rad_s;
  return x;
}

InputVector<double> SteadySpin::input() const {
  InputVector<double> u = InputVector<double>::Zero();
  u(kMuA1) = u(kMuB1) = dipole_Am2;  // Eq. 54 (the printed u0 has one zero too few; B's first coil is μB1,0)
  return u;
}

StateVector<double> steady_spin_with_wheel_momenta(const TwoCraftParameters& parameters, const SteadySpin& trim,
                                                   double time_s, const Eigen::Vector2d& wheel_momenta_Nms) {
  if (!wheel_momenta_Nms.allFinite()) {
    throw std::invalid_argument("steady_spin_with_wheel_momenta: the RW-3 momenta must be finite");
  }
  StateVector<double> x = trim.state(time_s);
  if (!parameters.wheel_stores_momentum) {
    if (wheel_momenta_Nms.cwiseAbs().maxCoeff() > 0.0) {
      throw std::invalid_argument(fmt::format(
          "steady_spin_with_wheel_momenta: RW-3 stores no momentum in this model (wheel_stores_momentum = false), "
          "but momenta {} and {} N·m·s were asked for",
          wheel_momenta_Nms(0), wheel_momenta_Nms(1)));
    }
    return x;
  }
  const double I3D[2] = {parameters.craft_a.wheel_inertia_kg_m2[2], parameters.craft_b.wheel_inertia_kg_m2[2]};
  const int wheel[2] = {kDelta3, kEpsilon3};
  for (int craft = 0; craft < 2; ++craft) {
    const double rate = wheel_momenta_Nms(craft) / I3D[craft] - trim.spin_rate_rad_s;  // δ̇3 relative to the body
    x(kNumCoordinates + wheel[craft]) = rate;
    x(wheel[craft]) = rate * time_s;
  }
  return x;
}

double SteadySpin::wheel_rate_rpm() const { return wheel_rate_rad_s * 60.0 / (2.0 * std::numbers::pi); }

}  // namespace emff::model
