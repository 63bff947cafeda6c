#include "emff/sim/designed_formation.hpp"

#include <fmt/format.h>

#include <Eigen/SVD>
#include <algorithm>
#include <complex>
#include <limits>

#include "emff/linear/modal_analysis.hpp"
#include "emff/physics/dipole.hpp"
#include "emff/sim/cancellation.hpp"

namespace emff::sim {

std::vector<control::CraftActuatorMaxima> actuator_maxima(const ActuatorLimits& limits, std::size_t craft_count) {
  std::vector<control::CraftActuatorMaxima> out(craft_count);
  for (std::size_t i = 0; i < craft_count; ++i) {
    for (int k = 0; k < 3; ++k) {
      out[i].dipole_Am2[static_cast<std::size_t>(k)] = limits.dipole(static_cast<int>(i), k);
      out[i].motor_torque_Nm[static_cast<std::size_t>(k)] = limits.torque(static_cast<int>(i), k);
    }
  }
  return out;
}

namespace {

/// The weakest scaled PBH margin over the modes that need control (Re λ ≥ 0, to the report's stability margin): 0
/// when one of them is unreachable, +∞ when none needs control.
double weakest_needed_margin(const linear::FormationLinearization& lin) {
  // Every eigenvalue's margin is needed here: where the staircase decided (a large array), test them all, at the
  // cost the staircase saves everywhere else (the choice is asked for by name).
  const linear::ControllabilityReport c =
      lin.controllability.test == linear::ControllabilityTest::kEveryEigenvalue
          ? lin.controllability
          : linear::analyze_controllability(lin.A, lin.B, lin.reduced_scale, lin.input_scale, 1e-10, 1e-10, 1e-8,
                                            linear::ControllabilityTest::kEveryEigenvalue);
  double weakest = std::numeric_limits<double>::infinity();
  for (const linear::PbhEigenvalueTest& p : c.pbh) {
    if (p.eigenvalue.real() < -c.stability_tolerance) continue;
    weakest = std::min(weakest, p.controllable ? p.relative_margin : 0.0);
  }
  return weakest;
}

struct Linearized {
  model::FormationTrim trim;
  model::RotatingFrameChart chart;
  linear::FormationLinearization lin;
};

Linearized linearize(const model::NCraftModel& model, model::FormationTrim trim) {
  throw_if_cancelled("before a formation's linearization");
  model::RotatingFrameChart chart = linear::formation_chart(model, trim);
  linear::FormationLinearization lin =
      linear::linearize_formation(chart, trim.input, linear::formation_input_scale(model, trim));
  return {std::move(trim), std::move(chart), std::move(lin)};
}

/// The least-norm trim, or with TrimChoice::kMostControllable the local minimum of the search whose linearization
/// reaches its weakest needed mode best; the trim's dipole_choice says which, and why.
Linearized chosen_trim(const model::NCraftModel& model, const model::FormationTrimRequest& request) {
  Linearized best = linearize(model, model::trim_formation(request));
  if (request.choice == model::TrimChoice::kLeastNorm || best.trim.other_minima_G_Am2.empty()) return best;
  const double least_norm_margin = weakest_needed_margin(best.lin);
  double best_margin = least_norm_margin;
  std::size_t tried = 1;
  const std::vector<std::vector<Eigen::Vector3d>> others = best.trim.other_minima_G_Am2;
  for (const auto& dipoles : others) {
    model::FormationTrimRequest fixed = request;
    fixed.dipoles_G_Am2 = dipoles;
    try {
      Linearized candidate = linearize(model, model::trim_formation(fixed));
      ++tried;
      const double margin = weakest_needed_margin(candidate.lin);
      if (margin > best_margin) {
        best_margin = margin;
        candidate.trim.other_minima_G_Am2 = others;
        best = std::move(candidate);
      }
    } catch (const model::FormationTrimError&) {
      // a minimum of the forces whose torques the wheels cannot hold: not a candidate
    }
  }
  best.trim.dipole_choice = fmt::format(
      "most controllable of {} local minima (weakest PBH margin of the modes that need control {:.3g}; "
      "the least-norm trim's {:.3g}; dipole norm {:.6g} A·m²)",
      tried, best_margin, least_norm_margin, best.trim.dipole_norm_Am2);
  return best;
}

/// "p1.drho_z" for the chart's "sc1.drho_z", with the request's names (unchanged without them).
std::string named(const std::string& generic, const std::vector<std::string>& names) {
  const std::size_t dot = generic.find('.');
  if (generic.rfind("sc", 0) != 0 || dot == std::string::npos) return generic;
  const std::size_t index = static_cast<std::size_t>(std::stoul(generic.substr(2, dot - 2))) - 1;
  return index < names.size() ? names[index] + generic.substr(dot) : generic;
}

/// With every trim dipole in the spin plane, the out-of-plane motions no coil can force: the patterns v of craft
/// z-motions with Σ_i v_i ∂F_z,i/∂μ_z,j = 0 for every j, beside the centre of mass's (uniform) one, which Newton's
/// third law always gives (docs/n-craft-control.md §5: a tilt forces z only through the same coefficients). Each is
/// said as its signs by craft; empty when the coils reach every pattern.
std::string unforced_out_of_plane_patterns(const model::FormationTrimRequest& request,
                                           const model::FormationTrim& trim) {
  const auto n = static_cast<Eigen::Index>(trim.dipole_G_Am2.size());
  // ∂F_z,i/∂μ_z,j: the far-field force is bilinear, so each coefficient is the law at a unit z dipole.
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n, n);
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      if (i == j) continue;
      const auto a = static_cast<std::size_t>(i), b = static_cast<std::size_t>(j);
      const Eigen::Vector3d r = trim.positions_m[a] - trim.positions_m[b];
      K(i, j) = physics::far_field_force<double>(trim.dipole_G_Am2[a], z, r).z();
      K(i, i) += physics::far_field_force<double>(z, trim.dipole_G_Am2[b], r).z();
    }
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(K.transpose(), Eigen::ComputeFullU);
  const double top = svd.singularValues()(0);
  if (!(top > 0)) return {};
  // The left null space, without the centre of mass's pattern, as an orthonormal basis.
  const Eigen::VectorXd uniform = Eigen::VectorXd::Ones(n).normalized();
  const Eigen::Index nullity = (svd.singularValues().array() <= 1e-9 * top).count();
  if (nullity == 0) return {};
  Eigen::MatrixXd null = svd.matrixU().rightCols(nullity);
  null -= uniform * (uniform.transpose() * null);
  const Eigen::JacobiSVD<Eigen::MatrixXd> basis(null, Eigen::ComputeThinU);
  std::string out;
  for (Eigen::Index k = 0; k < basis.singularValues().size(); ++k) {
    if (basis.singularValues()(k) < 1e-6) continue;
    Eigen::VectorXd v = basis.matrixU().col(k);
    Eigen::Index largest = 0;
    v.cwiseAbs().maxCoeff(&largest);
    v /= v(largest);  // its largest entry (the first of equals) +1
    std::string pattern;
    for (Eigen::Index i = 0; i < n; ++i) {
      pattern +=
          fmt::format("{}{} {:+.2g}", pattern.empty() ? "" : ", ",
                      static_cast<std::size_t>(i) < request.names.size() ? request.names[static_cast<std::size_t>(i)]
                                                                         : fmt::format("sc{}", i + 1),
                      std::abs(v(i)) < 1e-9 ? 0.0 : v(i));
    }
    out += fmt::format("{}({})", out.empty() ? "" : " and ", pattern);
  }
  return out;
}

