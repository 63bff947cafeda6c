#pragma once
/// Eigenvalues of a linear system with each mode's classification and its dominant degrees of freedom.
#include <Eigen/Core>
#include <complex>
#include <string>
#include <vector>

namespace emff::linear {

/// Where an eigenvalue lies, decided with a tolerance relative to the spectral radius.
enum class ModeClass { kZero, kStableReal, kUnstableReal, kOscillatory, kStableOscillatory, kUnstableOscillatory };

/// "zero", "stable real", "unstable real", "imaginary axis", "stable complex", "unstable complex".
const char* to_string(ModeClass c);

/// One degree of freedom's share of a mode (shares of one mode sum to 1).
struct Participation {
  std::string dof;
  double share;
};

struct Mode {
  std::complex<double> eigenvalue;  ///< 1/s
  ModeClass classification;
  std::vector<Participation> dominant;  ///< DOFs with share >= 10 %, largest first (at least one)
};

struct ModalAnalysis {
  std::vector<Mode> modes;    ///< sorted by imaginary part within groups: real part descending
  double spectral_radius;     ///< 1/s
  double relative_tolerance;  ///< |Re λ| or |λ| below tolerance × spectral radius counts as zero
  int count(ModeClass c) const;
};

/// Eigen-decomposition of A for a second-order system with states [positions; rates] (size 2n, n DOF names).
/// `dof_scale` (size n) expresses each position in its natural unit before the participation is measured, and
/// the same diagonal similarity (positions by dof_scale, rates by dof_scale·rate_scale) conditions the
/// eigenvalue problem. A defective eigenvalue (the rigid-body modes) is split by rounding by ~√ε of the
/// spectral radius, so the default tolerance is 1e-7.
ModalAnalysis analyze_modes(const Eigen::MatrixXd& A, const std::vector<std::string>& dof_names,
                            const Eigen::VectorXd& state_scale, double relative_tolerance = 1e-7);

/// The same for any state vector (no [positions; rates] structure): each state is named, its share of a mode is
/// measured over the whole scaled eigenvector, and states of the same name are pooled. `state_scale` conditions the
/// eigenvalue problem by the similarity diag(state_scale) as above.
ModalAnalysis analyze_state_modes(const Eigen::MatrixXd& A, const std::vector<std::string>& state_names,
                                  const Eigen::VectorXd& state_scale, double relative_tolerance = 1e-7);

}  // namespace emff::linear
