// `emff design` and `emff simulate` on a closed-loop formation scenario (a [spin] table; issue 14): the trim, the
// design with its mode accounting, and the nonlinear closed loop beside the linear one (docs/n-craft-control.md).
#include "formation_control_commands.hpp"

#include <fmt/format.h>

#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "emff/ensemble/parallel_for.hpp"
#include "emff/io/atomic_file.hpp"
#include "emff/io/formation_control_output.hpp"
#include "emff/io/output_manifest.hpp"
#include "emff/sim/cancellation.hpp"

namespace emff::cli {
namespace {

std::unique_ptr<sim::DesignedFormation> design_from(const io::FormationScenario& scenario, const std::string& cost) {
  if (!scenario.control) {
    throw std::invalid_argument(fmt::format(
        "{}: an open-loop formation has nothing to design; give it a [spin] table (the steady spin) and a [control] "
        "table (docs/n-craft-control.md)",
        scenario.source));
  }
  const std::string level = cost.empty() ? scenario.control->default_cost_level : cost;
  // The refusals name the file: which array could not be held or designed.
  try {
    return sim::design_formation(scenario.trim_request(), scenario.control->weights, level);
  } catch (const model::FormationTrimError& e) {
    throw model::FormationTrimError(fmt::format("{}: {}", scenario.source, e.what()));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{}: {}", scenario.source, e.what()));
  }
}

void refuse_paper_start_options(const RunOptions& o) {
  std::string refused;
  auto note = [&refused](bool present, const char* option) {
    if (present) refused += (refused.empty() ? "" : ", ") + std::string(option);
  };
  note(RunOptions::given(o.offset_given), "--offset");
  note(!o.initial.empty(), "--initial");
  note(!o.jacobian.empty(), "--jacobian");
  if (!refused.empty()) {
    throw std::invalid_argument(fmt::format(
        "{}: {} apply to the paper's closed loop; a formation's start is each craft's initial_* keys (use --set)",
        o.scenario.path, refused));
  }
  require_finite_options(o);
}

void print_design(const io::FormationScenario& scenario, const sim::DesignedFormation& f) {
  const model::FormationTrim& t = f.trim;
  fmt::print("emff design: {} — formation \"{}\", {} spacecraft, cost level \"{}\"\n\n", scenario.source, scenario.name,
             scenario.craft.size(), f.design.cost_level);
  fmt::print("Steady spin at {:.6g} rad/s (least-norm dipoles, {} of {} starts at the minimum)\n", t.spin_rate_rad_s,
             t.starts_at_minimum, t.starts);
  for (std::size_t i = 0; i < scenario.craft.size(); ++i) {
    fmt::print(
        "  {:<10} at ({:8.3f}, {:8.3f}, {:8.3f}) m  |μ| {:10.4e} A·m²  RW rates ({:.4g}, {:.4g}, {:.4g}) rad/s\n",
        scenario.craft[i].name, t.positions_m[i].x(), t.positions_m[i].y(), t.positions_m[i].z(),
        t.dipole_G_Am2[i].norm(), t.wheel_rate_rad_s[i].x(), t.wheel_rate_rad_s[i].y(), t.wheel_rate_rad_s[i].z());
  }
  fmt::print("  force residual {:.2e}, relative-equilibrium residual {:.2e}\n\n", t.force_residual,
             f.linearization.full.equilibrium_residual);
  const auto& lin = f.linearization;
  fmt::print(
      "Linearization: {} chart coordinates = {} designed + 6 centre of mass + {} wheel rates nothing depends on\n",
      f.chart.size(), lin.A.rows(), lin.dropped.size());
  fmt::print("  scaled PBH: {} ({} uncontrollable), Kalman rank {} of {}\n",
             lin.controllability.controllable ? "controllable" : "NOT controllable",
             lin.controllability.uncontrollable_eigenvalues.size(), lin.controllability.rank,
             lin.controllability.state_dimension);
  fmt::print("  Riccati relative residual {:.3e}, accounting error {:.2e}\n\n", f.design.lqr.relative_residual,
             f.design.accounting_error);
  const Eigen::VectorXcd& e = f.design.lqr.closed_loop_eigenvalues;
  double slowest = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < e.size(); ++i) slowest = std::max(slowest, e(i).real());
  fmt::print(
      "Closed loop: {} designed eigenvalues, slowest real part {:.4e} 1/s; the centre of mass keeps 0, 0, ±iΩ, "
      "±iΩ and each dropped wheel rate 0\n",
      e.size(), slowest);
}

}  // namespace

