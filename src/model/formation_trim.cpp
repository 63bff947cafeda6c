#include "emff/model/formation_trim.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <string>

#include "emff/physics/constants.hpp"
#include "emff/physics/dipole.hpp"

namespace emff::model {

namespace {

using physics::Vector3;

/// What a craft's wheels cannot balance: the directions (body axes) orthogonal to everything its wheels can do on
/// the steady spin (docs/n-craft-control.md §1). Its dipole torque minus the gyroscopic term ω × Jω must have no
/// component along them, rows of `directions_B`; `gyroscopic_B` is that term's component along them.
struct UnbalanceableTorque {
  Eigen::MatrixXd directions_B;  ///< k × 3, orthonormal rows (k = 0: the wheels balance any torque)
  Eigen::VectorXd gyroscopic_B;  ///< k: directions_B · (ω × J ω)
  Eigen::Matrix3d C_BG;          ///< G → body
};

/// The trim's equations in scaled units, x = μ/μ_s (3N):
/// - the forces of craft 1 … N − 1 (/F_s): the last craft's force is minus their sum for any dipoles (the pairwise
///   forces are equal and opposite);
/// - for each craft, its dipole torque along the directions its wheels cannot balance (/T_s), equal to the
///   gyroscopic term there. One of these is implied by the others when the forces hold (the internal torques and
///   the centripetal forces exert no net torque about the spin axis), which the rank-revealing solves absorb.
/// Without the torque rows any least-norm solution whose torques happen to cancel is exact, and a symmetric array's
/// do by symmetry; positions typed to six decimals break the symmetry at the 1e-9 level, and the torque rows then
/// choose, within the family of dipoles that meet the forces, those the wheels can hold.
class TrimEquations {
 public:
  TrimEquations(std::vector<Eigen::Vector3d> positions, const std::vector<Eigen::Vector3d>& required,
                std::vector<UnbalanceableTorque> torques, double force_scale, double dipole_scale)
      : positions_(std::move(positions)),
        torques_(std::move(torques)),
        force_scale_(force_scale),
        torque_scale_(force_scale * closest_distance(positions_)),
        dipole_scale_(dipole_scale) {
    const int n = craft();
    int rows = 3 * (n - 1);
    for (const auto& t : torques_) rows += static_cast<int>(t.directions_B.rows());
    target_.resize(rows);
    for (int i = 0; i + 1 < n; ++i) target_.segment<3>(3 * i) = required[static_cast<std::size_t>(i)] / force_scale_;
    int row = 3 * (n - 1);
    for (const auto& t : torques_) {
      target_.segment(row, t.gyroscopic_B.size()) = t.gyroscopic_B / torque_scale_;
      row += static_cast<int>(t.gyroscopic_B.size());
    }
    build_bilinear_terms();
  }

  [[nodiscard]] int craft() const { return static_cast<int>(positions_.size()); }
  [[nodiscard]] int unknowns() const { return 3 * craft(); }

  /// All N forces (N) for physical dipoles (G components).
  template <class S>
  [[nodiscard]] std::vector<Vector3<S>> forces_N(const std::vector<Vector3<S>>& dipoles) const {
    return summed_over_the_others<S>(dipoles, [](const Vector3<S>& a, const Vector3<S>& b, const Vector3<S>& r) {
      return physics::far_field_force<S>(a, b, r);
    });
  }

  /// All N dipole torques (N·m, G components).
  template <class S>
  [[nodiscard]] std::vector<Vector3<S>> torques_Nm(const std::vector<Vector3<S>>& dipoles) const {
    return summed_over_the_others<S>(dipoles, [](const Vector3<S>& a, const Vector3<S>& b, const Vector3<S>& r) {
      return physics::far_field_torque<S>(a, b, r);
    });
  }

  [[nodiscard]] std::vector<Eigen::Vector3d> dipoles_Am2(const Eigen::VectorXd& x) const {
    std::vector<Eigen::Vector3d> mu;
    for (int i = 0; i < craft(); ++i) mu.push_back(dipole_scale_ * x.segment<3>(3 * i));
    return mu;
  }

  /// x scaled by the s > 0 that best meets the equations along its ray: they are homogeneous quadratic, c(s x) =
  /// s² v(x) − target, so s² = ⟨v, target⟩ / |v|² (x unchanged when that is not positive). A start of the right
  /// pattern (a regular polygon's circulating coils) then starts on the solution, not a factor away from it.
  [[nodiscard]] Eigen::VectorXd fitted_to_the_equations(const Eigen::VectorXd& x) const {
    const Eigen::VectorXd v = residual(x) + target_;
    const double squared = v.dot(target_) / std::max(v.squaredNorm(), std::numeric_limits<double>::min());
    return squared > 0 ? Eigen::VectorXd(std::sqrt(squared) * x) : x;
  }

