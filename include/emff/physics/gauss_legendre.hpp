#pragma once
/// Gauss–Legendre quadrature, mapped onto the full circle [0, 2π) for the near-field coil integrals
/// (physics/coil_triad.hpp). The nodes and weights are the Golub–Welsch ones: the eigenvalues of the Jacobi matrix of
/// the Legendre polynomials and the squared first components of its eigenvectors (Eigen's tridiagonal
/// SelfAdjointEigenSolver), accurate to a few ulp for the orders used here.
#include <vector>

namespace emff::physics {

/// An n-point rule on the circle: ∫₀^{2π} f(θ) dθ ≈ Σ weights[i] f(angles_rad[i]). Exact for f a polynomial in θ of
/// degree < 2n; for the smooth periodic integrands of the coil forces the error falls exponentially with n.
struct CircleQuadrature {
  std::vector<double> angles_rad;
  std::vector<double> weights;
  std::vector<double> cosines, sines;  ///< cos and sin of each angle, computed once
  [[nodiscard]] int nodes() const { return static_cast<int>(angles_rad.size()); }
};

/// The n-point Gauss–Legendre rule on [0, 2π). Throws std::invalid_argument unless 1 <= n <= 512.
CircleQuadrature circle_gauss_legendre(int nodes);

/// The n-point trapezoidal rule on the circle (nodes 2πi/n, weights 2π/n): for a smooth periodic integrand it is the
/// natural rule, converging about twice as fast per node as Gauss–Legendre, whose nodes crowd the two ends of
/// [0, 2π) where nothing special happens (docs/near-field.md, "Quadrature"). Same range of n.
CircleQuadrature circle_trapezoid(int nodes);

}  // namespace emff::physics