sim::FormationClosedLoopOptions formation_run_options(const RunOptions& o, const io::FormationScenario& scenario) {
  sim::FormationClosedLoopOptions options = scenario.control->closed_loop;
  if (o.horizon_s > 0) options.horizon_s = o.horizon_s;
  if (o.rtol > 0) options.integrator.relative_tolerance = o.rtol;
  if (o.method == "adams") options.integrator.method = sim::Method::kAdams;
  if (o.method == "bdf") options.integrator.method = sim::Method::kBdf;
  if (RunOptions::given(o.perturbation_given)) options.perturbation_size = o.perturbation;
  if (RunOptions::given(o.seed_given)) options.perturbation_seed = parse_seed(o.seed);
  if (options.output_interval_s > options.horizon_s) options.output_interval_s = options.horizon_s;
  apply_caps(o, options.integrator);
  return options;
}

std::unique_ptr<sim::DesignedFormation> design_formation_scenario_at(const io::FormationScenario& scenario,
                                                                     const std::string& cost) {
  return design_from(scenario, cost);
}

void boundary_formation_scenario(const RunOptions& o, const std::string& along, int threads) {
  refuse_paper_start_options(o);
  const io::FormationScenario scenario = io::load_formation_scenario(o.scenario.path, o.scenario.overrides());
  const auto f = design_from(scenario, o.cost);
  const sim::FormationClosedLoopOptions options = formation_run_options(o, scenario);
  sim::FormationBoundaryOptions scan;
  if (along == "start") {
    scan.direction = sim::FormationScanDirection::kScaledStart;
    scan.start = scenario.initial_deviation(f->chart);
    if (scan.start.isZero(0.0)) {
      throw std::invalid_argument(
          fmt::format("{}: --along start scales the scenario's start, and its initial_* keys "
                      "are all zero; give one, or scan --along expansion",
                      scenario.source));
    }
  }
  if (RunOptions::given(o.low_given)) scan.low_percent = o.low_percent;
  if (RunOptions::given(o.high_given)) scan.high_percent = o.high_percent;
  scan.grid_step_percent = o.step_percent;
  scan.precision_percent = o.precision_percent;
  scan.run_tasks = ensemble::task_runner(threads);
  sim::FormationBoundaryScan b;
  try {
    b = sim::scan_formation_boundary(f->loop(), options, scan);
  } catch (const std::invalid_argument& e) {
    // The library names bounds by craft number ("sc1.position"); say the scenario's names.
    std::string message = e.what();
    for (std::size_t i = scenario.craft.size(); i-- > 0;) {
      const std::string generic = fmt::format("sc{}.", i + 1);
      for (std::size_t at = message.find(generic); at != std::string::npos;
           at = message.find(generic, at + scenario.craft[i].name.size() + 1)) {
        message.replace(at, generic.size(), scenario.craft[i].name + ".");
      }
    }
    throw std::invalid_argument(fmt::format("{}: {}", scenario.source, message));
  }
  sim::throw_if_cancelled("before the output was written");
  if (o.json) {
    std::cout << io::formation_boundary_json(scenario, *f, options, b).dump(2) << "\n";
    return;
  }
  const bool expansion = b.direction == sim::FormationScanDirection::kExpansion;
  fmt::print("emff boundary: {} — formation \"{}\", {} spacecraft, cost \"{}\"\n", scenario.source, scenario.name,
             scenario.craft.size(), f->design.cost_level);
  fmt::print(
      "  start: {}, from {:g} % to {:g} % (the first divergence bound, {}, is at ±{:.4g} %); grid {:g} %, "
      "precision {:g} %, perturbation {:g} (seed {})\n",
      expansion ? "the array expanded about its centre of mass by p % of each craft's distance from it"
                : "p % of the scenario's start (its initial_* keys)",
      b.low_percent, b.high_percent, io::formation_bound_label(scenario, b.reach_bound), b.reach_percent,
      b.grid_step_percent, b.precision_percent, options.perturbation_size, options.perturbation_seed);
  auto describe = [&scenario](const sim::FormationBoundaryTrial& t) {
    if (t.verdict == sim::Verdict::kDiverged) {
      return fmt::format("diverged at t = {:.5g} s in {}", *t.diverged_at_s,
                         io::formation_bound_label(scenario, t.first_failing_dof));
    }
    if (t.verdict == sim::Verdict::kUnstableEquilibrium) {
      return fmt::format("ended where the loop is unstable (max Re λ {:.3e} 1/s)",
                         t.final_spectral_abscissa.value_or(0.0));
    }
    return std::string(sim::to_string(t.verdict));
  };
  print_verdict_changes(b.trials.size(), b.unresolved, b.transitions);
  if (b.critical_offset_percent) {
    fmt::print(
        "  critical offset: {:.3f} % (the smallest outward offset from which the loop fails; {} at {:.3f} %, "
        "fails at {:.3f} %: {})\n",
        *b.critical_offset_percent, sim::to_string(b.critical_bracket->below), b.critical_bracket->below_percent,
        b.critical_bracket->above_percent, describe(*b.critical_failure));
  } else if (b.fails_at_low_end) {
    fmt::print("  critical offset: at or below the lowest offset scanned, {:.3f} %, which already fails: {}\n",
               b.low_percent, describe(*b.critical_failure));
  } else {
    fmt::print("  critical offset: none — no outward offset up to {:.3f} % fails{}\n", b.high_percent,
               b.nothing_fails ? " (nothing fails anywhere in the range)" : "");
  }
  fmt::print("  wall time {:.3f} s\n", b.wall_time_s);
}