  /// c(x): the scaled force errors of craft 1 … N − 1, then each craft's unbalanceable torque error.
  [[nodiscard]] Eigen::VectorXd residual(const Eigen::VectorXd& x) const {
    return scaled_values<double>(dipoles_Am2(x)) - target_;
  }

  /// ∂c/∂x at x: each term x_iᵀ M x_j of row r adds M x_j to the row's craft-i columns and Mᵀ x_i to its craft-j
  /// columns. O(N²), where differentiating the N² pairwise laws in 3N directions would be O(N³).
  [[nodiscard]] Eigen::MatrixXd jacobian(const Eigen::VectorXd& x) const {
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(target_.size(), unknowns());
    for (const BilinearTerm& t : terms_) {
      J.block<1, 3>(t.row, 3 * t.i) += (t.M * x.segment<3>(3 * t.j)).transpose();
      J.block<1, 3>(t.row, 3 * t.j) += x.segment<3>(3 * t.i).transpose() * t.M;
    }
    return J;
  }

  /// Σ_k λ_k ∇²c_k (c is quadratic, so this does not depend on x): each term adds λ_r M to block (i, j) and its
  /// transpose to block (j, i).
  [[nodiscard]] Eigen::MatrixXd constraint_hessian(const Eigen::VectorXd& lambda) const {
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(unknowns(), unknowns());
    for (const BilinearTerm& t : terms_) {
      H.block<3, 3>(3 * t.i, 3 * t.j) += lambda(t.row) * t.M;
      H.block<3, 3>(3 * t.j, 3 * t.i) += lambda(t.row) * t.M.transpose();
    }
    return H;
  }

 private:
  /// On each craft i, Σ_{j≠i} law(μ_i, μ_j, ρ_i − ρ_j): a far-field force or torque from every other craft.
  template <class S, class Law>
  [[nodiscard]] std::vector<Vector3<S>> summed_over_the_others(const std::vector<Vector3<S>>& dipoles, Law law) const {
    std::vector<Vector3<S>> out(dipoles.size(), Vector3<S>::Zero());
    for (std::size_t i = 0; i < dipoles.size(); ++i) {
      for (std::size_t j = 0; j < dipoles.size(); ++j) {
        if (i == j) continue;
        out[i] += law(dipoles[i], dipoles[j], Vector3<S>((positions_[i] - positions_[j]).cast<S>()));
      }
    }
    return out;
  }

  static double closest_distance(const std::vector<Eigen::Vector3d>& positions) {
    double closest = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < positions.size(); ++i) {
      for (std::size_t j = 0; j < i; ++j) closest = std::min(closest, (positions[i] - positions[j]).norm());
    }
    return closest;
  }

  /// The scaled forces and unbalanceable torques, in the order of target_.
  template <class S>
  [[nodiscard]] Eigen::Matrix<S, Eigen::Dynamic, 1> scaled_values(const std::vector<Vector3<S>>& dipoles) const {
    Eigen::Matrix<S, Eigen::Dynamic, 1> c(target_.size());
    const auto f = forces_N<S>(dipoles);
    for (int i = 0; i + 1 < craft(); ++i) c.template segment<3>(3 * i) = f[static_cast<std::size_t>(i)] / force_scale_;
    int row = 3 * (craft() - 1);
    bool any = false;
    for (const auto& t : torques_) any = any || t.directions_B.rows() > 0;
    if (!any) return c;
    const auto torque = torques_Nm<S>(dipoles);
    for (std::size_t i = 0; i < torques_.size(); ++i) {
      const auto& t = torques_[i];
      if (t.directions_B.rows() == 0) continue;
      const Vector3<S> body = t.C_BG.cast<S>() * torque[i];
      c.segment(row, t.directions_B.rows()) = t.directions_B.cast<S>() * body / S(torque_scale_);
      row += static_cast<int>(t.directions_B.rows());
    }
    return c;
  }

  /// Row r of c is Σ x_iᵀ M x_j over its terms: the far-field force and torque are bilinear in the two dipoles
  /// (Eqs. 1-2 of docs/n-craft-model.md), so M(k, l) is the law at the unit dipoles e_k, e_l, in scaled units.
  struct BilinearTerm {
    int row, i, j;
    Eigen::Matrix3d M;
  };

  template <class Law>
  static std::array<Eigen::Matrix3d, 3> law_tensor(Law law, const Eigen::Vector3d& r) {
    std::array<Eigen::Matrix3d, 3> out;
    for (int k = 0; k < 3; ++k) {
      for (int l = 0; l < 3; ++l) {
        const Eigen::Vector3d v = law(Eigen::Vector3d::Unit(k), Eigen::Vector3d::Unit(l), r);
        for (int c = 0; c < 3; ++c) out[static_cast<std::size_t>(c)](k, l) = v(c);
      }
    }
    return out;
  }

