#pragma once
/// A coil as built, and the largest dipole it can carry (paper Sec. VI). Each craft has three such coils on
/// its body axes; the loop may command at most this dipole from each.
#include <optional>
#include <string>

namespace emff::sizing {

/// One coil's design, as a scenario's [coils] table gives it: either turns and current, or mass and wire technology.
struct CoilDesign {
  double radius_m = 0.75;               ///< R
  std::optional<double> turns;          ///< N
  std::optional<double> max_current_A;  ///< the current per turn at its limit (the wire's critical current)
  std::optional<double> mass_kg;        ///< Mc, the wire's mass in one coil
  std::optional<double> wire_technology_A_m_per_kg;  ///< Ic/ρc (16,250 A·m/kg for today's HTS wire at 77 K, Sec. VI)
};

/// The largest dipole of a coil, and how it follows from the design.
struct DipoleCapability {
  double max_dipole_Am2 = 0.0;
  std::string formula;  ///< e.g. "N I pi R^2 = 600 x 100 A x pi x (0.75 m)^2 (Eq. 19)"
};

/// μmax = N I π R² (Eq. 19) from turns and current, or μmax = (Ic/ρc) Mc R / 2 (Eq. 82) from mass and technology;
/// unset when the design gives neither pair. Throws std::invalid_argument when it gives both, or half of one.
std::optional<DipoleCapability> dipole_capability(const CoilDesign& design);

}  // namespace emff::sizing