bool names_formation_scenario(const std::string& path) {
  try {
    return io::is_formation_scenario_text(io::read_scenario_text(path));
  } catch (const io::ScenarioError&) {
    return false;
  }
}

void design_formation_scenario(const ScenarioOption& option, const std::string& cost, bool json) {
  const io::FormationScenario scenario = io::load_formation_scenario(option.path, option.overrides());
  const auto f = design_from(scenario, cost);
  if (json) {
    std::cout << io::formation_design_to_json(scenario, *f).dump(2) << "\n";
  } else {
    print_design(scenario, *f);
  }
}

void simulate_formation_closed_loop_scenario(const RunOptions& o) {
  refuse_paper_start_options(o);
  const io::FormationScenario scenario = io::load_formation_scenario(o.scenario.path, o.scenario.overrides());
  const auto f = design_from(scenario, o.cost);
  sim::FormationClosedLoopOptions options = formation_run_options(o, scenario);
  options.initial_deviation = scenario.initial_deviation(f->chart);
  const sim::FormationClosedLoopResult r = sim::simulate_formation_closed_loop(f->loop(), options);

  const std::filesystem::path out(o.out);
  const std::string stem = fmt::format("{}_{}_closed_loop", scenario.name, f->design.cost_level);
  const std::filesystem::path csv = out / (stem + ".csv"), summary_path = out / (stem + "_summary.json");
  nlohmann::json summary = io::formation_closed_loop_summary_json(scenario, *f, r);
  summary["files"] = {{"csv", csv.string()}, {"summary", summary_path.string()}};
  const std::string csv_text = io::formation_closed_loop_csv(scenario, *f, r);
  summary["manifest"] = {{"csv", io::manifest_entry(csv.filename().string(), csv_text)}};
  sim::throw_if_cancelled("before the outputs were written");
  io::write_file_atomically(csv, csv_text);
  io::write_file_atomically(summary_path, summary.dump(2) + "\n");
  if (o.json) {
    std::cout << summary.dump(2) << "\n";
  } else {
    const sim::Outcome& v = r.outcome;
    fmt::print("emff simulate: {} — formation \"{}\", {} spacecraft, closed loop at cost \"{}\", horizon {:g} s\n",
               scenario.source, scenario.name, scenario.craft.size(), f->design.cost_level, options.horizon_s);
    fmt::print("  verdict: {}{}\n", sim::to_string(v.verdict),
               v.diverged_at_s ? fmt::format(" at t = {:.6g} s, first {}", *v.diverged_at_s, v.first_failing_dof) : "");
    fmt::print("  scaled deviation relative to the centre of mass: {:.3e} at the start, {:.3e} at the end\n",
               v.initial_scaled_deviation, v.final_scaled_deviation);
    if (!v.diverged_at_s && !v.solver_failed()) {
      fmt::print("  loop linearized at the final state: {} (max Re λ {:.3e} 1/s)\n",
                 r.final_equilibrium_stable ? "stable" : "not stable", r.final_spectral_abscissa);
    }
    fmt::print("  nonlinear minus linear: {:.3e} (scaled, largest over the run)\n", r.max_nonlinear_minus_linear);
    fmt::print("  angular momentum budget residual {:.2e} of {:.4g} N·m·s (torque-source impulse {:.3e})\n",
               r.momentum.residual_Nms, r.momentum.scale_Nms, r.momentum.external_impulse_Nms.norm());
    fmt::print("  CVODE: {} steps, {} RHS, {} Jacobians (exact), wall {:.3f} s\n", r.statistics.steps,
               r.statistics.rhs_evaluations, r.statistics.jacobian_evaluations, r.wall_time_s);
    fmt::print("  wrote {} and {}\n", csv.string(), summary_path.string());
  }
  if (r.outcome.solver_failed()) throw NumericalFailure(r.outcome.solver_message);
}

}  // namespace emff::cli