  void build_bilinear_terms() {
    const int n = craft();
    const double force_factor = dipole_scale_ * dipole_scale_ / force_scale_;
    const double torque_factor = dipole_scale_ * dipole_scale_ / torque_scale_;
    int torque_row = 3 * (n - 1);
    std::vector<int> first_torque_row(static_cast<std::size_t>(n));
    for (std::size_t i = 0; i < torques_.size(); ++i) {
      first_torque_row[i] = torque_row;
      torque_row += static_cast<int>(torques_[i].directions_B.rows());
    }
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        if (i == j) continue;
        const Eigen::Vector3d r = positions_[static_cast<std::size_t>(i)] - positions_[static_cast<std::size_t>(j)];
        if (i + 1 < n) {
          const auto F = law_tensor([](const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& d) { return physics::far_field_force<double>(a, b, d); },
                                    r);
          for (int c = 0; c < 3; ++c)
            terms_.push_back({3 * i + c, i, j, force_factor * F[static_cast<std::size_t>(c)]});
        }
        if (static_cast<std::size_t>(i) < torques_.size() &&
            torques_[static_cast<std::size_t>(i)].directions_B.rows()) {
          const UnbalanceableTorque& t = torques_[static_cast<std::size_t>(i)];
          const auto T = law_tensor([](const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& d) { return physics::far_field_torque<double>(a, b, d); },
                                    r);
          const Eigen::MatrixXd P = t.directions_B * t.C_BG;  // G components → the unbalanceable directions
          for (Eigen::Index q = 0; q < P.rows(); ++q) {
            Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
            for (int c = 0; c < 3; ++c) M += P(q, c) * T[static_cast<std::size_t>(c)];
            terms_.push_back(
                {first_torque_row[static_cast<std::size_t>(i)] + static_cast<int>(q), i, j, torque_factor * M});
          }
        }
      }
    }
  }

  std::vector<Eigen::Vector3d> positions_;
  std::vector<UnbalanceableTorque> torques_;
  double force_scale_, torque_scale_, dipole_scale_;
  Eigen::VectorXd target_;
  std::vector<BilinearTerm> terms_;
};

constexpr double kFeasibleTolerance = 1e-13;    // scaled force error
constexpr double kStationaryTolerance = 1e-10;  // scaled gradient of the Lagrangian

/// Gauss–Newton with minimum-norm steps toward c(x) = 0, with backtracking on |c|. Returns false if it stalls.
bool restore_feasibility(const TrimEquations& eq, Eigen::VectorXd& x, int max_iterations) {
  Eigen::VectorXd c = eq.residual(x);
  for (int it = 0; it < max_iterations; ++it) {
    if (c.lpNorm<Eigen::Infinity>() <= kFeasibleTolerance) return true;
    const Eigen::MatrixXd J = eq.jacobian(x);
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(J);
    cod.setThreshold(1e-12);
    const Eigen::VectorXd step = cod.solve(c);
    double alpha = 1.0;
    bool improved = false;
    for (int halving = 0; halving < 30; ++halving, alpha *= 0.5) {
      const Eigen::VectorXd trial = x - alpha * step;
      const Eigen::VectorXd trial_c = eq.residual(trial);
      if (trial_c.norm() < c.norm()) {
        x = trial;
        c = trial_c;
        improved = true;
        break;
      }
    }
    if (!improved) return false;
  }
  return c.lpNorm<Eigen::Infinity>() <= kFeasibleTolerance;
}

struct LocalMinimum {
  bool found = false;
  Eigen::VectorXd x;
  double residual = std::numeric_limits<double>::infinity();  // scaled force error reached
};

