#include "emff/sizing/coil_sizing.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "emff/physics/constants.hpp"

namespace emff::sizing {
namespace {
void require_positive(const char* name, double value) {
  if (!std::isfinite(value) || value <= 0.0) {
    throw std::invalid_argument(fmt::format("coil sizing: {} = {} must be finite and > 0", name, value));
  }
}
constexpr double kPrefactor = 3.0 * physics::kVacuumPermeability_T_m_per_A / (8.0 * std::numbers::pi);
}  // namespace

double coil_dipole_Am2(double technology, double mass_radius) {
  require_positive("Ic/rho_c", technology);
  require_positive("Mc*Rc", mass_radius);
  return 0.5 * technology * mass_radius;
}

double axial_force_N(double technology, double mass_radius_A, double mass_radius_B, double separation) {
  require_positive("Ic/rho_c", technology);
  require_positive("(Mc*Rc)_A", mass_radius_A);
  require_positive("(Mc*Rc)_B", mass_radius_B);
  require_positive("separation", separation);
  return kPrefactor * technology * technology * mass_radius_A * mass_radius_B / std::pow(separation, 4);
}

double separation_for_force_m(double technology, double mass_radius, double force) {
  require_positive("Ic/rho_c", technology);
  require_positive("Mc*Rc", mass_radius);
  require_positive("force", force);
  return std::pow(kPrefactor * technology * technology * mass_radius * mass_radius / force, 0.25);
}

}  // namespace emff::sizing
