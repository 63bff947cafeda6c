#pragma once
/// Forward-mode automatic-differentiation scalars used to differentiate the templated models exactly.
///
/// Fixed-size derivative vectors: no heap allocation per operation (Eigen's AutoDiffScalar with a fixed
/// Matrix<double, N, 1>).
#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

namespace emff::model {

/// Derivatives with respect to the 22 states of the two-craft model (Jacobians for implicit integration).
using AutoDiffState = Eigen::AutoDiffScalar<Eigen::Matrix<double, 22, 1>>;
/// Derivatives with respect to the 22 states and 12 inputs (linearization A, B in one pass).
using AutoDiffStateInput = Eigen::AutoDiffScalar<Eigen::Matrix<double, 34, 1>>;
/// One direction: a directional derivative. Time derivatives of conserved quantities along the flow, and the N-craft
/// Jacobians column by column (their size depends on N; Eigen's run-time-sized AutoDiff mishandles constants, whose
/// derivative vectors are empty, so it is not used).
using AutoDiffDirectional = Eigen::AutoDiffScalar<Eigen::Matrix<double, 1, 1>>;

}  // namespace emff::model