/// Newton's method on the KKT conditions of min ½|x|² subject to c(x) = 0 (x + Jᵀλ = 0, c = 0), each step followed
/// by a return to the constraint set; a point counts as a minimum only if the Hessian of the Lagrangian, I + Σλ∇²c,
/// is positive definite on the constraints' tangent space.
LocalMinimum least_norm_from(const TrimEquations& eq, Eigen::VectorXd x) {
  LocalMinimum out;
  if (!restore_feasibility(eq, x, 200)) {
    out.residual = eq.residual(x).lpNorm<Eigen::Infinity>();
    return out;
  }
  const int n = eq.unknowns();
  constexpr int kPolishSteps = 3;
  int polish_steps = 0;
  for (int it = 0; it < 100; ++it) {
    const Eigen::MatrixXd J = eq.jacobian(x);
    const int m = static_cast<int>(J.rows());
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> jt(J.transpose());
    jt.setThreshold(1e-12);
    const Eigen::VectorXd lambda = jt.solve(Eigen::VectorXd(-x));  // least-squares multipliers
    const Eigen::VectorXd gradient = x + J.transpose() * lambda;
    const Eigen::MatrixXd W = Eigen::MatrixXd::Identity(n, n) + eq.constraint_hessian(lambda);
    const bool stationary =
        gradient.lpNorm<Eigen::Infinity>() <= kStationaryTolerance * std::max(1.0, x.lpNorm<Eigen::Infinity>());
    // Stationary: accept, after polishing. Directions that leave the forces unchanged can still turn the torques,
    // so the point is refined until the gradient stops falling (Newton's quadratic convergence: two or three steps),
    // leaving the torques at rounding level rather than at the stopping tolerance.
    if (stationary && polish_steps >= kPolishSteps) {
      // Second-order check on the tangent space of the constraints.
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeFullV);
      const int rank = static_cast<int>((svd.singularValues().array() > 1e-10 * svd.singularValues()(0)).count());
      const Eigen::MatrixXd Z = svd.matrixV().rightCols(n - rank);
      if (Z.cols() > 0) {
        const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> reduced(Z.transpose() * W * Z);
        if (!(reduced.eigenvalues().minCoeff() > 1e-9)) return out;  // a saddle or a maximum of the norm
      }
      out.found = true;
      out.x = x;
      out.residual = eq.residual(x).lpNorm<Eigen::Infinity>();
      return out;
    }
    Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(n + m, n + m);
    kkt.topLeftCorner(n, n) = W;
    kkt.topRightCorner(n, m) = J.transpose();
    kkt.bottomLeftCorner(m, n) = J;
    Eigen::VectorXd rhs(n + m);
    rhs << -gradient, -eq.residual(x);
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> solver(kkt);
    solver.setThreshold(1e-12);
    const Eigen::VectorXd step = solver.solve(rhs).head(n);
    // Take the longest step (halving) that, back on the constraints, lowers the norm or the stationarity error.
    bool moved = false;
    double alpha = 1.0;
    for (int halving = 0; halving < 20 && !moved; ++halving, alpha *= 0.5) {
      Eigen::VectorXd trial = x + alpha * step;
      if (!restore_feasibility(eq, trial, 20)) continue;
      const Eigen::MatrixXd Jt = eq.jacobian(trial);
      Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> jtt(Jt.transpose());
      jtt.setThreshold(1e-12);
      const Eigen::VectorXd trial_gradient = trial + Jt.transpose() * jtt.solve(Eigen::VectorXd(-trial));
      if (trial.squaredNorm() < x.squaredNorm() - 1e-15 * x.squaredNorm() || trial_gradient.norm() < gradient.norm()) {
        x = trial;
        moved = true;
      }
    }
    if (!moved) {
      if (!stationary) return out;
      polish_steps = kPolishSteps;  // no step improves a stationary point any more: it is polished
      --it;
      continue;
    }
    if (stationary) ++polish_steps;
  }
  return out;
}

/// A craft as the user named it ("east"), or "spacecraft 2" (1-based) when the request names none.
std::string craft_name(const FormationTrimRequest& request, std::size_t i) {
  return i < request.names.size() ? "\"" + request.names[i] + "\"" : fmt::format("{}", i + 1);
}

Eigen::Matrix3d dcm(const Eigen::Vector4d& q) { return dcm_from_quaternion<double>(q); }

Eigen::Vector4d quaternion_product(const Eigen::Vector4d& a, const Eigen::Vector4d& b) {
  return {a(0) * b(0) - a(1) * b(1) - a(2) * b(2) - a(3) * b(3), a(0) * b(1) + a(1) * b(0) + a(2) * b(3) - a(3) * b(2),
          a(0) * b(2) - a(1) * b(3) + a(2) * b(0) + a(3) * b(1), a(0) * b(3) + a(1) * b(2) - a(2) * b(1) + a(3) * b(0)};
}

Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& w) {
  Eigen::Matrix3d W;
  W << 0, -w(2), w(1), w(2), 0, -w(0), -w(1), w(0), 0;
  return W;
}

/// The deterministic starts: all dipoles along G's x, along G's y, along each craft's radius, along its
/// tangent, and seeded random sets (24 for up to 8 craft, 4 beyond; scaled units).
std::vector<Eigen::VectorXd> starting_points(const std::vector<Eigen::Vector3d>& positions) {
  const int n = static_cast<int>(positions.size());
  std::vector<Eigen::VectorXd> starts;
  auto each = [&](auto direction_of) {
    Eigen::VectorXd x(3 * n);
    for (int i = 0; i < n; ++i) x.segment<3>(3 * i) = direction_of(i);
    starts.push_back(x);
  };
  each([](int) { return Eigen::Vector3d(1, 0, 0); });
  each([](int) { return Eigen::Vector3d(0, 1, 0); });
  auto radial = [&](int i) {
    Eigen::Vector3d r = positions[static_cast<std::size_t>(i)];
    r.z() = 0;
    return r.norm() > 1e-9 ? Eigen::Vector3d(r.normalized()) : Eigen::Vector3d(1, 0, 0);
  };
  each(radial);
  each([&](int i) { return Eigen::Vector3d(Eigen::Vector3d::UnitZ().cross(radial(i))); });
  // Seeded, and drawn from the engine's bits directly (the standard distributions' algorithms differ between
  // libraries): the same starts on every machine.
  std::mt19937_64 engine(20261215);
  auto uniform = [&] { return 2.0 * (static_cast<double>(engine() >> 11) * 0x1.0p-53) - 1.0; };
  // With the torque rows, four or more craft have isolated solutions (as many equations as unknowns, or more), which
  // a start must fall near: small arrays, whose starts are cheap, get more of them.
  const int random_sets = n <= 8 ? 24 : 4;
  for (int s = 0; s < random_sets; ++s) each([&](int) { return Eigen::Vector3d(uniform(), uniform(), uniform()); });
  return starts;
}

}  // namespace

