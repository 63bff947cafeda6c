#pragma once
/// LQR weights of the paper (Sec. IV.C, Tables 3-4) and the named cost levels "cheap", "reasonable", "expensive".
#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

namespace emff::control {

/// State weight Q (18×18, on [Δq̃; Δq̃̇], Eq. 77's R_x) and input weight R (12×12, Eq. 77's R_u) for the
/// "reasonable" level, and the factors applied to R for each named level.
struct LqrWeights {
  Eigen::MatrixXd state_weight;               ///< Q, symmetric positive semidefinite
  Eigen::MatrixXd input_weight;               ///< R at the "reasonable" level, symmetric positive definite
  std::map<std::string, double> cost_levels;  ///< level name → factor on R
};

/// Table 3 (diagonal Q: Δr 5, Δφ 45, Δψ 45, Δα1 5, Δα2 25, Δα3 8, Δβ1 5, Δβ2 25, Δβ3 8; rates 1e-2 except Δφ̇ 5),
/// Table 4 (diagonal R: μ_1 1e-10, μ_2 = μ_3 1e-12, T_m1 = T_m2 1e-4, T_m3 3), and the levels
/// cheap = reasonable/100, reasonable, expensive = reasonable × 100.
LqrWeights paper_lqr_weights();

/// Q and R of one level; throws std::invalid_argument naming the known levels if `level` is unknown.
std::pair<Eigen::MatrixXd, Eigen::MatrixXd> weights_at_level(const LqrWeights& weights, const std::string& level);

/// The level names in the paper's order (cheap, reasonable, expensive) followed by any others, sorted.
std::vector<std::string> level_names(const LqrWeights& weights);

}  // namespace emff::control
