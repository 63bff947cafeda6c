#include "emff/physics/gauss_legendre.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace emff::physics {

namespace {
CircleQuadrature with_trigonometry(CircleQuadrature rule) {
  for (double angle : rule.angles_rad) {
    rule.cosines.push_back(std::cos(angle));
    rule.sines.push_back(std::sin(angle));
  }
  return rule;
}

void check_order(const char* rule, int nodes) {
  if (nodes < 1 || nodes > 512)
    throw std::invalid_argument(std::string(rule) + ": the order must be in [1, 512], not " + std::to_string(nodes));
}
}  // namespace

CircleQuadrature circle_trapezoid(int nodes) {
  check_order("circle_trapezoid", nodes);
  CircleQuadrature rule;
  for (int i = 0; i < nodes; ++i) {
    rule.angles_rad.push_back(2.0 * std::numbers::pi * i / nodes);
    rule.weights.push_back(2.0 * std::numbers::pi / nodes);
  }
  return with_trigonometry(rule);
}

CircleQuadrature circle_gauss_legendre(int nodes) {
  check_order("circle_gauss_legendre", nodes);
  // Jacobi matrix of the Legendre polynomials: zero diagonal, off-diagonal k / √(4k² − 1) (Golub & Welsch 1969).
  Eigen::VectorXd diagonal = Eigen::VectorXd::Zero(nodes);
  Eigen::VectorXd off_diagonal(std::max(nodes - 1, 0));
  for (int k = 1; k < nodes; ++k) off_diagonal(k - 1) = k / std::sqrt(4.0 * k * k - 1.0);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver;
  solver.computeFromTridiagonal(diagonal, off_diagonal, Eigen::ComputeEigenvectors);
  CircleQuadrature rule;
  rule.angles_rad.resize(nodes);
  rule.weights.resize(nodes);
  for (int i = 0; i < nodes; ++i) {
    const double x = solver.eigenvalues()(i);  // on [−1, 1]
    const double v0 = solver.eigenvectors()(0, i);
    rule.angles_rad[i] = std::numbers::pi * (1.0 + x);
    rule.weights[i] = std::numbers::pi * 2.0 * v0 * v0;  // the [−1, 1] weight 2 v0², times dθ/dx = π
  }
  return with_trigonometry(rule);
}

}  // namespace emff::physics
