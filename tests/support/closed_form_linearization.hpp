// closed_form_linearization.hpp
//
// Test oracle: hand-derived (closed-form) linearization of the 9-DOF two-spacecraft EMFF model of
// Elias et al., "Electromagnetic Formation Flight Dynamics Including Reaction Wheel Gyroscopic
// Stiffening Effects" (JGCD 2007), about the steady-spin nominal of Eqs. (39)-(57).
//
// Derived independently of the library sources; the derivation is in
// docs/closed-form-linearization.md, and every "§" below points to a section of that document.
//
//   M dq'' + C dq' + K dq = F du,   q = [r phi psi a1 a2 a3 b1 b2 b3],
//   u = [muA1 muA2 muA3 muB1 muB2 muB3 TAm1 TAm2 TAm3 TBm1 TBm2 TBm3],   F = -d(residual)/du.
//
// Header-only, depends only on Eigen and the standard library.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <complex>
#include <optional>

namespace emff::test_support {

struct ClosedFormParameters {
  double mass_kg;                  // m = mA + mD
  double radius_m;                 // r0 (half the separation)
  double spin_rate_rad_s;          // Omega = phi-dot_0
  double I1A, I2A, I3A, I1D, I3D;  // kg m^2; the wheel is axisymmetric (I2D = I1D)
  double mu0 = 4e-7 * 3.14159265358979323846;
  bool wheel_stores_momentum = true;  // false: wheel lumped rigidly into the body, h = 0 (§7.2)
  // The absolute RW-3 momentum h of each craft at the equilibrium, if not the trim's h0 of Eq. 55. Any h is an
  // equilibrium of the spacecraft (ω ∥ H), and the linearization depends on the wheel only through H3 = J'3 Ω + h
  // (§6.2), so the same formulas hold there.
  std::optional<double> wheel_momentum_Nms;
};

struct ClosedFormSecondOrder {
  Eigen::Matrix<double, 9, 9> M, C, K;
  Eigen::Matrix<double, 9, 12> F;
};

// Row / column indices (Eq. 42 and Eq. 52 ordering).
namespace closed_form_index {
inline constexpr int r = 0, phi = 1, psi = 2, a1 = 3, a2 = 4, a3 = 5, b1 = 6, b2 = 7, b3 = 8;
inline constexpr int muA1 = 0, muA2 = 1, muA3 = 2, muB1 = 3, muB2 = 4, muB3 = 5;
inline constexpr int TAm1 = 6, TAm2 = 7, TAm3 = 8, TBm1 = 9, TBm2 = 10, TBm3 = 11;
}  // namespace closed_form_index

// ---------------------------------------------------------------------------------------------
// Nominal quantities (§1)
// ---------------------------------------------------------------------------------------------

// §1.2, Eq. (49): mu_0n = sqrt(m 32 pi r0^5 Omega^2 / (3 mu0)).
inline double closed_form_nominal_dipole(const ClosedFormParameters& p) {
  const double pi = 3.14159265358979323846;
  return std::sqrt(p.mass_kg * 32.0 * pi * std::pow(p.radius_m, 5) * p.spin_rate_rad_s * p.spin_rate_rad_s /
                   (3.0 * p.mu0));
}

// §1.3: body-frame gyrostat inertia J' (axis 3 excludes the wheel when it stores momentum).
inline Eigen::Vector3d closed_form_gyrostat_inertia(const ClosedFormParameters& p) {
  const double J3 = p.wheel_stores_momentum ? p.I3A : p.I3A + p.I3D;
  return {p.I1A + p.I1D, p.I2A + p.I1D, J3};
}

// §1.3, Eqs. (55)-(57): nominal absolute wheel momentum h0 = I3D (Omega + delta-dot_0)
// = -(I3A + m r0^2) Omega; zero in the no-momentum variant.
inline double closed_form_nominal_wheel_momentum(const ClosedFormParameters& p) {
  if (!p.wheel_stores_momentum) return 0.0;
  if (p.wheel_momentum_Nms) return *p.wheel_momentum_Nms;
  return -(p.I3A + p.mass_kg * p.radius_m * p.radius_m) * p.spin_rate_rad_s;
}

// §1.3: nominal RW-3 rate relative to the body, Eq. (56) (identical for B, Eq. 57).
inline double closed_form_nominal_wheel_rate(const ClosedFormParameters& p) {
  return -p.spin_rate_rad_s * (p.I3A + p.I3D + p.mass_kg * p.radius_m * p.radius_m) / p.I3D;
}

// §1.3: nominal axial gyrostat momentum H3,0 = J'3 Omega + h0 (= -m r0^2 Omega when the wheel
// stores momentum; = (I3A + I3D) Omega in the no-momentum variant).
inline double closed_form_nominal_axial_momentum(const ClosedFormParameters& p) {
  return closed_form_gyrostat_inertia(p)(2) * p.spin_rate_rad_s + closed_form_nominal_wheel_momentum(p);
}

// §1.2 / §4: magnetic torque stiffness tau0 = mu0 mu_0n^2 / (32 pi r0^3) = m r0^2 Omega^2 / 3
// (= -c0 of Eq. 63).
inline double closed_form_torque_stiffness(const ClosedFormParameters& p) {
  return p.mass_kg * p.radius_m * p.radius_m * p.spin_rate_rad_s * p.spin_rate_rad_s / 3.0;
}

// §8.1: the paper's constants c0..c5 of Eqs. (63)-(65) exactly as printed (all confirmed).
struct PaperConstants {
  double c0, c1, c2, c3, c4, c5;
};
inline PaperConstants paper_eq63_65_constants(const ClosedFormParameters& p) {
  const double pi = 3.14159265358979323846;
  const double m = p.mass_kg, r0 = p.radius_m, W = p.spin_rate_rad_s;
  PaperConstants c{};
  c.c0 = -m * r0 * r0 * W * W / 3.0;
  c.c1 = -r0 * r0 * W * W / 2.0;
  c.c2 = -W * std::sqrt(3.0 * p.mu0 / (32.0 * pi * m * r0 * r0 * r0));
  c.c3 = -W * std::sqrt(p.mu0 * m / (96.0 * pi * r0));  // = m r0 c2 / 3
  c.c4 = (2.0 * (p.I1A + p.I1D) + m * r0 * r0) * W;
  c.c5 = (p.I1A + p.I1D + m * r0 * r0) * W;
  return c;
}

// ---------------------------------------------------------------------------------------------
// The linearization (§7; entries derived in §3-§6)
// ---------------------------------------------------------------------------------------------
inline ClosedFormSecondOrder closed_form_second_order(const ClosedFormParameters& p) {
  namespace ix = closed_form_index;
  const double r0 = p.radius_m, W = p.spin_rate_rad_s;
  const double mu = closed_form_nominal_dipole(p);
  const Eigen::Vector3d J = closed_form_gyrostat_inertia(p);
  const double H3 = closed_form_nominal_axial_momentum(p);
  const double tau = closed_form_torque_stiffness(p);

  ClosedFormSecondOrder s;
  s.M.setZero();
  s.C.setZero();
  s.K.setZero();
  s.F.setZero();

  // ---- mass matrix (§7.1, M) ----
  s.M(ix::r, ix::r) = 1.0;          // §5.1 row r
  s.M(ix::phi, ix::phi) = r0 * r0;  // §5.2 row phi
  s.M(ix::psi, ix::psi) = r0 * r0;  // §5.3 row psi
  s.M(ix::a1, ix::a1) = J(0);       // §6.2 row a1
  s.M(ix::a2, ix::a2) = J(1);       // §6.2 row a2
  s.M(ix::a3, ix::a3) = J(2);       // §6.2 row a3 (I3A, or I3A + I3D in the variant)
  s.M(ix::b1, ix::b1) = J(0);       // §6.3 (B mirrors A)
  s.M(ix::b2, ix::b2) = J(1);       // §6.3
  s.M(ix::b3, ix::b3) = J(2);       // §6.3

  // ---- damping (gyroscopic) matrix (§7.1, C) ----
  s.C(ix::r, ix::phi) = -2.0 * r0 * W;  // §5.1 Coriolis
  s.C(ix::phi, ix::r) = 2.0 * r0 * W;   // §5.2 Coriolis
  // §6.2: C_a1a2 = H3 - (J1 + J2) W  (= -c4 when the wheel stores momentum), C_a2a1 = -C_a1a2
  const double g = H3 - (J(0) + J(1)) * W;
  s.C(ix::a1, ix::a2) = g;
  s.C(ix::a2, ix::a1) = -g;
  s.C(ix::b1, ix::b2) = g;   // §6.3
  s.C(ix::b2, ix::b1) = -g;  // §6.3

  // ---- stiffness matrix (§7.1, K) ----
  s.K(ix::r, ix::r) = -5.0 * W * W;               // §5.1: -Omega^2 (centrifugal) - 4 Omega^2 (1/r^4)
  s.K(ix::phi, ix::phi) = r0 * r0 * W * W;        // §5.2 (= -2 c1)
  s.K(ix::phi, ix::a3) = -0.5 * r0 * r0 * W * W;  // §5.2 (= c1)
  s.K(ix::phi, ix::b3) = -0.5 * r0 * r0 * W * W;  // §5.2 (= c1)
  s.K(ix::psi, ix::psi) = 2.0 * r0 * r0 * W * W;  // §5.3 (= -4 c1)
  s.K(ix::psi, ix::a2) = 0.5 * r0 * r0 * W * W;   // §5.3 (= -c1)
  s.K(ix::psi, ix::b2) = 0.5 * r0 * r0 * W * W;   // §5.3 (= -c1)
  // §6.2 row a1: K = W (H3 - J2 W)  (= -c5 Omega when the wheel stores momentum)
  s.K(ix::a1, ix::a1) = W * (H3 - J(1) * W);
  // §6.2 row a2: K_a2psi = 3 tau0, K_a2a2 = W (H3 - J1 W) + 2 tau0, K_a2b2 = tau0
  s.K(ix::a2, ix::psi) = 3.0 * tau;
  s.K(ix::a2, ix::a2) = W * (H3 - J(0) * W) + 2.0 * tau;
  s.K(ix::a2, ix::b2) = tau;
  // §6.2 row a3: K_a3phi = -3 tau0, K_a3a3 = 2 tau0, K_a3b3 = tau0
  s.K(ix::a3, ix::phi) = -3.0 * tau;
  s.K(ix::a3, ix::a3) = 2.0 * tau;
  s.K(ix::a3, ix::b3) = tau;
  // §6.3 rows b1..b3 (A <-> B swapped)
  s.K(ix::b1, ix::b1) = W * (H3 - J(1) * W);
  s.K(ix::b2, ix::psi) = 3.0 * tau;
  s.K(ix::b2, ix::b2) = W * (H3 - J(0) * W) + 2.0 * tau;
  s.K(ix::b2, ix::a2) = tau;
  s.K(ix::b3, ix::phi) = -3.0 * tau;
  s.K(ix::b3, ix::b3) = 2.0 * tau;
  s.K(ix::b3, ix::a3) = tau;

  // ---- input matrix (§7.1, F = -d residual / du) ----
  const double fr = -r0 * W * W / mu;            // §5.1 (= c2)
  const double ft = 0.5 * r0 * r0 * W * W / mu;  // §5.2, §5.3 (= -r0 c2 / 2)
  const double fm = tau / mu;                    // §6.2 (= -c3)
  s.F(ix::r, ix::muA1) = fr;                     // §5.1
  s.F(ix::r, ix::muB1) = fr;                     // §5.1
  s.F(ix::phi, ix::muA2) = ft;                   // §5.2
  s.F(ix::phi, ix::muB2) = ft;                   // §5.2
  s.F(ix::psi, ix::muA3) = ft;                   // §5.3
  s.F(ix::psi, ix::muB3) = ft;                   // §5.3
  s.F(ix::a1, ix::TAm1) = -1.0;                  // §6.2 (body receives -T_m)
  s.F(ix::a2, ix::muA3) = 2.0 * fm;              // §6.2 (= -2 c3)
  s.F(ix::a2, ix::muB3) = fm;                    // §6.2 (= -c3)
  s.F(ix::a2, ix::TAm2) = -1.0;                  // §6.2
  s.F(ix::a3, ix::muA2) = -2.0 * fm;             // §6.2 (= 2 c3)
  s.F(ix::a3, ix::muB2) = -fm;                   // §6.2 (= c3)
  s.F(ix::a3, ix::TAm3) = -1.0;                  // §6.2
  s.F(ix::b1, ix::TBm1) = -1.0;                  // §6.3
  s.F(ix::b2, ix::muB3) = 2.0 * fm;              // §6.3
  s.F(ix::b2, ix::muA3) = fm;                    // §6.3
  s.F(ix::b2, ix::TBm2) = -1.0;                  // §6.3
  s.F(ix::b3, ix::muB2) = -2.0 * fm;             // §6.3
  s.F(ix::b3, ix::muA2) = -fm;                   // §6.3
  s.F(ix::b3, ix::TBm3) = -1.0;                  // §6.3
  return s;
}

// ---------------------------------------------------------------------------------------------
// Closed-form eigenvalues of the first-order system A = [0 I; -M^-1 K, -M^-1 C] (§9)
// ---------------------------------------------------------------------------------------------
namespace closed_form_detail {

// Both square roots of lambda^2 (real), "+" member first: Im >= 0, and Re >= 0 if purely real.
inline Eigen::Vector2cd pm_sqrt(double lambda_squared) {
  if (lambda_squared >= 0.0) {
    const double v = std::sqrt(lambda_squared);
    return {std::complex<double>(v, 0.0), std::complex<double>(-v, 0.0)};
  }
  const double v = std::sqrt(-lambda_squared);
  return {std::complex<double>(0.0, v), std::complex<double>(0.0, -v)};
}
inline Eigen::Vector2cd pm_sqrt(std::complex<double> lambda_squared) {
  if (lambda_squared.imag() == 0.0) return pm_sqrt(lambda_squared.real());
  const std::complex<double> z = std::sqrt(lambda_squared);
  return {z, -z};
}

// Roots of A x^2 + B x + C = 0 (A != 0), cancellation-free form.
inline Eigen::Vector2cd quadratic_roots(double A, double B, double C) {
  const double disc = B * B - 4.0 * A * C;
  if (disc >= 0.0) {
    const double q = -0.5 * (B + std::copysign(std::sqrt(disc), B));
    if (q == 0.0) return {std::complex<double>(0.0, 0.0), std::complex<double>(0.0, 0.0)};
    return {std::complex<double>(q / A, 0.0), std::complex<double>(C / q, 0.0)};
  }
  const double re = -B / (2.0 * A), im = std::sqrt(-disc) / (2.0 * A);
  return {std::complex<double>(re, im), std::complex<double>(re, -im)};
}

// §9.4/§9.5 shorthand, in units where Omega = 1: a = m r0^2, hbar = -H3,0 / Omega.
struct OutOfPlaneShorthand {
  double J1, J2, a, hbar;
};
inline OutOfPlaneShorthand out_of_plane_shorthand(const ClosedFormParameters& p) {
  const Eigen::Vector3d J = closed_form_gyrostat_inertia(p);
  return {J(0), J(1), p.mass_kg * p.radius_m * p.radius_m, -closed_form_nominal_axial_momentum(p) / p.spin_rate_rad_s};
}

}  // namespace closed_form_detail

// §9.2: in-plane antisymmetric mode (alpha3 - beta3): J'3 D'' + tau0 D = 0,
// lambda = +- i r0 Omega sqrt(m / (3 J'3))  [paper Eq. 72 with I2A corrected to I3A].
// Returns the angular frequency (rad/s).
inline double in_plane_antisymmetric_frequency(const ClosedFormParameters& p) {
  return std::sqrt(closed_form_torque_stiffness(p) / closed_form_gyrostat_inertia(p)(2));
}

// §9.3: in-plane symmetric block (r, phi, alpha3 + beta3): det = s^2 (I s^4 + a s^2 - (5 I + a)),
// s = lambda / Omega, I = J'3, a = m r0^2. Returns x+ = s^2 > 0 and x- = s^2 < 0:
// x+- = [-a +- sqrt((a + 2I)^2 + (4I)^2)] / (2I)   (paper Eqs. 73, 74 -- confirmed).
inline Eigen::Vector2d in_plane_symmetric_s_squared(const ClosedFormParameters& p) {
  const double I = closed_form_gyrostat_inertia(p)(2);
  const double a = p.mass_kg * p.radius_m * p.radius_m;
  const double root = std::sqrt((a + 2.0 * I) * (a + 2.0 * I) + 16.0 * I * I);
  const double x_minus = -(a + root) / (2.0 * I);
  const double x_plus = 2.0 * (5.0 * I + a) / (a + root);  // = (-a + root)/(2I), no cancellation
  return {x_plus, x_minus};
}

// §9.3: the real (unstable/stable) pair +- sigma, sigma = Omega sqrt(x+) (paper lambda_15,16).
inline double in_plane_symmetric_divergence_rate(const ClosedFormParameters& p) {
  return p.spin_rate_rad_s * std::sqrt(in_plane_symmetric_s_squared(p)(0));
}

// §9.3: the oscillatory pair +- i omega, omega = Omega sqrt(-x-) (paper lambda_17,18).
inline double in_plane_symmetric_frequency(const ClosedFormParameters& p) {
  return p.spin_rate_rad_s * std::sqrt(-in_plane_symmetric_s_squared(p)(1));
}

// §9.4: out-of-plane symmetric block (psi, alpha1 + beta1, alpha2 + beta2):
// det = (s^2 + 1) (J1 J2 s^4 + Bs s^2 + Cs),  Bs = 3 J1 J2 + J1 a + (J1 + J2) hbar + hbar^2,
// Cs = (J2 + hbar)(2 J1 + 2 hbar - a).  Returns the two roots s^2 of the quadratic factor
// (the factor s^2 + 1 gives lambda = +- i Omega, the orbit-plane tilt). With zero total angular
// momentum (hbar = a, wheel stores momentum) one root is again exactly -1 (defective, §9.4) and the
// other is -(J2 + a)(2 J1 + a)/(J1 J2).
inline Eigen::Vector2cd out_of_plane_symmetric_s_squared(const ClosedFormParameters& p) {
  const auto sh = closed_form_detail::out_of_plane_shorthand(p);
  const double Bs = 3.0 * sh.J1 * sh.J2 + sh.J1 * sh.a + (sh.J1 + sh.J2) * sh.hbar + sh.hbar * sh.hbar;
  const double Cs = (sh.J2 + sh.hbar) * (2.0 * sh.J1 + 2.0 * sh.hbar - sh.a);
  return closed_form_detail::quadratic_roots(sh.J1 * sh.J2, Bs, Cs);
}

// §9.5: out-of-plane antisymmetric block (alpha1 - beta1, alpha2 - beta2):
// det = J1 J2 s^4 + Ba s^2 + Ca,  Ba = 2 J1 J2 + J1 a / 3 + (J1 + J2) hbar + hbar^2,
// Ca = (J2 + hbar)(J1 + hbar - a/3). Returns the two roots s^2.
inline Eigen::Vector2cd out_of_plane_antisymmetric_s_squared(const ClosedFormParameters& p) {
  const auto sh = closed_form_detail::out_of_plane_shorthand(p);
  const double Ba = 2.0 * sh.J1 * sh.J2 + sh.J1 * sh.a / 3.0 + (sh.J1 + sh.J2) * sh.hbar + sh.hbar * sh.hbar;
  const double Ca = (sh.J2 + sh.hbar) * (sh.J1 + sh.hbar - sh.a / 3.0);
  return closed_form_detail::quadratic_roots(sh.J1 * sh.J2, Ba, Ca);
}

// §9.3 + §9.2: the 8 in-plane eigenvalues, order:
// [0,1] 0, 0 (Jordan block, §9.3); [2,3] +sigma, -sigma; [4,5] +-i omega_sym; [6,7] +-i omega_anti.
inline Eigen::Matrix<std::complex<double>, 8, 1> in_plane_eigenvalues(const ClosedFormParameters& p) {
  using closed_form_detail::pm_sqrt;
  const double W2 = p.spin_rate_rad_s * p.spin_rate_rad_s;
  const Eigen::Vector2d x = in_plane_symmetric_s_squared(p);
  const double wa = in_plane_antisymmetric_frequency(p);
  Eigen::Matrix<std::complex<double>, 8, 1> e;
  e(0) = 0.0;
  e(1) = 0.0;
  e.segment<2>(2) = pm_sqrt(W2 * x(0));
  e.segment<2>(4) = pm_sqrt(W2 * x(1));
  e.segment<2>(6) = pm_sqrt(-wa * wa);
  return e;
}

// §9.4 + §9.5: the 10 out-of-plane eigenvalues, order:
// [0,1] +-i Omega (plane tilt); [2..5] symmetric quadratic factor (two +- pairs);
// [6..9] antisymmetric (two +- pairs).
inline Eigen::Matrix<std::complex<double>, 10, 1> out_of_plane_eigenvalues(const ClosedFormParameters& p) {
  using closed_form_detail::pm_sqrt;
  const double W2 = p.spin_rate_rad_s * p.spin_rate_rad_s;
  const Eigen::Vector2cd xs = out_of_plane_symmetric_s_squared(p);
  const Eigen::Vector2cd xa = out_of_plane_antisymmetric_s_squared(p);
  Eigen::Matrix<std::complex<double>, 10, 1> e;
  e.segment<2>(0) = pm_sqrt(-W2);
  e.segment<2>(2) = pm_sqrt(W2 * xs(0));
  e.segment<2>(4) = pm_sqrt(W2 * xs(1));
  e.segment<2>(6) = pm_sqrt(W2 * xa(0));
  e.segment<2>(8) = pm_sqrt(W2 * xa(1));
  return e;
}

// §9.6: all 18 eigenvalues of A (in-plane first, then out-of-plane, orders as above).
inline Eigen::Matrix<std::complex<double>, 18, 1> closed_form_eigenvalues(const ClosedFormParameters& p) {
  Eigen::Matrix<std::complex<double>, 18, 1> e;
  e.head<8>() = in_plane_eigenvalues(p);
  e.tail<10>() = out_of_plane_eigenvalues(p);
  return e;
}

// §9.7: the paper's Eqs. (72)-(74) EXACTLY AS PRINTED, order [l13, l14, l15, l16, l17, l18]:
//   l13,14 = +- i r0 Omega sqrt(m / (3 I2A))                     (printed I2A; correct is I3A)
//   l15,16 = +- Omega sqrt((-m r0^2 + sqrt((m r0^2 + 2 I3A)^2 + (4 I3A)^2)) / (2 I3A))  (correct)
//   l17,18 = +- i Omega sqrt(( m r0^2 + sqrt((m r0^2 + 2 I3A)^2 + (4 I3A)^2)) / (2 I3A))  (correct)
// (Uses I2A, I3A literally, regardless of wheel_stores_momentum.)
inline Eigen::Matrix<std::complex<double>, 6, 1> paper_eq72_74_eigenvalues(const ClosedFormParameters& p) {
  const double m = p.mass_kg, r0 = p.radius_m, W = p.spin_rate_rad_s, I3 = p.I3A;
  const double a = m * r0 * r0;
  const double root = std::sqrt((a + 2.0 * I3) * (a + 2.0 * I3) + (4.0 * I3) * (4.0 * I3));
  const double w13 = r0 * W * std::sqrt(m / (3.0 * p.I2A));
  const double l15 = W * std::sqrt((-a + root) / (2.0 * I3));
  const double w17 = W * std::sqrt((a + root) / (2.0 * I3));
  Eigen::Matrix<std::complex<double>, 6, 1> e;
  e << std::complex<double>(0.0, w13), std::complex<double>(0.0, -w13), std::complex<double>(l15, 0.0),
      std::complex<double>(-l15, 0.0), std::complex<double>(0.0, w17), std::complex<double>(0.0, -w17);
  return e;
}

}  // namespace emff::test_support
