#pragma once
/// Physical parameters of the paper's two-spacecraft array (Table 2), with their validity rules.
#include <array>
#include <string>
#include <vector>

namespace emff::model {

/// One spacecraft: rigid body plus its momentum-storing reaction wheel RW-3 on body axis 3 (paper Fig. 3).
/// RW-1 and RW-2 are pure motor torques (Sec. I); their mass and inertia are part of the body.
struct CraftParameters {
  double body_mass_kg = 600.0;                                    ///< m_A (Table 2)
  std::array<double, 3> body_inertia_kg_m2 = {7.0, 7.0, 10.0};    ///< principal I1A, I2A, I3A (Table 2)
  double wheel_mass_kg = 8.9;                                     ///< m_D, RW-3 (Table 2)
  std::array<double, 3> wheel_inertia_kg_m2 = {0.08, 0.08, 0.1};  ///< I1D, I2D, I3D of RW-3 (Table 2)

  /// Total translating mass m = m_A + m_D (kg), the mass of Eq. 27.
  [[nodiscard]] double total_mass_kg() const { return body_mass_kg + wheel_mass_kg; }
  bool operator==(const CraftParameters&) const = default;
};

/// Parameters of the two-craft array model of Sec. III (identical craft, centre of mass fixed).
struct TwoCraftParameters {
  double radius_m = 7.5;                                           ///< r0: half the separation (Table 2)
  double spin_rate_rad_s = 2.0 * 3.14159265358979323846 / 7200.0;  ///< φ̇0 = 1 rev / 2 h (Table 2)
  CraftParameters craft_a;                                         ///< spacecraft A
  CraftParameters craft_b;                                         ///< spacecraft B (must equal A, Sec. II.B)
  /// true: RW-3 stores the array's angular momentum (the paper's gyrostat model, Eqs. 28-31, 55-57).
  /// false: RW-3 is a pure torque source rigidly lumped into the body; no gyroscopic stiffening.
  bool wheel_stores_momentum = true;

  bool operator==(const TwoCraftParameters&) const = default;
};

/// How the plant computes the forces and torques between the two craft's coils.
enum class ForceModel {
  kFarField,   ///< point dipoles (paper Eqs. 21-26): the default, and always the controller's design model
  kNearField,  ///< three orthogonal circular coils per craft, exact fields and quadrature (physics/coil_triad.hpp)
};
/// The quadrature over each coil's wire for the near field.
enum class CoilQuadratureRule {
  kGaussLegendre,  ///< Gauss–Legendre on [0, 2π) (the default)
  kTrapezoid,      ///< equally spaced nodes: for the periodic integrand it converges about twice as fast per node
};

/// Each craft's coils as built: three orthogonal, co-centred circular coils of one radius on the body axes.
struct CoilGeometry {
  double radius_m = 0.75;  ///< R (the paper's 0.75 m coil, Sec. V)
  int quadrature_nodes = 16;
  CoilQuadratureRule rule = CoilQuadratureRule::kGaussLegendre;
  bool operator==(const CoilGeometry&) const = default;
};

/// A parameter that violates a validity rule: which one, its value, and the allowed range.
struct ParameterViolation {
  std::string key;            ///< dotted name, e.g. "craft_a.body_inertia_kg_m2[2]"
  std::string allowed_range;  ///< human-readable rule, e.g. "> 0"
  std::string message;        ///< full sentence
};

/// Every rule the two-craft model needs, checked at once: finite values, masses > 0, inertias > 0 and obeying
/// the triangle inequality (I_i <= I_j + I_k) for body and wheel, radius > 0, spin rate finite and nonzero,
/// an axisymmetric wheel (I1D = I2D, which makes the model independent of the wheel angle), and identical craft
/// (the paper's dependent-B formulation, Sec. II.B, holds only for identical masses). Empty when valid.
std::vector<ParameterViolation> find_violations(const TwoCraftParameters& parameters);

/// Throws std::invalid_argument listing every violation; returns the parameters unchanged when valid.
const TwoCraftParameters& validated(const TwoCraftParameters& parameters);

}  // namespace emff::model
