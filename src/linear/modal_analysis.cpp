#include "emff/linear/modal_analysis.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <stdexcept>

namespace emff::linear {

const char* to_string(ModeClass c) {
  switch (c) {
    case ModeClass::kZero:
      return "zero";
    case ModeClass::kStableReal:
      return "stable real";
    case ModeClass::kUnstableReal:
      return "unstable real";
    case ModeClass::kOscillatory:
      return "imaginary axis";
    case ModeClass::kStableOscillatory:
      return "stable complex";
    case ModeClass::kUnstableOscillatory:
      return "unstable complex";
  }
  return "unknown";
}

int ModalAnalysis::count(ModeClass c) const {
  return static_cast<int>(
      std::count_if(modes.begin(), modes.end(), [c](const Mode& m) { return m.classification == c; }));
}

ModalAnalysis analyze_modes(const Eigen::MatrixXd& A, const std::vector<std::string>& dof_names,
                            const Eigen::VectorXd& state_scale, double relative_tolerance) {
  const Eigen::Index n = static_cast<Eigen::Index>(dof_names.size());
  if (A.rows() != 2 * n || A.cols() != 2 * n || state_scale.size() != 2 * n) {
    throw std::invalid_argument("analyze_modes: A must be 2n×2n and state_scale 2n for n DOF names");
  }
  // Similarity by the physical scales: Â = S⁻¹ A S has the same eigenvalues, better conditioned.
  const Eigen::MatrixXd scaled = state_scale.cwiseInverse().asDiagonal() * A * state_scale.asDiagonal();
  Eigen::EigenSolver<Eigen::MatrixXd> solver(scaled, true);
  if (solver.info() != Eigen::Success) throw std::runtime_error("analyze_modes: eigenvalue iteration failed");
  ModalAnalysis result;
  result.relative_tolerance = relative_tolerance;
  result.spectral_radius = solver.eigenvalues().cwiseAbs().maxCoeff();
  const double tol = relative_tolerance * std::max(result.spectral_radius, 1e-300);
  for (Eigen::Index k = 0; k < 2 * n; ++k) {
    Mode mode;
    mode.eigenvalue = solver.eigenvalues()(k);
    const double re = mode.eigenvalue.real(), im = mode.eigenvalue.imag();
    if (std::abs(mode.eigenvalue) <= tol * 1e2) {
      // A Jordan block at 0 splits as √(ε·‖A‖): allow a wider band for the origin than for the axis.
      mode.classification = ModeClass::kZero;
    } else if (std::abs(im) <= tol) {
      mode.classification = std::abs(re) <= tol ? ModeClass::kZero
                            : re < 0            ? ModeClass::kStableReal
                                                : ModeClass::kUnstableReal;
    } else {
      mode.classification = std::abs(re) <= tol ? ModeClass::kOscillatory
                            : re < 0            ? ModeClass::kStableOscillatory
                                                : ModeClass::kUnstableOscillatory;
    }
    // Participation from the position part of the (scaled) eigenvector.
    const Eigen::VectorXcd v = solver.eigenvectors().col(k).head(n);
    const double total = v.cwiseAbs().sum();
    std::vector<Participation> shares;
    for (Eigen::Index i = 0; i < n; ++i) shares.push_back({dof_names[i], total > 0 ? std::abs(v(i)) / total : 0.0});
    std::sort(shares.begin(), shares.end(), [](const auto& a, const auto& b) { return a.share > b.share; });
    for (const auto& s : shares) {
      if (s.share >= 0.1 || mode.dominant.empty()) mode.dominant.push_back(s);
    }
    result.modes.push_back(mode);
  }
  std::sort(result.modes.begin(), result.modes.end(), [](const Mode& a, const Mode& b) {
    if (a.eigenvalue.real() != b.eigenvalue.real()) return a.eigenvalue.real() > b.eigenvalue.real();
    return a.eigenvalue.imag() > b.eigenvalue.imag();
  });
  return result;
}

}  // namespace emff::linear