Eigen::VectorXd FormationTrim::state_at(double time_s) const {
  Eigen::VectorXd x = state;
  const double angle = spin_rate_rad_s * time_s;
  const Eigen::Matrix3d R = physics::R3(angle);
  const Eigen::Vector4d turn(std::cos(0.5 * angle), 0, 0, std::sin(0.5 * angle));
  using L = CraftStateLayout;
  for (int i = 0; i * L::kSize < x.size(); ++i) {
    const int o = L::start(i);
    x.segment<3>(o + L::kPosition) = R * state.segment<3>(o + L::kPosition);
    x.segment<3>(o + L::kVelocity) = R * state.segment<3>(o + L::kVelocity);
    x.segment<4>(o + L::kQuaternion) = quaternion_product(turn, state.segment<4>(o + L::kQuaternion));
  }
  return x;
}

FormationTrim trim_formation(const FormationTrimRequest& request) {
  const std::size_t n = request.craft.size();
  const NCraftModel model(request.craft);  // validates the craft
  if (request.positions_m.size() != n) {
    throw std::invalid_argument(
        fmt::format("trim_formation: {} positions for {} craft", request.positions_m.size(), n));
  }
  if (!request.attitudes_GB.empty() && request.attitudes_GB.size() != n) {
    throw std::invalid_argument(
        fmt::format("trim_formation: {} attitudes for {} craft", request.attitudes_GB.size(), n));
  }
  const double spin = request.spin_rate_rad_s;
  if (!(std::isfinite(spin) && spin != 0.0))
    throw std::invalid_argument("trim_formation: the spin rate must be finite and nonzero");

  FormationTrim out;
  out.spin_rate_rad_s = spin;
  double total_mass = 0;
  Eigen::Vector3d first_moment = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    total_mass += request.craft[i].mass_kg;
    first_moment += request.craft[i].mass_kg * request.positions_m[i];
  }
  out.centre_of_mass_shift_m = first_moment / total_mass;
  double reach = 0, closest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    out.positions_m.push_back(request.positions_m[i] - out.centre_of_mass_shift_m);
    reach = std::max(reach, out.positions_m.back().norm());
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < i; ++j) closest = std::min(closest, (out.positions_m[i] - out.positions_m[j]).norm());
  }
  if (!(closest > 1e-6 * reach)) {
    throw std::invalid_argument(
        fmt::format("trim_formation: two craft are {:g} m apart (the array spans {:g} m)", closest, reach));
  }

  // The centripetal forces, and the scales: F_s the largest, μ_s the coaxial pair dipole that gives F_s at the
  // closest separation (F = 3μ0μ²/(2πd⁴)).
  const Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  double force_scale = 0;
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector3d in_plane = out.positions_m[i];
    in_plane.z() = 0;
    out.required_force_N.push_back(-request.craft[i].mass_kg * spin * spin * in_plane);
    force_scale = std::max(force_scale, out.required_force_N.back().norm());
  }
  // Each craft's attitude on the spin, and what its wheels can do there: on a storing axis k the wheel's momentum
  // h_k enters the Euler balance as ω × (h_k e_k), on a torque-source axis its motor torque as T_m,k e_k. The
  // directions no column reaches are the torques the dipoles must not exert (beyond the gyroscopic term).
  struct CraftOnSpin {
    Eigen::Vector4d q;
    Eigen::Matrix3d C_GB;
    Eigen::Vector3d omega, J;
    Eigen::Matrix3d M;  ///< columns: what wheel k contributes to the balance per unit of its unknown
  };
  std::vector<CraftOnSpin> on_spin;
  std::vector<UnbalanceableTorque> unbalanceable;
  for (std::size_t i = 0; i < n; ++i) {
    const FreeCraftParameters& p = request.craft[i];
    CraftOnSpin c;
    c.q = request.attitudes_GB.empty() ? Eigen::Vector4d(1, 0, 0, 0) : request.attitudes_GB[i].normalized();
    c.C_GB = dcm(c.q);
    c.omega = c.C_GB.transpose() * (spin * axis);
    c.J = Eigen::Vector3d(p.inertia_kg_m2[0], p.inertia_kg_m2[1], p.inertia_kg_m2[2]);
    for (int k = 0; k < 3; ++k) {
      c.M.col(k) = p.wheel_stores_momentum(k) ? Eigen::Vector3d(cross_matrix(c.omega) * Eigen::Vector3d::Unit(k))
                                              : Eigen::Vector3d::Unit(k);
    }
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(c.M, Eigen::ComputeFullU);
    const double largest = svd.singularValues()(0);
    const int rank = largest > 0 ? static_cast<int>((svd.singularValues().array() > 1e-10 * largest).count()) : 0;
    UnbalanceableTorque t;
    t.directions_B = svd.matrixU().rightCols(3 - rank).transpose();
    t.gyroscopic_B = t.directions_B * c.omega.cross(c.J.cwiseProduct(c.omega));
    t.C_BG = c.C_GB.transpose();
    unbalanceable.push_back(std::move(t));
    on_spin.push_back(c);
  }

  out.dipole_G_Am2.assign(n, Eigen::Vector3d::Zero());
  if (!request.dipoles_G_Am2.empty()) {
    if (request.dipoles_G_Am2.size() != n) {
      throw std::invalid_argument(
          fmt::format("trim_formation: {} given dipoles for {} craft", request.dipoles_G_Am2.size(), n));
    }
    out.dipole_G_Am2 = request.dipoles_G_Am2;
    out.dipole_choice = "given";
  } else if (force_scale > 0) {
    const double mu0 = physics::kVacuumPermeability_T_m_per_A;
    const double dipole_scale = std::sqrt(2.0 * std::numbers::pi * std::pow(closest, 4) * force_scale / (3.0 * mu0));
    const auto starts = starting_points(out.positions_m);
    out.starts = static_cast<int>(starts.size());
    struct Search {
      std::vector<LocalMinimum> minima;
      double best_residual = std::numeric_limits<double>::infinity();
    };
    auto search = [&](const TrimEquations& equations) {
      Search found;
      for (const auto& start : starts) {
        LocalMinimum local = least_norm_from(equations, equations.fitted_to_the_equations(start));
        found.best_residual = std::min(found.best_residual, local.residual);
        if (local.found) found.minima.push_back(std::move(local));
      }
      return found;
    };
    const TrimEquations with_torques(out.positions_m, out.required_force_N, unbalanceable, force_scale, dipole_scale);
    Search found = search(with_torques);
    const TrimEquations* solved = &with_torques;
    // No dipoles meet the forces with torques the wheels can balance: the forces alone, so that the balance below
    // names the craft whose torque is left over (or the forces' own failure is reported).
    const TrimEquations forces_only(out.positions_m, out.required_force_N, {}, force_scale, dipole_scale);
    if (found.minima.empty()) {
      found = search(forces_only);
      solved = &forces_only;
    }
    if (found.minima.empty()) {
      throw FormationTrimError(fmt::format(
          "no far-field dipoles hold this array at {:g} rad/s: from {} starts the smallest force error reached was "
          "{:.3g} of the largest centripetal force ({:.3g} N){}",
          spin, out.starts, found.best_residual, force_scale,
          found.best_residual < 1e-6 ? " (feasible points were found, but none is a least-norm minimum)" : ""));
    }
    // The least norm; among minima of the same norm (a symmetric array's mirror images: coils circulating one way
    // or the other) the one the earliest start reached, so that arrays that differ by rounding get the same image.
    double least = std::numeric_limits<double>::infinity();
    for (const auto& m : found.minima) least = std::min(least, m.x.norm());
    const auto best = std::find_if(found.minima.begin(), found.minima.end(),
                                   [&](const auto& m) { return m.x.norm() <= least * (1 + 1e-9); });
    out.starts_converged = static_cast<int>(found.minima.size());
    for (const auto& m : found.minima) {
      if (std::abs(m.x.norm() - best->x.norm()) <= 1e-6 * best->x.norm()) ++out.starts_at_minimum;
    }
    out.dipole_G_Am2 = solved->dipoles_Am2(best->x);
    std::vector<const LocalMinimum*> others;
    for (const auto& m : found.minima) {
      if (&m == &*best || std::abs(m.x.norm() - best->x.norm()) <= 1e-6 * best->x.norm()) continue;
      const bool seen = std::any_of(others.begin(), others.end(), [&](const LocalMinimum* o) {
        return std::abs(o->x.norm() - m.x.norm()) <= 1e-6 * m.x.norm();
      });
      if (!seen) others.push_back(&m);
    }
    std::sort(others.begin(), others.end(),
              [](const LocalMinimum* a, const LocalMinimum* b) { return a->x.norm() < b->x.norm(); });
    for (const LocalMinimum* o : others) out.other_minima_G_Am2.push_back(solved->dipoles_Am2(o->x));
    // Components below 1e-14 of the largest are the search's rounding residue (the pair's transverse components come
    // out at 1e-32 of its axial ones): set to zero, so that a symmetric array keeps its exact symmetry and the
    // blocks its linearization decouples (the centre of mass's Jordan blocks among them) stay exactly decoupled.
    double largest = 0.0;
    for (const auto& mu : out.dipole_G_Am2) largest = std::max(largest, mu.cwiseAbs().maxCoeff());
    for (auto& mu : out.dipole_G_Am2) {
      for (int a = 0; a < 3; ++a) {
        if (std::abs(mu(a)) < 1e-14 * largest) mu(a) = 0.0;
      }
    }
  }
  // The family's dimension about the dipoles chosen (searched or given): the null space of the scaled Jacobian of
  // the forces and the torques the wheels cannot balance (rank to 1e-9 of its largest singular value; the equations
  // are O(1) in these units, and their dependent rows, one torque row among them, fall to round-off).
  if (force_scale > 0) {
    const double mu0 = physics::kVacuumPermeability_T_m_per_A;
    const double dipole_scale = std::sqrt(2.0 * std::numbers::pi * std::pow(closest, 4) * force_scale / (3.0 * mu0));
    const TrimEquations family(out.positions_m, out.required_force_N, unbalanceable, force_scale, dipole_scale);
    Eigen::VectorXd x(3 * static_cast<Eigen::Index>(n));
    for (std::size_t i = 0; i < n; ++i)
      x.segment<3>(3 * static_cast<Eigen::Index>(i)) = out.dipole_G_Am2[i] / dipole_scale;
    const Eigen::VectorXd sv = Eigen::BDCSVD<Eigen::MatrixXd>(family.jacobian(x)).singularValues();
    const double top = sv.size() > 0 ? sv(0) : 0.0;
    const int rank = top > 0 ? static_cast<int>((sv.array() > 1e-9 * top).count()) : 0;
    out.family_dimension = family.unknowns() - rank;
  }
  const TrimEquations check_forces(out.positions_m, out.required_force_N, {}, std::max(force_scale, 1e-300), 1.0);
  const auto forces = check_forces.forces_N<double>(out.dipole_G_Am2);
  for (std::size_t i = 0; i < n; ++i) {
    out.force_residual = std::max(out.force_residual, (forces[i] - out.required_force_N[i]).norm());
    out.dipole_norm_Am2 += out.dipole_G_Am2[i].squaredNorm();
  }
  out.force_residual /= std::max(force_scale, std::numeric_limits<double>::min());
  if (!request.dipoles_G_Am2.empty() && !(out.force_residual <= 1e-9)) {
    throw FormationTrimError(fmt::format(
        "the given dipoles do not hold this array at {:g} rad/s: they leave a force error of {:.3g} of the largest "
        "centripetal force ({:.3g} N)",
        spin, out.force_residual, force_scale));
  }
  out.dipole_norm_Am2 = std::sqrt(out.dipole_norm_Am2);

  // Torques, and the wheels that hold every attitude fixed in G. The balance is judged against the gross dipole torque
  // Σ_j |μ_i| |B_j| (|B_j| ≤ 2 μ_vac |μ_j| / (4π d³)), the size of the terms that cancel in a net torque, or J Ω²
  // when larger: a rounding-level remainder of large torques is not an unbalanced torque.
  double torque_scale = 0;
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Vector3d torque = Eigen::Vector3d::Zero();
    double gross = 0;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const Eigen::Vector3d offset = out.positions_m[i] - out.positions_m[j];
      torque += physics::far_field_torque<double>(out.dipole_G_Am2[i], out.dipole_G_Am2[j], offset);
      gross += 2.0 * physics::kVacuumPermeability_T_m_per_A / (4.0 * std::numbers::pi) * out.dipole_G_Am2[i].norm() *
               out.dipole_G_Am2[j].norm() / std::pow(offset.norm(), 3);
    }
    out.torque_G_Nm.push_back(torque);
    const auto& J = request.craft[i].inertia_kg_m2;
    torque_scale = std::max({torque_scale, gross, spin * spin * std::max({J[0], J[1], J[2]})});
  }
  const int count = static_cast<int>(n);
  out.state.resize(kCraftStates * count);
  out.input.resize(kCraftInputs * count);
  for (std::size_t i = 0; i < n; ++i) {
    const FreeCraftParameters& p = request.craft[i];
    const Eigen::Vector4d& q = on_spin[i].q;
    const Eigen::Matrix3d& C_GB = on_spin[i].C_GB;
    const Eigen::Vector3d& omega = on_spin[i].omega;
    const Eigen::Vector3d& J = on_spin[i].J;
    const Eigen::Vector3d torque_B = C_GB.transpose() * out.torque_G_Nm[i];
    // Unknown k: the wheel momentum h_k on a storing axis, the motor torque on a torque-source axis.
    // Euler at rest in G: ω × (Jω + h) + T_m = T_B.
    const Eigen::Matrix3d& M = on_spin[i].M;
    const Eigen::Vector3d b = torque_B - omega.cross(J.cwiseProduct(omega));
    Eigen::CompleteOrthogonalDecomposition<Eigen::Matrix3d> cod(M);
    cod.setThreshold(1e-10);
    const Eigen::Vector3d particular = cod.solve(b);
    const double balance = (M * particular - b).norm() / torque_scale;
    if (!(balance <= 1e-9)) {
      // Count what the dipoles must meet: with more independent equations than dipole components, only an array
      // with symmetry has a trim, and a symmetric array typed to a few decimals leaves a torque at that level.
      int torque_rows = 0;
      for (const auto& t : unbalanceable) torque_rows += static_cast<int>(t.directions_B.rows());
      const int equations = 3 * (static_cast<int>(n) - 1) + std::max(torque_rows - 1, 0),
                unknowns = 3 * static_cast<int>(n);
      const std::string why =
          equations <= unknowns
              ? std::string()
              : fmt::format(
                    ". The dipoles must meet {} independent equations ({} forces, {} torques the wheels cannot "
                    "balance less one the others imply) with {} components, so a trim exists only at "
                    "special positions (a regular polygon's symmetry makes one){}",
                    equations, 3 * (static_cast<int>(n) - 1), torque_rows, unknowns,
                    balance <= 1e-6
                        ? fmt::format(": the torque left is {:.1e} of the gross dipole torque, the level of "
                                      "positions rounded near a symmetric array (type them to full "
                                      "precision, 17 significant digits)",
                                      balance)
                        : std::string(" (these are not near one)"));
      throw FormationTrimError(fmt::format(
          "spacecraft {} cannot hold its attitude on this spin: its wheels leave a torque of {:.3g} N·m unbalanced "
          "(the dipole torque is {:.3g} N·m in body axes [{:.3g}, {:.3g}, {:.3g}]), and no dipoles that hold the "
          "array's forces avoid it{}; give that axis a torque-source wheel (axial inertia 0) or another attitude",
          craft_name(request, i), balance * torque_scale, torque_B.norm(), torque_B(0), torque_B(1), torque_B(2), why));
    }
    // The free part: nearest the momentum rule's target on the storing axes.
    const Eigen::Vector3d orbital =
        p.mass_kg * out.positions_m[i].cross(Eigen::Vector3d(spin * axis).cross(out.positions_m[i]));
    Eigen::Vector3d target = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      if (request.wheel_momentum == WheelMomentumRule::kCancelOwnShare) {
        target(k) = -(J(k) * omega(k)) - (C_GB.transpose() * orbital)(k);
      } else {
        target(k) = p.wheel_axial_inertia_kg_m2[static_cast<std::size_t>(k)] * omega(k);
      }
    }
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullV);
    const int rank =
        static_cast<int>((svd.singularValues().array() > 1e-10 * std::max(svd.singularValues()(0), 1e-300)).count());
    Eigen::Vector3d v = particular;
    if (rank < 3) {
      const Eigen::MatrixXd Z = svd.matrixV().rightCols(3 - rank);
      Eigen::MatrixXd EZ = Eigen::MatrixXd::Zero(3, Z.cols());
      Eigen::Vector3d wanted = Eigen::Vector3d::Zero();
      for (int k = 0; k < 3; ++k) {
        if (!p.wheel_stores_momentum(k)) continue;
        EZ.row(k) = Z.row(k);
        wanted(k) = target(k) - particular(k);
      }
      v += Z * Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(EZ).solve(wanted);
    }
    out.torque_residual = std::max(out.torque_residual, (M * v - b).norm() / torque_scale);
    Eigen::Vector3d h = Eigen::Vector3d::Zero(), motor = Eigen::Vector3d::Zero(), wheel = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      if (p.wheel_stores_momentum(k)) {
        h(k) = v(k);
        wheel(k) = v(k) / p.wheel_axial_inertia_kg_m2[static_cast<std::size_t>(k)] - omega(k);
      } else {
        motor(k) = v(k);
      }
    }
    out.wheel_momentum_B_Nms.push_back(h);
    out.wheel_rate_rad_s.push_back(wheel);
    out.motor_torque_Nm.push_back(motor);
    out.dipole_B_Am2.push_back(C_GB.transpose() * out.dipole_G_Am2[i]);
    using L = CraftStateLayout;
    const int o = L::start(static_cast<int>(i));
    out.state.segment<3>(o + L::kPosition) = out.positions_m[i];
    out.state.segment<3>(o + L::kVelocity) = Eigen::Vector3d(spin * axis).cross(out.positions_m[i]);
    out.state.segment<4>(o + L::kQuaternion) = q;
    out.state.segment<3>(o + L::kBodyRate) = omega;
    out.state.segment<3>(o + L::kWheelRate) = wheel;
    const int u = CraftInputLayout::start(static_cast<int>(i));
    out.input.segment<3>(u + CraftInputLayout::kDipole) = out.dipole_B_Am2.back();
    out.input.segment<3>(u + CraftInputLayout::kMotorTorque) = motor;
  }
  out.total_angular_momentum_Nms = model.angular_momentum<double>(out.state);
  return out;
}

}  // namespace emff::model
