#include "emff/linear/controllability.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <vector>

// SLICOT ships no header: AB01ND as compiled by gfortran (trailing underscore, every argument by pointer,
// column-major arrays, INTEGER = int, one hidden size_t length per CHARACTER argument).
extern "C" void ab01nd_(const char* jobz, const int* n, const int* m, double* a, const int* lda, double* b,
                        const int* ldb, int* ncont, int* indcon, int* nblk, double* z, const int* ldz, double* tau,
                        const double* tol, int* iwork, double* dwork, const int* ldwork, int* info,
                        std::size_t jobz_len);

namespace emff::linear {
namespace {

void require_finite(const Eigen::MatrixXd& M, const char* name, const char* function) {
  if (!M.allFinite()) {
    throw std::invalid_argument(
        fmt::format("{}: {} contains NaN or infinite entries; pass finite data", function, name));
  }
}

// Returns the scale vector to use (all ones when `scale` is empty), after checking its size and entries.
Eigen::VectorXd checked_scale(const Eigen::VectorXd& scale, Eigen::Index expected, const char* name, const char* noun,
                              const char* function) {
  if (scale.size() == 0) return Eigen::VectorXd::Ones(expected);
  if (scale.size() != expected) {
    throw std::invalid_argument(
        fmt::format("{}: {} has {} entries but must have {} (one per {}), or be empty for "
                    "no scaling",
                    function, name, scale.size(), expected, noun));
  }
  for (Eigen::Index i = 0; i < scale.size(); ++i) {
    if (!(std::isfinite(scale(i)) && scale(i) > 0.0)) {
      throw std::invalid_argument(
          fmt::format("{}: {}({}) = {} must be a positive finite typical magnitude", function, name, i, scale(i)));
    }
  }
  return scale;
}

void require_positive_tolerance(double tol, const char* name, const char* function) {
  if (!(std::isfinite(tol) && tol > 0.0)) {
    throw std::invalid_argument(fmt::format("{}: {} = {} must be positive and finite", function, name, tol));
  }
}

// The PBH test of [Â − λI, B̂] at one eigenvalue; ab_norm = ‖[Â, B̂]‖₂.
PbhEigenvalueTest pbh_test(const Eigen::MatrixXd& Ah, const Eigen::MatrixXd& Bh, std::complex<double> lambda,
                           double ab_norm, double pbh_tol) {
  const Eigen::Index n = Ah.rows(), m = Bh.cols();
  Eigen::MatrixXcd M(n, n + m);
  M.leftCols(n) = Ah.cast<std::complex<double>>();
  M.leftCols(n).diagonal().array() -= lambda;
  M.rightCols(m) = Bh.cast<std::complex<double>>();
  const Eigen::BDCSVD<Eigen::MatrixXcd> svd(M);
  PbhEigenvalueTest test;
  test.eigenvalue = lambda;
  test.smallest_singular_value = svd.singularValues()(n - 1);
  test.relative_margin = ab_norm > 0.0 ? test.smallest_singular_value / ab_norm : 0.0;
  test.controllable = test.relative_margin > pbh_tol;
  return test;
}

// The staircase form (Â, B̂) → (Zᵀ Â Z, Zᵀ B̂) = ([A_c *; 0 A_u], [B_c; 0]) of SLICOT AB01ND (Konstantinov, Petkov and
// Christov 1981; Paige 1981): successive rank-revealing QR factorizations, O(n³), backward stable. The controllable
// subspace has the dimension of A_c; the uncontrollable eigenvalues are those of A_u, exactly (a similarity).
ControllabilityReport analyze_scaled_staircase(const Eigen::MatrixXd& Ah, const Eigen::MatrixXd& Bh, double pbh_tol,
                                               double stability_rel_tol) {
  const int n = static_cast<int>(Ah.rows()), m = static_cast<int>(Bh.cols());
  ControllabilityReport report;
  report.test = ControllabilityTest::kStaircase;
  report.state_dimension = n;
  report.pbh_relative_tolerance = pbh_tol;
  Eigen::MatrixXd a = Ah, b = Bh;
  int ncont = 0, indcon = 0, info = 0, ldz = 1;
  std::vector<int> nblk(static_cast<std::size_t>(n)), iwork(static_cast<std::size_t>(m));
  std::vector<double> tau(static_cast<std::size_t>(n));
  const int ldwork = std::max({1, n, 3 * m}) * 32;  // the minimum is max(1, n, 3m); more lets DORMQR block
  std::vector<double> dwork(static_cast<std::size_t>(ldwork));
  double z = 0.0;
  ab01nd_("N", &n, &m, a.data(), &n, b.data(), &n, &ncont, &indcon, nblk.data(), &z, &ldz, tau.data(), &pbh_tol,
          iwork.data(), dwork.data(), &ldwork, &info, 1);
  if (info != 0) {
    throw std::logic_error(fmt::format("analyze_controllability: SLICOT AB01ND rejected argument {}", -info));
  }
  report.rank = ncont;
  report.rank_relative_tolerance = pbh_tol;
  report.controllable = ncont == n;
  report.stabilizable = true;
  const double a_norm = Eigen::BDCSVD<Eigen::MatrixXd>(Ah).singularValues()(0);
  report.stability_tolerance = stability_rel_tol * a_norm;
  if (ncont == n) return report;
  Eigen::MatrixXd AB(n, n + m);
  AB << Ah, Bh;
  const double ab_norm = Eigen::BDCSVD<Eigen::MatrixXd>(AB).singularValues()(0);
  const Eigen::MatrixXd uncontrollable_part = a.bottomRightCorner(n - ncont, n - ncont);
  const Eigen::VectorXcd eigenvalues = Eigen::EigenSolver<Eigen::MatrixXd>(uncontrollable_part, false).eigenvalues();
  // Each margin costs an SVD of n × (n + m): computed for up to kStaircaseMarginsComputed uncontrollable eigenvalues,
  // so that a system with most of its states unreachable (B = 0 at 64 craft) does not cost the O(n⁴) the staircase
  // avoids; beyond, the margins are given as 0 (the staircase found them below the tolerance).
  const bool margins = eigenvalues.size() <= kStaircaseMarginsComputed;
  for (Eigen::Index k = 0; k < eigenvalues.size(); ++k) {
    const std::complex<double> lambda = eigenvalues(k);
    report.uncontrollable_eigenvalues.push_back(lambda);
    if (!(lambda.real() < -report.stability_tolerance)) report.stabilizable = false;
    PbhEigenvalueTest test{lambda, 0.0, 0.0, false};
    if (margins) test = pbh_test(Ah, Bh, lambda, ab_norm, pbh_tol);
    test.controllable = false;  // the staircase decided; the margin says how far [Â − λI, B̂] is from rank n − 1
    report.pbh.push_back(test);
  }
  return report;
}

// Core test on already-scaled matrices (Â, B̂); shared by the controllability and observability analyses.
ControllabilityReport analyze_scaled(const Eigen::MatrixXd& Ah, const Eigen::MatrixXd& Bh, double pbh_tol,
                                     double rank_tol, double stability_rel_tol, ControllabilityTest test) {
  const Eigen::Index n = Ah.rows();
  const Eigen::Index m = Bh.cols();
  if (test == ControllabilityTest::kStaircase ||
      (test == ControllabilityTest::kAutomatic && n > kEveryEigenvalueStateLimit)) {
    return analyze_scaled_staircase(Ah, Bh, pbh_tol, stability_rel_tol);
  }
  ControllabilityReport report;
  report.test = ControllabilityTest::kEveryEigenvalue;
  report.state_dimension = static_cast<int>(n);
  report.pbh_relative_tolerance = pbh_tol;
  report.rank_relative_tolerance = rank_tol;

  // Kalman rank test on the column-normalised controllability matrix.
  Eigen::MatrixXd K = ctrb(Ah, Bh);
  for (Eigen::Index j = 0; j < K.cols(); ++j) {
    const double norm = K.col(j).norm();
    if (norm > 0.0) K.col(j) /= norm;
  }
  // Divide and conquer (BDCSVD): the same singular values to ε‖K‖ as one-sided Jacobi, which is what a rank threshold
  // relative to σ1 needs, and far faster on the n × nm Kalman matrix of a large formation (198 × 19008 for 16 craft).
  const Eigen::BDCSVD<Eigen::MatrixXd> kalman_svd(K);
  report.singular_values = kalman_svd.singularValues().head(n);
  const double sigma_max = report.singular_values.size() > 0 ? report.singular_values(0) : 0.0;
  report.rank = 0;
  for (Eigen::Index i = 0; i < report.singular_values.size(); ++i) {
    if (sigma_max > 0.0 && report.singular_values(i) > rank_tol * sigma_max) ++report.rank;
  }

  // PBH test at each eigenvalue.
  Eigen::MatrixXd AB(n, n + m);
  AB << Ah, Bh;
  const double ab_norm = AB.size() > 0 ? Eigen::BDCSVD<Eigen::MatrixXd>(AB).singularValues()(0) : 0.0;
  const double a_norm = n > 0 ? Eigen::BDCSVD<Eigen::MatrixXd>(Ah).singularValues()(0) : 0.0;
  report.stability_tolerance = stability_rel_tol * a_norm;
  const Eigen::VectorXcd eigenvalues = Eigen::EigenSolver<Eigen::MatrixXd>(Ah, false).eigenvalues();

  report.controllable = true;
  report.stabilizable = true;
  for (Eigen::Index k = 0; k < n; ++k) {
    const std::complex<double> lambda = eigenvalues(k);
    const PbhEigenvalueTest t = pbh_test(Ah, Bh, lambda, ab_norm, pbh_tol);
    if (!t.controllable) {
      report.controllable = false;
      report.uncontrollable_eigenvalues.push_back(lambda);
      if (!(lambda.real() < -report.stability_tolerance)) report.stabilizable = false;
    }
    report.pbh.push_back(t);
  }
  return report;
}

}  // namespace

Eigen::MatrixXd ctrb(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  if (A.rows() != A.cols()) {
    throw std::invalid_argument(fmt::format("ctrb: A must be square, got {}×{}", A.rows(), A.cols()));
  }
  if (B.rows() != A.rows()) {
    throw std::invalid_argument(
        fmt::format("ctrb: B has {} rows but A is {}×{}; B must have one row per state", B.rows(), A.rows(), A.cols()));
  }
  const Eigen::Index n = A.rows();
  const Eigen::Index m = B.cols();
  Eigen::MatrixXd C(n, n * m);
  if (n == 0 || m == 0) return C;
  C.leftCols(m) = B;
  for (Eigen::Index k = 1; k < n; ++k) C.middleCols(k * m, m) = A * C.middleCols((k - 1) * m, m);
  return C;
}

Eigen::MatrixXd obsv(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C) {
  if (A.rows() != A.cols()) {
    throw std::invalid_argument(fmt::format("obsv: A must be square, got {}×{}", A.rows(), A.cols()));
  }
  if (C.cols() != A.rows()) {
    throw std::invalid_argument(fmt::format("obsv: C has {} columns but A is {}×{}; C must have one column per state",
                                            C.cols(), A.rows(), A.cols()));
  }
  return ctrb(A.transpose(), C.transpose()).transpose();
}

ControllabilityReport analyze_controllability(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                              const Eigen::VectorXd& state_scale, const Eigen::VectorXd& input_scale,
                                              double pbh_relative_tolerance, double rank_relative_tolerance,
                                              double stability_relative_tolerance, ControllabilityTest test) {
  constexpr const char* fn = "analyze_controllability";
  if (A.rows() != A.cols() || A.rows() == 0) {
    throw std::invalid_argument(fmt::format("{}: A must be square and non-empty, got {}×{}", fn, A.rows(), A.cols()));
  }
  if (B.rows() != A.rows()) {
    throw std::invalid_argument(fmt::format("{}: B has {} rows but A is {}×{}; B must have one row per state", fn,
                                            B.rows(), A.rows(), A.cols()));
  }
  if (B.cols() == 0) throw std::invalid_argument(fmt::format("{}: B has no columns; give at least one input", fn));
  require_finite(A, "A", fn);
  require_finite(B, "B", fn);
  require_positive_tolerance(pbh_relative_tolerance, "pbh_relative_tolerance", fn);
  require_positive_tolerance(rank_relative_tolerance, "rank_relative_tolerance", fn);
  require_positive_tolerance(stability_relative_tolerance, "stability_relative_tolerance", fn);
  const Eigen::VectorXd sx = checked_scale(state_scale, A.rows(), "state_scale", "state", fn);
  const Eigen::VectorXd su = checked_scale(input_scale, B.cols(), "input_scale", "input", fn);

  const Eigen::MatrixXd Ah = sx.cwiseInverse().asDiagonal() * A * sx.asDiagonal();
  const Eigen::MatrixXd Bh = sx.cwiseInverse().asDiagonal() * B * su.asDiagonal();
  return analyze_scaled(Ah, Bh, pbh_relative_tolerance, rank_relative_tolerance, stability_relative_tolerance, test);
}

ObservabilityReport analyze_observability(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C,
                                          const Eigen::VectorXd& state_scale, const Eigen::VectorXd& output_scale,
                                          double pbh_relative_tolerance, double rank_relative_tolerance,
                                          double stability_relative_tolerance, ControllabilityTest test) {
  constexpr const char* fn = "analyze_observability";
  if (A.rows() != A.cols() || A.rows() == 0) {
    throw std::invalid_argument(fmt::format("{}: A must be square and non-empty, got {}×{}", fn, A.rows(), A.cols()));
  }
  if (C.cols() != A.rows()) {
    throw std::invalid_argument(fmt::format("{}: C has {} columns but A is {}×{}; C must have one column per state", fn,
                                            C.cols(), A.rows(), A.cols()));
  }
  if (C.rows() == 0) throw std::invalid_argument(fmt::format("{}: C has no rows; give at least one output", fn));
  require_finite(A, "A", fn);
  require_finite(C, "C", fn);
  require_positive_tolerance(pbh_relative_tolerance, "pbh_relative_tolerance", fn);
  require_positive_tolerance(rank_relative_tolerance, "rank_relative_tolerance", fn);
  require_positive_tolerance(stability_relative_tolerance, "stability_relative_tolerance", fn);
  const Eigen::VectorXd sx = checked_scale(state_scale, A.rows(), "state_scale", "state", fn);
  const Eigen::VectorXd sy = checked_scale(output_scale, C.rows(), "output_scale", "output", fn);

  // Duality: (Ĉ, Â) observable ⇔ (Âᵀ, Ĉᵀ) controllable, with Â = S_x⁻¹ A S_x and Ĉ = S_y⁻¹ C S_x.
  const Eigen::MatrixXd Ah = sx.cwiseInverse().asDiagonal() * A * sx.asDiagonal();
  const Eigen::MatrixXd Ch = sy.cwiseInverse().asDiagonal() * C * sx.asDiagonal();
  const ControllabilityReport dual = analyze_scaled(Ah.transpose(), Ch.transpose(), pbh_relative_tolerance,
                                                    rank_relative_tolerance, stability_relative_tolerance, test);
  ObservabilityReport report;
  report.test = dual.test;
  report.state_dimension = dual.state_dimension;
  report.rank = dual.rank;
  report.singular_values = dual.singular_values;
  report.rank_relative_tolerance = dual.rank_relative_tolerance;
  report.pbh = dual.pbh;
  report.unobservable_eigenvalues = dual.uncontrollable_eigenvalues;
  report.observable = dual.controllable;
  report.detectable = dual.stabilizable;
  report.pbh_relative_tolerance = dual.pbh_relative_tolerance;
  report.stability_tolerance = dual.stability_tolerance;
  return report;
}

const char* to_string(ControllabilityTest test) {
  switch (test) {
    case ControllabilityTest::kEveryEigenvalue:
      return "every_eigenvalue";
    case ControllabilityTest::kStaircase:
      return "staircase";
    case ControllabilityTest::kAutomatic:
      return "automatic";
  }
  return "unknown";
}

}  // namespace emff::linear
