#pragma once
/// The exact magnetic field of a thin circular current loop (near-field coils), in closed form with the
/// complete elliptic integrals K and E (Smythe, Static and Dynamic Electricity, §7.10; in the Cartesian form of
/// Simpson, Lane, Immer and Youngquist, NASA/TM-2013-217919). Far from the loop it tends to the field of the point
/// dipole m = I π a² ẑ that the paper's model uses (physics/dipole.hpp); the difference falls as (a/d)².
///
/// Frame: the loop lies in the x-y plane, centred at the origin, radius a; a positive current circulates
/// counter-clockwise seen from +z, so that its field at the centre is +μ0 I / (2a) ẑ.
#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "emff/physics/constants.hpp"
#include "emff/physics/elliptic_integrals.hpp"

namespace emff::physics {

/// The two brackets of the loop's field as power series in the parameter m = k², for far from the loop (m < 0.05)
/// where the closed forms cancel: from K = (π/2) Σ c_n mⁿ and E = (π/2) Σ e_n mⁿ, c_n = ((2n)! / (2²ⁿ n!²))²,
/// e_n = −c_n / (2n − 1) (DLMF 19.5.1-2), with the terms that cancel exactly left out. 26 terms: m²⁶ < 1e-33.
///  radial: (a² + r²) E − α² K = β² [(1 − m/2) E − (1 − m) K] = β² (π/2) Σ_{n≥2} s_n mⁿ,
///          s_n = e_n − e_{n−1}/2 − c_n + c_{n−1} (s_0 = s_1 = 0);
///  axial:  (a² − r²) E + α² K = β² [(1 − m) K − (1 + m/2) E] + 2 (a² + 2aρ) E
///          = (π/2) [2a² + β² Σ_{n≥2} t_n mⁿ + 2 (a² + 2aρ) Σ_{n≥1} e_n mⁿ],
///          t_n = c_n − c_{n−1} − e_n − e_{n−1}/2 (t_1 = −1, whose β² m = 4aρ cancelled the 2 · 2aρ of the last term).
struct LoopBracketSeries {
  double s[27] = {}, t[27] = {}, e[27] = {};
  LoopBracketSeries() {
    double c[27];
    c[0] = 1.0;
    for (int n = 1; n <= 26; ++n) c[n] = c[n - 1] * std::pow((2.0 * n - 1.0) / (2.0 * n), 2);
    for (int n = 0; n <= 26; ++n) e[n] = -c[n] / (2.0 * n - 1.0);
    for (int n = 2; n <= 26; ++n) {
      s[n] = e[n] - 0.5 * e[n - 1] - c[n] + c[n - 1];
      t[n] = c[n] - c[n - 1] - e[n] - 0.5 * e[n - 1];
    }
  }
  static const LoopBracketSeries& get() {
    static const LoopBracketSeries series;
    return series;
  }
  /// Σ_{n=first}^{26} coefficient[n] mⁿ by Horner's rule.
  template <class S>
  static S sum(const double* coefficient, int first, const S& m) {
    S total = S(0);
    for (int n = 26; n >= first; --n) total = total * m + S(coefficient[n]);
    for (int n = 0; n < first; ++n) total = total * m;
    return total;
  }
};

/// B (T) at `point_m` (loop frame) of a loop of radius `radius_m` carrying `current_A` (turns × current for a coil).
/// Throws std::domain_error on the wire itself (within 1e-12 of the radius), where the field of a thin loop is
/// infinite. Templated on the scalar (double or forward AutoDiff, physics/elliptic_integrals.hpp).
template <class S>
Eigen::Matrix<S, 3, 1> circular_loop_field(double radius_m, const S& current_A, const Eigen::Matrix<S, 3, 1>& point_m) {
  using std::sqrt;
  const double a = radius_m;
  const S x = point_m.x(), y = point_m.y(), z = point_m.z();
  const S rho2 = x * x + y * y, r2 = rho2 + z * z;
  const double mu0 = kVacuumPermeability_T_m_per_A;
  // Near the axis the radial formula below is a difference of two nearly equal terms divided by ρ², so it loses
  // (a/ρ)² of its digits. Within 1e-4 a of the axis the field is instead its expansion in ρ about the axis,
  // B_z = B0 − (ρ²/4) B0'' and B_ρ = −(ρ/2) B0', with B0(z) = μ0 I a² / (2 s³), s² = a² + z²: the terms left out are
  // 1e-8 of B_ρ and 1e-16 of B_z there, and the closed form's rounding is about as small on the other side. (The
  // expansion uses ρ² only, so its derivatives are finite on the axis too.)
  if (rho2 < S(1e-8 * a * a)) {
    const S s2 = a * a + z * z, s = sqrt(s2);
    const S b0 = mu0 * current_A * a * a / (S(2) * s2 * s);
    const S axial = b0 * (S(1) - S(0.75) * rho2 * (S(4) * z * z - a * a) / (s2 * s2));
    const S radial_per_rho = S(1.5) * b0 * z / s2;
    return {radial_per_rho * x, radial_per_rho * y, axial};
  }
  const S rho = sqrt(rho2);
  const S alpha2 = a * a + r2 - S(2 * a) * rho;  // squared distance to the nearest point of the wire
  const S beta2 = a * a + r2 + S(2 * a) * rho;   // ... to the farthest
  if (alpha2 <= S(1e-24 * a * a))
    throw std::domain_error("emff::physics::circular_loop_field: the point is on the wire");
  const S beta = sqrt(beta2);
  const S m = S(4 * a) * rho / beta2;  // k², from β² − α² = 4aρ (not 1 − α²/β², which cancels far away)
  const S c = mu0 * current_A / std::numbers::pi;
  // Far from the loop both brackets cancel: the radial one to β² (π/2)(3m²/16 + …), losing about 16 ε / (3 m²) of its
  // digits (all of them by d = 1e4 a), the axial one to (π/2)(2a² + …) from terms of order r². Below m = 0.05 they are
  // instead the series with the cancelled terms removed (LoopBracketSeries), good to rounding there.
  S radial_bracket;
  S axial;
  if (m < S(0.05)) {
    const LoopBracketSeries& series = LoopBracketSeries::get();
    const double half_pi = 0.5 * std::numbers::pi;
    radial_bracket = beta2 * half_pi * LoopBracketSeries::sum(series.s, 2, m);
    const S axial_bracket = half_pi * (S(2 * a * a) + beta2 * LoopBracketSeries::sum(series.t, 2, m) +
                                       S(2) * (S(a * a) + S(2 * a) * rho) * LoopBracketSeries::sum(series.e, 1, m));
    axial = c / (S(2) * alpha2 * beta) * axial_bracket;
  } else {
    const auto [big_k, big_e] = complete_elliptic_integrals(S(sqrt(m)));
    radial_bracket = (a * a + r2) * big_e - alpha2 * big_k;
    axial = c / (S(2) * alpha2 * beta) * ((a * a - r2) * big_e + alpha2 * big_k);
  }
  const S radial_per_rho = c * z / (S(2) * alpha2 * beta * rho2) * radial_bracket;
  return {radial_per_rho * x, radial_per_rho * y, axial};
}

/// The double-precision call with a plain vector (the scalar cannot be deduced from a braced point).
inline Eigen::Vector3d circular_loop_field(double radius_m, double current_A, const Eigen::Vector3d& point_m) {
  return circular_loop_field<double>(radius_m, current_A, point_m);
}

/// The vector potential A (T·m) of the same loop at `point_m`: azimuthal, A_φ = μ0 I / (π k) √(a/ρ) [(1 − k²/2) K − E]
/// with k² = 4aρ / ((a + ρ)² + z²) (Smythe §7.10; Jackson Eq. 5.37). The flux of the loop through a second closed
/// curve is ∮ A · dl, so the mutual inductance of two loops follows from it without the field: the near-field tests
/// check the force against the gradient of that inductance. Zero on the axis; throws on the wire.
inline Eigen::Vector3d circular_loop_vector_potential(double radius_m, double current_A,
                                                      const Eigen::Vector3d& point_m) {
  const double a = radius_m;
  const double x = point_m.x(), y = point_m.y(), z = point_m.z();
  const double rho2 = x * x + y * y, rho = std::sqrt(rho2);
  const double mu0 = kVacuumPermeability_T_m_per_A;
  if (rho < 1e-12 * a) return Eigen::Vector3d::Zero();
  const double denominator = (a + rho) * (a + rho) + z * z;
  if ((a - rho) * (a - rho) + z * z <= 1e-24 * a * a)
    throw std::domain_error("emff::physics::circular_loop_vector_potential: the point is on the wire");
  const double k2 = 4.0 * a * rho / denominator, k = std::sqrt(k2);
  // (1 − k²/2) K − E cancels to (π/2)(k⁴/16 + 3k⁶/64 + 75k⁸/2048 + …) for small k, losing about 16 ε / k⁴ of its
  // digits; below k² = 1e-3 the series (to k⁸, next term ~ 1e-9 of the first) is used instead.
  double bracket = 0.0;
  if (k2 < 1e-3) {
    bracket = 0.5 * std::numbers::pi * k2 * k2 * (1.0 / 16.0 + k2 * (3.0 / 64.0 + k2 * 75.0 / 2048.0));
  } else {
    bracket = (1.0 - 0.5 * k2) * std::comp_ellint_1(k) - std::comp_ellint_2(k);
  }
  const double a_phi = mu0 * current_A / (std::numbers::pi * k) * std::sqrt(a / rho) * bracket;
  return {-a_phi * y / rho, a_phi * x / rho, 0.0};
}

}  // namespace emff::physics
