#include "reproduction_closed_loop.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "emff/io/atomic_file.hpp"
#include "emff/io/simulation_output.hpp"
#include "emff/sim/stability_boundary.hpp"

namespace emff::io::detail {

namespace {

constexpr const char* kRunsSection = "Closed-loop runs";
constexpr const char* kBoundarySection = "Stability boundary";

/// "converged", "diverged at 89.2 s in alpha3_dot", "settled on an unstable equilibrium (alpha1 beta1 ...)".
std::string verdict_text(const json& run) {
  const std::string outcome = run["outcome"];
  if (outcome == "diverged") {
    return fmt::format("diverged at {:.4g} s in {}", run["diverged_at_s"].get<double>(),
                       run["first_failing_dof"].get<std::string>());
  }
  if (outcome == "unstable_equilibrium") return "settled on an unstable equilibrium";
  return outcome;
}

/// The runs[] entry of one design, offset and start, if it was run.
const json* find_run(const json& runs, const std::string& level, double offset, const std::string& start) {
  for (const auto& r : runs) {
    if (r["cost_level"] == level && r["offset_percent"].get<double>() == offset && r["start"] == start) return &r;
  }
  return nullptr;
}

/// The design the paper's own figures most resemble (its 10 % peaks), or the scenario's default when absent.
std::string paper_level(const ClosedLoopReproduction& r) {
  return r.designs.count("reasonable") ? "reasonable" : r.scenario.default_cost_level;
}

bool is_yaw_failure(const std::string& dof) { return dof.rfind("alpha3", 0) == 0 || dof.rfind("beta3", 0) == 0; }

}  // namespace

sim::InitialDeviation report_attitude_error() {
  sim::InitialDeviation d;
  d.values(model::kAlpha1) = 0.01;
  d.values(model::kBeta2) = -0.01;
  return d;
}

json reproduce_runs(const ClosedLoopReproduction& r) {
  json runs = json::array();
  const double r0 = r.scenario.parameters.radius_m;
  const sim::InitialDeviation attitude = report_attitude_error();
  for (const auto& [level, design] : r.designs) {
    const sim::ClosedLoop loop(r.model, design.lqr.K, r.base.limits);
    for (double offset : r.scenario.offsets_percent) {
      for (const std::string start : {"radial", "attitude"}) {
        sim::SimulationOptions o = r.base;
        o.initial = sim::InitialDeviation::radial(offset / 100.0 * r0);
        if (start == "attitude") o.initial.values += attitude.values;
        const sim::SimulationResult result = sim::simulate_closed_loop(loop, r.linearization, o);
        const std::string name = fmt::format("data/simulation_{}_{:g}pct{}.csv", level, offset,
                                             start == "attitude" ? "_attitude" : "");
        write_file_atomically(r.staging / name, simulation_csv(result));
        json s = simulation_summary_json(result, level);
        s["csv"] = name;
        s["offset_percent"] = offset;
        s["start"] = start;
        runs.push_back(s);
      }
    }
  }

  // The paper's claims of Sec. V, for its own design and for every level (the paper does not say which it used).
  const std::string level = paper_level(r);
  if (const json* r10 = find_run(runs, level, 10.0, "radial")) {
    r.comparisons.push_back(claim("run10_converges", kRunsSection, fmt::format("10 % (0.75 m) run converges ({})", level),
                                  "converges (Fig. 6)", verdict_text(*r10), (*r10)["converged"].get<bool>()));
    const double peak_mu = (*r10)["peak_dipole_Am2"];
    r.comparisons.push_back({"run10_peak_dipole", kRunsSection, fmt::format("peak |dipole|, 10 % run ({})", level),
                             "A·m²", "~1e5 (Sec. V, Fig. 7)", 1e5, peak_mu, std::nullopt,
                             std::abs(std::log10(peak_mu / 1e5)) < 0.5 ? "pass" : "differs",
                             "Order of magnitude: pass when within a factor √10 of 1e5. The peak is taken over the "
                             "dense output of every integrator step, not over output samples."});
    const double peak_T = (*r10)["peak_torque_Nm"];
    r.comparisons.push_back({"run10_peak_torque", kRunsSection,
                             fmt::format("peak |wheel torque|, 10 % run ({})", level), "N·m",
                             "~0.14 (Sec. V: wheels with ~140 mN·m exist)", 0.14, peak_T, std::nullopt,
                             std::abs(std::log10(peak_T / 0.14)) < 0.5 ? "pass" : "differs",
                             "Order of magnitude: the paper quotes the capability of existing wheels."});
  }
  if (const json* r35 = find_run(runs, level, 35.0, "radial")) {
    r.comparisons.push_back(claim(
        "run35_converges", kRunsSection, fmt::format("35 % (~2.6 m) run converges ({})", level), "converges (Fig. 8)",
        verdict_text(*r35), (*r35)["converged"].get<bool>(),
        "This design fails by a transient, not by its final equilibrium: the feedback lowers the radial dipoles "
        "toward zero as the craft fall back, with them the yaw authority of the transverse coils, and the expensive "
        "RW-3 torque cannot hold α3, β3 (docs/simulation.md). The boundary table gives every design's critical offset."));
  }
  if (const json* r40 = find_run(runs, level, 40.0, "radial")) {
    const bool fails = (*r40)["verdict_class"] == "fail";
    const std::string dof = (*r40)["first_failing_dof"].is_string() ? (*r40)["first_failing_dof"].get<std::string>() : "";
    r.comparisons.push_back(claim("run40_diverges", kRunsSection, fmt::format("40 % run goes unstable ({})", level),
                                  "unstable (Fig. 10)", verdict_text(*r40), fails));
    r.comparisons.push_back(claim("run40_failing_dof", kRunsSection, fmt::format("first failing DOF, 40 % run ({})", level),
                                  "Δα3 and Δβ3", dof.empty() ? json(nullptr) : json(dof), is_yaw_failure(dof),
                                  "A and B run away together; the bound crossed first is reported (a rate bound "
                                  "crosses before the angle's)."));
  }
  for (const auto& [name, design] : r.designs) {
    const json* a = find_run(runs, name, 10.0, "radial");
    const json* b = find_run(runs, name, 35.0, "radial");
    const json* c = find_run(runs, name, 40.0, "radial");
    if (!a || !b || !c) continue;
    const bool agrees = (*a)["verdict_class"] == "pass" && (*b)["verdict_class"] == "pass" &&
                        (*c)["verdict_class"] == "fail";
    r.comparisons.push_back(claim(fmt::format("sec5_verdicts_{}", name), kRunsSection,
                                  fmt::format("verdicts at 10 % / 35 % / 40 % (\"{}\", radial start)", name),
                                  "converges / converges / unstable (Figs. 6-11)",
                                  fmt::format("{} / {} / {}", verdict_text(*a), verdict_text(*b), verdict_text(*c)),
                                  agrees,
                                  "Every run starts with the seeded perturbation, and converged requires the "
                                  "equilibrium it ends on to be closed-loop stable (docs/simulation.md)."));
  }
  return runs;
}

json reproduce_boundaries(const ClosedLoopReproduction& r, double precision_percent) {
  json boundaries = json::object();
  for (const auto& [level, design] : r.designs) {
    const sim::ClosedLoop loop(r.model, design.lqr.K, r.base.limits);
    sim::BoundaryScanOptions scan;
    scan.precision_percent = precision_percent;
    const sim::BoundaryScan b = sim::scan_stability_boundary(loop, r.linearization, r.base, scan);
    boundaries[level] = boundary_json(b, level, r.base.perturbation);
    write_file_atomically(r.staging / "data" / fmt::format("boundary_{}.csv", level), boundary_csv(b));

    const bool in_bracket = b.critical_offset_percent && *b.critical_offset_percent >= 35.0 &&
                            *b.critical_offset_percent <= 40.0;
    std::string mechanism;
    if (!b.critical_offset_percent) {
      mechanism = fmt::format("Nothing fails outward up to {:g} %.", b.high_percent);
    } else {
      const sim::BoundaryTrial& f = *b.critical_failure;
      mechanism = f.verdict == sim::Verdict::kDiverged
                      ? fmt::format("From {:.3g} % the loop diverges (at {:.4g} s, first in {}).", f.offset_percent,
                                    *f.diverged_at_s, f.first_failing_dof)
                      : fmt::format("From {:.3g} % the loop {} ({}).", f.offset_percent, sim::to_string(f.verdict),
                                    f.unstable_mode_dofs.empty() ? f.solver_message : f.unstable_mode_dofs);
    }
    const auto& predicted = b.prediction.first_unstable_outward_percent;
    const std::string modes = b.prediction.at_first_unstable ? sim::unstable_dofs(*b.prediction.at_first_unstable) : "";
    mechanism += predicted
                     ? fmt::format(" The final RW-3 momentum (conservation) makes the equilibrium closed-loop unstable "
                                   "from {:.3g} % on, in {} (the out-of-plane stiffening is lost).",
                                   *predicted, modes)
                     : " The final equilibrium stays closed-loop stable over the whole range, so any failure is a "
                       "transient.";
    r.comparisons.push_back({fmt::format("boundary_{}", level), kBoundarySection,
                             fmt::format("critical radial offset (\"{}\")", level), "%",
                             "between 35 % (stable) and 40 % (unstable)", 37.5,
                             b.critical_offset_percent ? json(*b.critical_offset_percent) : json(nullptr), 2.5 / 37.5,
                             in_bracket ? "pass" : "differs", mechanism});
  }
  return boundaries;
}

json reproduce_stiffening(const ClosedLoopReproduction& r) {
  // The tilt start on the paper's model and on the same model with RW-3 lumped into the body (no stored momentum),
  // each with its own design at the paper's level, with the controller off (K = 0, u = u0) and on.
  const std::string level = paper_level(r);
  model::TwoCraftParameters lumped_parameters = r.scenario.parameters;
  lumped_parameters.wheel_stores_momentum = !r.scenario.parameters.wheel_stores_momentum;
  const model::TwoCraftModel lumped(lumped_parameters);
  const linear::Linearization lumped_lin = linear::linearize_about_steady_spin(lumped, 0.0);
  const control::SteadySpinLqr lumped_design = control::design_steady_spin_lqr(lumped_lin, r.scenario.lqr, level);
  struct Variant {
    const model::TwoCraftModel* model;
    const linear::Linearization* lin;
    const control::SteadySpinLqr* design;
  };
  const Variant variants[2] = {{&r.model, &r.linearization, &r.designs.at(level)},
                               {&lumped, &lumped_lin, &lumped_design}};
  json out = {{"level", level},
              {"initial_deviation", initial_deviation_to_json(report_attitude_error())},
              {"runs", json::array()}};
  for (const Variant& v : variants) {
    const bool stores = v.model->parameters().wheel_stores_momentum;
    const std::string label = stores ? "stored" : "lumped";
    const Eigen::VectorXcd open = Eigen::EigenSolver<Eigen::MatrixXd>(v.lin->A, false).eigenvalues();
    const Eigen::VectorXcd& closed = v.design->lqr.closed_loop_eigenvalues;
    Eigen::Index fastest_closed = 0;
    closed.imag().cwiseAbs().maxCoeff(&fastest_closed);
    for (const std::string loop_kind : {"open", "closed"}) {
      const bool feedback = loop_kind == "closed";
      const sim::ClosedLoop loop(*v.model, feedback ? sim::ClosedLoop::Gain(v.design->lqr.K) : sim::ClosedLoop::Gain::Zero(),
                                 r.base.limits);
      sim::SimulationOptions o = r.base;
      o.initial = report_attitude_error();
      o.horizon_s = feedback ? 600.0 : 7200.0;  // open loop: before the radial divergence (e-folding 1146 s) shows
      o.initial_output_interval_s = 0.05;       // 30 samples per nutation period
      o.initial_output_until_s = 60.0;
      o.output_interval_s = feedback ? 5.0 : 20.0;
      const sim::SimulationResult run = sim::simulate_closed_loop(loop, *v.lin, o);
      const std::string name = fmt::format("data/stiffening_{}_{}.csv", label, loop_kind);
      write_file_atomically(r.staging / name, simulation_csv(run));
      out["runs"].push_back({{"momentum", label},
                             {"loop", loop_kind},
                             {"csv", name},
                             // With K = 0 the loop is the unstable open loop: a verdict would say nothing.
                             {"outcome", feedback ? json(sim::to_string(run.outcome.verdict)) : json(nullptr)},
                             {"horizon_s", o.horizon_s},
                             {"peak_alpha1_rad", run.peaks.deviation[model::kAlpha1].value},
                             {"peak_beta2_rad", run.peaks.deviation[model::kBeta2].value},
                             {"fastest_open_loop_frequency_rad_s", open.imag().cwiseAbs().maxCoeff()},
                             {"fastest_closed_loop_eigenvalue",
                              {closed(fastest_closed).real(), std::abs(closed(fastest_closed).imag())}}});
    }
  }
  return out;
}

}  // namespace emff::io::detail
