#include "emff/sizing/coil_design.hpp"

#include <fmt/format.h>

#include <numbers>
#include <stdexcept>

#include "emff/sizing/coil_sizing.hpp"

namespace emff::sizing {

std::optional<DipoleCapability> dipole_capability(const CoilDesign& d) {
  const bool ampere_turns = d.turns || d.max_current_A;
  const bool wire = d.mass_kg || d.wire_technology_A_m_per_kg;
  if (ampere_turns && wire) {
    throw std::invalid_argument(
        "coil design: give turns and max_current_A, or mass_kg and wire_technology_A_m_per_kg, "
        "not both");
  }
  if (ampere_turns) {
    if (!d.turns || !d.max_current_A) {
      throw std::invalid_argument("coil design: turns and max_current_A go together");
    }
    return DipoleCapability{
        *d.turns * *d.max_current_A * std::numbers::pi * d.radius_m * d.radius_m,
        fmt::format("N I pi R^2 = {:g} x {:g} A x pi x ({:g} m)^2 (Eq. 19)", *d.turns, *d.max_current_A, d.radius_m)};
  }
  if (wire) {
    if (!d.mass_kg || !d.wire_technology_A_m_per_kg) {
      throw std::invalid_argument("coil design: mass_kg and wire_technology_A_m_per_kg go together");
    }
    return DipoleCapability{coil_dipole_Am2(*d.wire_technology_A_m_per_kg, *d.mass_kg * d.radius_m),
                            fmt::format("(Ic/rho_c) Mc R / 2 = {:g} A m/kg x {:g} kg x {:g} m / 2 (Eq. 82)",
                                        *d.wire_technology_A_m_per_kg, *d.mass_kg, d.radius_m)};
  }
  return std::nullopt;
}

}  // namespace emff::sizing
