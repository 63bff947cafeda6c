#include "emff/linear/controllability.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>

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

// Core test on already-scaled matrices (Â, B̂); shared by the controllability and observability analyses.
ControllabilityReport analyze_scaled(const Eigen::MatrixXd& Ah, const Eigen::MatrixXd& Bh, double pbh_tol,
                                     double rank_tol, double stability_rel_tol) {
  const Eigen::Index n = Ah.rows();
  const Eigen::Index m = Bh.cols();
  ControllabilityReport report;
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
  Eigen::MatrixXcd M(n, n + m);
  for (Eigen::Index k = 0; k < n; ++k) {
    const std::complex<double> lambda = eigenvalues(k);
    M.leftCols(n) = Ah.cast<std::complex<double>>();
    M.leftCols(n).diagonal().array() -= lambda;
    M.rightCols(m) = Bh.cast<std::complex<double>>();
    const Eigen::BDCSVD<Eigen::MatrixXcd> svd(M);
    PbhEigenvalueTest test;
    test.eigenvalue = lambda;
    test.smallest_singular_value = svd.singularValues()(n - 1);
    test.relative_margin = ab_norm > 0.0 ? test.smallest_singular_value / ab_norm : 0.0;
    test.controllable = test.relative_margin > pbh_tol;
    if (!test.controllable) {
      report.controllable = false;
      report.uncontrollable_eigenvalues.push_back(lambda);
      if (!(lambda.real() < -report.stability_tolerance)) report.stabilizable = false;
    }
    report.pbh.push_back(test);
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
                                              double stability_relative_tolerance) {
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
  return analyze_scaled(Ah, Bh, pbh_relative_tolerance, rank_relative_tolerance, stability_relative_tolerance);
}

ObservabilityReport analyze_observability(const Eigen::MatrixXd& A, const Eigen::MatrixXd& C,
                                          const Eigen::VectorXd& state_scale, const Eigen::VectorXd& output_scale,
                                          double pbh_relative_tolerance, double rank_relative_tolerance,
                                          double stability_relative_tolerance) {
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
                                                    rank_relative_tolerance, stability_relative_tolerance);
  ObservabilityReport report;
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

}  // namespace emff::linear
