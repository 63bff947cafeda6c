#include "emff/linear/modal_analysis.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <complex>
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

namespace {

/// The class of an eigenvalue with the tolerance `tol` (an absolute 1/s).
ModeClass classify(std::complex<double> eigenvalue, double tol) {
  const double re = eigenvalue.real(), im = eigenvalue.imag();
  // A Jordan block at 0 splits as √(ε·‖A‖): allow a wider band for the origin than for the axis.
  if (std::abs(eigenvalue) <= tol * 1e2) return ModeClass::kZero;
  if (std::abs(im) <= tol) {
    return std::abs(re) <= tol ? ModeClass::kZero : re < 0 ? ModeClass::kStableReal : ModeClass::kUnstableReal;
  }
  return std::abs(re) <= tol ? ModeClass::kOscillatory
         : re < 0            ? ModeClass::kStableOscillatory
                             : ModeClass::kUnstableOscillatory;
}

/// Eigen-decomposition of the scaled matrix; each mode's participation from `participating` rows of the scaled
/// eigenvector, pooled by `names` (one per participating row).
ModalAnalysis modes_of(const Eigen::MatrixXd& A, const std::vector<std::string>& names, Eigen::Index participating,
                       const Eigen::VectorXd& state_scale, double relative_tolerance) {
  // Similarity by the physical scales: Â = S⁻¹ A S has the same eigenvalues, better conditioned.
  const Eigen::MatrixXd scaled = state_scale.cwiseInverse().asDiagonal() * A * state_scale.asDiagonal();
  Eigen::EigenSolver<Eigen::MatrixXd> solver(scaled, true);
  if (solver.info() != Eigen::Success) throw std::runtime_error("analyze_modes: eigenvalue iteration failed");
  ModalAnalysis result;
  result.relative_tolerance = relative_tolerance;
  result.spectral_radius = solver.eigenvalues().cwiseAbs().maxCoeff();
  const double tol = relative_tolerance * std::max(result.spectral_radius, 1e-300);
  for (Eigen::Index k = 0; k < A.rows(); ++k) {
    Mode mode;
    mode.eigenvalue = solver.eigenvalues()(k);
    mode.classification = classify(mode.eigenvalue, tol);
    const Eigen::VectorXcd v = solver.eigenvectors().col(k).head(participating);
    const double total = v.cwiseAbs().sum();
    std::vector<Participation> shares;
    for (Eigen::Index i = 0; i < participating; ++i) {
      const double share = total > 0 ? std::abs(v(i)) / total : 0.0;
      const auto same = std::find_if(shares.begin(), shares.end(), [&](const auto& s) { return s.dof == names[i]; });
      if (same == shares.end()) {
        shares.push_back({names[static_cast<std::size_t>(i)], share});
      } else {
        same->share += share;
      }
    }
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

}  // namespace

ModalAnalysis analyze_modes(const Eigen::MatrixXd& A, const std::vector<std::string>& dof_names,
                            const Eigen::VectorXd& state_scale, double relative_tolerance) {
  const Eigen::Index n = static_cast<Eigen::Index>(dof_names.size());
  if (A.rows() != 2 * n || A.cols() != 2 * n || state_scale.size() != 2 * n) {
    throw std::invalid_argument("analyze_modes: A must be 2n×2n and state_scale 2n for n DOF names");
  }
  // Participation from the position part of the (scaled) eigenvector.
  return modes_of(A, dof_names, n, state_scale, relative_tolerance);
}

ModalAnalysis analyze_state_modes(const Eigen::MatrixXd& A, const std::vector<std::string>& state_names,
                                  const Eigen::VectorXd& state_scale, double relative_tolerance) {
  const Eigen::Index n = static_cast<Eigen::Index>(state_names.size());
  if (A.rows() != n || A.cols() != n || state_scale.size() != n) {
    throw std::invalid_argument("analyze_state_modes: A must be n×n and state_scale n for n state names");
  }
  return modes_of(A, state_names, n, state_scale, relative_tolerance);
}

}  // namespace emff::linear