/// Why the linearization is not stabilizable, in the scenario's terms: each unreachable mode's frequency (also as a
/// multiple of the spin) and shape by craft and DOF, the causes checked, and what else to try.
std::string unreachable_modes(const model::FormationTrimRequest& request, const Linearized& l) {
  std::vector<std::string> names;
  for (const std::string& n : l.lin.reduced_names) names.push_back(named(n, request.names));
  const linear::ModalAnalysis modes = linear::analyze_state_modes(l.lin.A, names, l.lin.reduced_scale);
  const double spin = std::abs(l.trim.spin_rate_rad_s);
  std::string text;
  bool out_of_plane = false;
  for (const std::complex<double>& lambda : l.lin.controllability.uncontrollable_eigenvalues) {
    if (lambda.imag() < 0) continue;  // the conjugate says the same
    const auto nearest = std::min_element(modes.modes.begin(), modes.modes.end(), [&](const auto& a, const auto& b) {
      return std::abs(a.eigenvalue - lambda) < std::abs(b.eigenvalue - lambda);
    });
    std::string shape;
    for (const linear::Participation& p : nearest->dominant) {
      shape += fmt::format("{}{} {:.0f} %", shape.empty() ? "" : ", ", p.dof, 100 * p.share);
      out_of_plane =
          out_of_plane || p.dof.find("drho_z") != std::string::npos || p.dof.find("drho_dot_z") != std::string::npos;
    }
    text += fmt::format("{}{:.4g}{}{:.4g}i 1/s ({:.4g} Ω): {}", text.empty() ? "" : "; ", lambda.real(),
                        lambda.imag() == 0 ? "" : " ±", std::abs(lambda.imag()), std::abs(lambda.imag()) / spin, shape);
  }
  // The causes checked, each said as found.
  std::vector<std::string> checked;
  double largest = 0.0;
  bool planar_dipoles = true;
  for (const auto& mu : l.trim.dipole_G_Am2) {
    largest = std::max(largest, mu.norm());
  }
  for (std::size_t i = 0; i < l.trim.dipole_G_Am2.size(); ++i) {
    const Eigen::Vector3d& mu = l.trim.dipole_G_Am2[i];
    if (mu.norm() < 1e-9 * largest) {
      checked.push_back(fmt::format("craft {} has no trim dipole, so its coils exert no force to first order",
                                    named(fmt::format("sc{}.", i + 1), request.names)));
    }
    planar_dipoles = planar_dipoles && std::abs(mu.z()) <= 1e-12 * largest;
  }
  if (planar_dipoles && out_of_plane) {
    const std::string unforced = unforced_out_of_plane_patterns(request, l.trim);
    std::string cause =
        "every trim dipole lies in the spin plane (the trim is symmetric about it), so the out-of-plane motion this "
        "mode is made of is reached only through the coils' out-of-plane components";
    if (!unforced.empty()) {
      cause += fmt::format(
          ", and those force no craft across the plane along the pattern of z-motions {} (for coils circulating on "
          "an even polygon the alternating one: docs/n-craft-control.md §5)",
          unforced);
    }
    checked.push_back(std::move(cause));
  }
  if (checked.empty()) checked.push_back("no craft without a trim dipole, and no symmetry of the kinds emff checks");
  std::string causes;
  for (const std::string& c : checked) causes += (causes.empty() ? "" : "; ") + c;
  const std::size_t others = l.trim.other_minima_G_Am2.size();
  const std::string other_trims =
      request.choice == model::TrimChoice::kMostControllable
          ? std::string("no local minimum the search found reaches it")
      : others > 0 ? fmt::format(
                         "[spin] trim = \"most_controllable\" tries the {} other local minim{} the search "
                         "found",
                         others, others == 1 ? "um" : "a")
                   : std::string("the search found no other local minimum of the dipoles to try");
  return fmt::format(
      "relative to the centre of mass the array is not stabilizable: no input reaches the mode{} at {}. Checked: {}. "
      "What could reach it: another trim ({}), a torque-source wheel on the axis the mode turns, or another spin "
      "axis or attitude",
      l.lin.controllability.uncontrollable_eigenvalues.size() > 2 ? "s" : "", text, causes, other_trims);
}

}  // namespace

std::unique_ptr<DesignedFormation> design_formation(const model::FormationTrimRequest& request,
                                                    const control::FormationLqrWeights& weights,
                                                    const std::string& cost_level, const ActuatorLimits& limits) {
  // A signal is honoured between the stages (the trim, each linearization, the Riccati solve): the longest stage
  // that cannot stop midway is the Riccati solve, about 17 s at 64 craft (docs/performance.md).
  model::NCraftModel model(request.craft);
  Linearized chosen = chosen_trim(model, request);
  if (!chosen.lin.controllability.stabilizable) throw std::invalid_argument(unreachable_modes(request, chosen));
  auto& [trim, chart, lin] = chosen;
  control::FormationLqrWeights complete =
      control::complete_weights(weights, trim, request.craft, actuator_maxima(limits, request.craft.size()));
  throw_if_cancelled("before the formation's Riccati solve");
  control::FormationLqr design = control::design_formation_lqr(lin, chart, complete, cost_level);
  throw_if_cancelled("after the formation's Riccati solve");
  return std::make_unique<DesignedFormation>(DesignedFormation{std::move(model), std::move(trim), std::move(chart),
                                                               std::move(lin), std::move(complete), std::move(design)});
}

}  // namespace emff::sim
