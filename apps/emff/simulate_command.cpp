// `emff simulate` and `emff boundary`: closed-loop free responses and the stability boundary (paper Sec. V), and
// open-loop runs of N-spacecraft formation scenarios (a file with a [formation] table).
#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "commands.hpp"
#include "emff/control/steady_spin_lqr.hpp"
#include "emff/ensemble/parallel_for.hpp"
#include "emff/io/atomic_file.hpp"
#include "emff/io/formation_output.hpp"
#include "emff/io/formation_scenario.hpp"
#include "emff/io/output_manifest.hpp"
#include "emff/io/simulation_output.hpp"
#include "emff/linear/linearize.hpp"
#include "emff/model/two_craft_model.hpp"
#include "emff/sim/cancellation.hpp"
#include "emff/sim/closed_loop_simulation.hpp"
#include "emff/sim/formation_simulation.hpp"
#include "emff/sim/stability_boundary.hpp"
#include "formation_control_commands.hpp"
#include "run_options.hpp"

namespace emff::cli {
namespace {

/// Each limited actuator: its limit, peak demand, and how long (from when) the demand exceeded it; and the same for the
/// linear loop, which is never saturated.
void print_limit_use(const sim::SimulationResult& r) {
  for (const sim::LimitUse& u : r.limit_use) {
    const bool wheel = u.unit == "rad/s";
    const double to_shown = wheel ? 60.0 / (2.0 * std::numbers::pi) : 1.0;
    const char* unit = wheel ? "rpm" : u.unit.c_str();
    if (!u.first_beyond_s) {
      fmt::print("  {}: limit {:.4g} {}, peak demand {:.4g} {} at {:.1f} s, within the limit\n", u.actuator,
                 u.limit * to_shown, unit, u.peak_demand.value * to_shown, unit, u.peak_demand.time_s);
    } else {
      fmt::print("  {}: limit {:.4g} {}, peak demand {:.4g} {} at {:.1f} s; {} for {:.1f} s, first at {:.1f} s{}\n",
                 u.actuator, u.limit * to_shown, unit, u.peak_demand.value * to_shown, unit, u.peak_demand.time_s,
                 wheel ? "BEYOND THE SPEED LIMIT" : "SATURATED", u.time_beyond_s, *u.first_beyond_s,
                 wheel ? " (checked only: the plant does not cut the motor)" : "");
    }
  }
  for (const sim::LimitUse& u : r.linear_limit_use) {
    if (u.first_beyond_s) {
      fmt::print(
          "  linear loop (not saturated): {} demand beyond its limit for {:.1f} s from {:.1f} s (peak {:.4g} {})\n",
          u.actuator, u.time_beyond_s, *u.first_beyond_s, u.peak_demand.value, u.unit);
    }
  }
}

/// The name of a run's files: simulation_<cost>_<offset>pct for a radial start (the paper's), else the non-zero
/// deviations, e.g. simulation_reasonable_alpha1=0.05_r=0.75.
std::string run_stem(const std::string& level, const sim::InitialDeviation& d, double r0) {
  const bool radial_only = (d.values.array() != 0.0).count() == (d.values(model::kR) != 0.0 ? 1 : 0);
  if (radial_only) return fmt::format("simulation_{}_{:g}pct", level, 100.0 * d.values(model::kR) / r0);
  std::string tag;
  for (int i = 0; i < sim::kInitialDeviations; ++i) {
    if (d.values(i) != 0.0) {
      tag += fmt::format("_{}={:g}", sim::initial_deviation_names()[static_cast<std::size_t>(i)], d.values(i));
    }
  }
  return "simulation_" + level + tag;
}

/// Options of the paper's closed loop that mean nothing for an open-loop formation run are refused, not ignored.
void refuse_closed_loop_options(const RunOptions& o) {
  std::string given;
  auto note = [&given](bool present, const char* option) {
    if (present) given += (given.empty() ? "" : ", ") + std::string(option);
  };
  note(!o.cost.empty(), "--cost");
  note(RunOptions::given(o.offset_given), "--offset");
  note(!o.initial.empty(), "--initial");
  note(RunOptions::given(o.perturbation_given), "--perturbation");
  note(RunOptions::given(o.seed_given), "--seed");
  note(!o.jacobian.empty(), "--jacobian");
  if (!given.empty()) {
    throw std::invalid_argument(fmt::format(
        "{}: a formation scenario runs open loop with constant inputs; {} apply only to the paper's closed loop "
        "(allowed with a formation: --horizon, --rtol, --method, --max-steps, --max-wall-time, --out, --json)",
        o.scenario.path, given));
  }
}

void simulate_formation_scenario(const RunOptions& o) {
  refuse_closed_loop_options(o);
  require_finite_options(o);
  io::FormationScenario scenario = io::load_formation_scenario(o.scenario.path, o.scenario.overrides());
  if (o.horizon_s > 0) scenario.simulation.horizon_s = o.horizon_s;
  if (o.rtol > 0) scenario.simulation.integrator.relative_tolerance = o.rtol;
  if (o.method == "adams") scenario.simulation.integrator.method = sim::Method::kAdams;
  if (o.method == "bdf") scenario.simulation.integrator.method = sim::Method::kBdf;
  apply_caps(o, scenario.simulation.integrator);
  const model::NCraftModel model = scenario.model();
  const sim::FormationSimulationResult r =
      sim::simulate_formation(model, scenario.initial_state(), scenario.inputs(), scenario.simulation);

  const std::filesystem::path out(o.out);
  const std::filesystem::path states = out / (scenario.name + "_states.csv");
  const std::filesystem::path invariants = out / (scenario.name + "_invariants.csv");
  const std::filesystem::path summary_path = out / (scenario.name + "_summary.json");
  nlohmann::json summary = io::formation_summary_json(scenario, r);
  summary["files"] = {
      {"states_csv", states.string()}, {"invariants_csv", invariants.string()}, {"summary", summary_path.string()}};
  // The CSVs first, the summary with their manifest last: a run interrupted between them is detectable.
  const std::string states_text = io::formation_states_csv(scenario, r);
  const std::string invariants_text = io::formation_invariants_csv(scenario, r);
  summary["manifest"] = {{"states_csv", io::manifest_entry(states.filename().string(), states_text)},
                         {"invariants_csv", io::manifest_entry(invariants.filename().string(), invariants_text)}};
  sim::throw_if_cancelled("before the outputs were written");  // a signal after the run: nothing is written
  io::write_file_atomically(states, states_text);
  io::write_file_atomically(invariants, invariants_text);
  io::write_file_atomically(summary_path, summary.dump(2) + "\n");
  if (o.json) {
    std::cout << summary.dump(2) << "\n";
  } else {
    fmt::print("emff simulate: {} — formation \"{}\", {} spacecraft, open loop, horizon {:g} s, rtol {:g}\n",
               scenario.source, scenario.name, scenario.craft.size(), r.options.horizon_s,
               r.options.integrator.relative_tolerance);
    auto drift_line = [](const char* label, const sim::ConservationDrift& d, bool expected) {
      fmt::print("  {:<17} max change {:.3e} (scale {:.3e}, relative {:.2e}){}\n", label, d.max_change, d.scale,
                 d.relative, expected ? "" : " — not conserved with these motor torques");
    };
    drift_line("linear momentum:", r.linear_momentum_drift, r.expected.linear_momentum);
    drift_line("angular momentum:", r.angular_momentum_drift, r.expected.angular_momentum);
    drift_line("energy:", r.energy_drift, r.expected.energy);
    fmt::print("  max | |q| - 1 |:  {:.3e}\n", r.max_quaternion_norm_error);
    fmt::print("  CVODE: {} steps, {} RHS (+{} for Jacobians), {} Jacobians, {} error-test failures, wall {:.4f} s\n",
               r.statistics.steps, r.statistics.rhs_evaluations, r.statistics.rhs_evaluations_for_jacobian,
               r.statistics.jacobian_evaluations, r.statistics.error_test_failures, r.wall_time_s);
    if (r.close_approach) {
      fmt::print(
          "  close approach: {} and {} within {:g} m at t = {:.6g} s; the run stops there (the far-field model "
          "does not hold closer)\n",
          scenario.craft[static_cast<std::size_t>(r.close_approach->craft_a)].name,
          scenario.craft[static_cast<std::size_t>(r.close_approach->craft_b)].name, r.options.close_approach_m,
          r.close_approach->time_s);
    }
    if (r.solver_failed) fmt::print("  integrator failed at t = {:.6g} s: {}\n", r.final_time_s, r.solver_message);
    fmt::print("  wrote {}, {} and {}\n", states.string(), invariants.string(), summary_path.string());
  }
  if (r.solver_failed) {
    throw NumericalFailure(fmt::format("{}: integrator failed at t = {:.6g} s ({}): {}", scenario.source,
                                       r.final_time_s, r.solver_flag, r.solver_message));
  }
}

/// One line per verdict, for the text output.
std::string verdict_line(const sim::SimulationResult& r) {
  const sim::Outcome& o = r.outcome;
  switch (o.verdict) {
    case sim::Verdict::kConverged:
      return fmt::format("converged (final scaled deviation {:.2e}) on a closed-loop-stable equilibrium",
                         o.final_scaled_deviation);
    case sim::Verdict::kDiverged:
      return fmt::format("diverged at t = {:.6g} s, first in {}", *o.diverged_at_s, o.first_failing_dof);
    case sim::Verdict::kUnstableEquilibrium: {
      std::string dofs;
      for (const auto& m : r.final_equilibrium->unstable_modes) {
        std::string mode;
        for (const auto& p : m.dominant) mode += (mode.empty() ? "" : " ") + p.dof;
        dofs += fmt::format("{}λ = {:.3e}{:+.3e}i in {}", dofs.empty() ? "" : "; ", m.eigenvalue.real(),
                            m.eigenvalue.imag(), mode);
      }
      return fmt::format(
          "NOT converged: settled near an equilibrium whose closed loop is unstable ({}); final scaled "
          "deviation {:.2e}",
          dofs, o.final_scaled_deviation);
    }
    case sim::Verdict::kNotSettled:
      return fmt::format("did not settle within the horizon (final scaled deviation {:.2e}, equilibrium stable)",
                         o.final_scaled_deviation);
    case sim::Verdict::kStepLimit:
      return fmt::format("unresolved: the integrator hit its step limit ({})", o.solver_message);
    case sim::Verdict::kTimeLimit:
      return fmt::format("unresolved: the run hit its wall-time limit ({})", o.solver_message);
    case sim::Verdict::kSolverFailure:
      return fmt::format("integrator failed: {}", o.solver_message);
  }
  return "?";
}

}  // namespace

void register_simulate(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand("simulate",
                                     "Nonlinear and linear closed-loop free response from any initial deviation "
                                     "(paper Sec. V, Figs. 6-11); a formation scenario (a [formation] table) runs "
                                     "its closed loop when it has a [spin] table, open loop otherwise");
  add_common(cmd, *o);
  o->offset_given = cmd->add_option("--offset", o->offset_percent,
                                    "Initial radial offset in percent of r0, negative inward (default 10, or the "
                                    "scenario's [simulation.initial]); shortcut for --initial r=P/100*r0");
  cmd->add_option("--out", o->out, "Directory for the CSV time series and JSON summary (default out/simulate)");
  cmd->callback([o] {
    if (o->scenario.given() && names_formation_scenario(o->scenario.path)) {
      if (io::is_formation_control_scenario_text(io::read_scenario_text(o->scenario.path))) {
        simulate_formation_closed_loop_scenario(*o);
      } else {
        simulate_formation_scenario(*o);
      }
      return;
    }
    Prepared p = prepare(*o);
    const double r0 = p.scenario.parameters.radius_m;
    p.options.initial = command_line_initial(*o, r0).value_or(
        p.scenario.initial_deviation.value_or(sim::InitialDeviation::radial(0.10 * r0)));
    const sim::ClosedLoop loop(p.model, p.design.lqr.K, p.options.limits, p.options.near_field_coils);
    const sim::SimulationResult r = sim::simulate_closed_loop(loop, p.linearization, p.options);
    nlohmann::json summary = io::simulation_summary_json(r, p.level);
    summary["scenario"] = p.scenario.source;
    summary["radial_offset_percent"] = 100.0 * p.options.initial.values(model::kR) / r0;
    const std::string stem = run_stem(p.level, p.options.initial, r0);
    const std::filesystem::path csv = std::filesystem::path(o->out) / (stem + ".csv");
    const std::filesystem::path json = std::filesystem::path(o->out) / (stem + "_summary.json");
    summary["files"] = {{"csv", csv.string()}, {"summary", json.string()}};
    // The CSV first, the summary with its manifest last: a run interrupted between them is detectable.
    const std::string csv_text = io::simulation_csv(r);
    summary["manifest"] = {{"csv", io::manifest_entry(csv.filename().string(), csv_text)}};
    sim::throw_if_cancelled("before the outputs were written");  // a signal after the run: nothing is written
    io::write_file_atomically(csv, csv_text);
    io::write_file_atomically(json, summary.dump(2) + "\n");
    if (o->json) {
      std::cout << summary.dump(2) << "\n";
      if (r.outcome.solver_failed()) throw NumericalFailure(r.outcome.solver_message);
      return;
    }
    std::string start;
    for (int i = 0; i < sim::kInitialDeviations; ++i) {
      if (p.options.initial.values(i) != 0.0) {
        start += fmt::format("{}{} = {:g} {}", start.empty() ? "" : ", ",
                             sim::initial_deviation_names()[static_cast<std::size_t>(i)], p.options.initial.values(i),
                             sim::initial_deviation_unit(i));
      }
    }
    fmt::print("emff simulate: {} — cost \"{}\", start {}, horizon {:g} s\n", p.scenario.source, p.level,
               start.empty() ? "on the nominal" : start, p.options.horizon_s);
    fmt::print("  perturbation: size {:g} of each state's scale, seed {}{}\n", p.options.perturbation.size,
               p.options.perturbation.seed, p.options.perturbation.size == 0 ? " (off)" : "");
    fmt::print("  nonlinear closed loop: {}\n", verdict_line(r));
    if (r.wheel_momenta_Nms.cols() > 0) {
      fmt::print(
          "  RW-3 momenta h_A, h_B: {:.6g}, {:.6g} N·m·s at the start, {:.6g}, {:.6g} at the end; conservation "
          "predicts {:.6g}, {:.6g}\n",
          r.wheel_momenta_Nms(0, 0), r.wheel_momenta_Nms(1, 0), r.final_wheel_momenta_Nms(0),
          r.final_wheel_momenta_Nms(1), r.predicted_wheel_momenta.each_Nms(0), r.predicted_wheel_momenta.each_Nms(1));
    }
    fmt::print(
        "  angular momentum: start ({:.6g}, {:.6g}, {:.6g}), end ({:.6g}, {:.6g}, {:.6g}) N·m·s, RW-1/2 impulse "
        "{:.3e}; budget residual {:.2e} of {:.4g}\n",
        r.angular_momentum.initial_Nms(0), r.angular_momentum.initial_Nms(1), r.angular_momentum.initial_Nms(2),
        r.angular_momentum.final_Nms(0), r.angular_momentum.final_Nms(1), r.angular_momentum.final_Nms(2),
        r.angular_momentum.external_impulse_Nms.norm(), r.angular_momentum.residual_Nms, r.angular_momentum.scale_Nms);
    fmt::print("  predicted final equilibrium: closed loop {} (max Re λ {:.3e} 1/s)\n",
               r.predicted_equilibrium.stable ? "stable" : "UNSTABLE", r.predicted_equilibrium.max_real_part);
    fmt::print("  peak |dipole| {:.4e} A·m², peak |wheel torque| {:.4e} N·m (over every internal step)\n",
               r.peaks.max_dipole_Am2(), r.peaks.max_torque_Nm());
    if (p.options.near_field_coils) {
      fmt::print("  plant: near-field coils (R = {:g} m, {} quadrature nodes); the controller is the far field's\n",
                 p.options.near_field_coils->radius_m, p.options.near_field_coils->quadrature_nodes);
    }
    print_limit_use(r);
    fmt::print("  CVODE: {} steps, {} RHS, {} Jacobians, {} error-test failures, wall {:.4f} s\n", r.statistics.steps,
               r.statistics.rhs_evaluations, r.statistics.jacobian_evaluations, r.statistics.error_test_failures,
               r.wall_time_s);
    fmt::print("  wrote {} and {}\n", csv.string(), json.string());
    if (r.outcome.solver_failed()) throw NumericalFailure(r.outcome.solver_message);
  });
}

void register_boundary(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand("boundary",
                                     "Scan of the initial radial offset, inward to the collision bound and outward to "
                                     "the divergence bound, with every change of verdict bisected (paper Sec. V: 35 % "
                                     "converges, 40 % does not), beside the final-equilibrium prediction; on a "
                                     "closed-loop formation scenario, along the array's expansion or its own start "
                                     "(--along)");
  add_common(cmd, *o);
  cmd->add_option("--precision", o->precision_percent, "Width each transition is bisected to, percent of r0 (0.5)")
      ->check(CLI::Range(1e-6, 50.0));
  cmd->add_option("--step", o->step_percent, "Spacing of the first scan, percent of r0 (default 2.5)")
      ->check(CLI::Range(1e-3, 100.0));
  o->low_given = cmd->add_option("--low", o->low_percent,
                                 "Lowest offset, percent (default: just above the collision bound, -89.5)");
  o->high_given = cmd->add_option("--high", o->high_percent,
                                  "Highest offset, percent (default: just below the divergence bound, 89.5)");
  auto threads = std::make_shared<int>(0);
  cmd->add_option("--threads", *threads,
                  "Threads of the scan's trials: the grid, then each round of bisection (default 0: all cores); the "
                  "result does not depend on it")
      ->check(CLI::Range(0, 4096));
  auto along = std::make_shared<std::string>();
  cmd->add_option("--along", *along,
                  "Formation scenarios: the family of starts scanned, 'expansion' (the array expanded about its centre "
                  "of mass by p %; for the pair, the paper's Δr) or 'start' (p % of the scenario's own start)")
      ->check(CLI::IsMember({"expansion", "start"}));
  cmd->callback([o, along, threads] {
    if (RunOptions::given(o->offset_given)) throw std::invalid_argument("boundary scans the offset: give --low/--high");
    if (names_formation_scenario(o->scenario.path)) {
      boundary_formation_scenario(*o, along->empty() ? "expansion" : *along, *threads);
      return;
    }
    if (!along->empty()) {
      throw std::invalid_argument(
          fmt::format("--along is for formation scenarios; {} scans the paper's radial offset", o->scenario.path));
    }
    Prepared p = prepare(*o);
    const double r0 = p.scenario.parameters.radius_m;
    if (auto initial = command_line_initial(*o, r0)) {
      if (initial->values(model::kR) != 0.0) {
        throw std::invalid_argument("boundary scans Δr itself: --initial may set the other deviations only");
      }
      p.options.initial = *initial;
    }
    sim::BoundaryScanOptions scan;
    if (RunOptions::given(o->low_given)) {
      require_finite(o->low_percent, "--low");
      scan.low_percent = o->low_percent;
    }
    if (RunOptions::given(o->high_given)) {
      require_finite(o->high_percent, "--high");
      scan.high_percent = o->high_percent;
    }
    scan.grid_step_percent = o->step_percent;
    scan.precision_percent = o->precision_percent;
    scan.run_tasks = ensemble::task_runner(*threads);
    const sim::ClosedLoop loop(p.model, p.design.lqr.K, p.options.limits, p.options.near_field_coils);
    const sim::BoundaryScan b = sim::scan_stability_boundary(loop, p.linearization, p.options, scan);
    nlohmann::json j = io::boundary_json(b, p.level, p.options.perturbation);
    j["scenario"] = p.scenario.source;
    if (o->json) {
      std::cout << j.dump(2) << "\n";
      return;
    }
    fmt::print(
        "emff boundary: {} — cost \"{}\", offsets {:g} % to {:g} % of r0, grid {:g} %, precision {:g} %, "
        "perturbation {:g} (seed {})\n",
        p.scenario.source, p.level, b.low_percent, b.high_percent, b.grid_step_percent, b.precision_percent,
        p.options.perturbation.size, p.options.perturbation.seed);
    auto describe = [](const sim::BoundaryTrial& t) {
      switch (t.verdict) {
        case sim::Verdict::kDiverged:
          return fmt::format("diverged at t = {:.5g} s in {}", *t.diverged_at_s, t.first_failing_dof);
        case sim::Verdict::kUnstableEquilibrium:
          return fmt::format("settled on an unstable equilibrium (h = {:.3g} N·m·s; unstable in {})",
                             t.final_wheel_momenta_Nms(0), t.unstable_mode_dofs);
        default:
          return std::string(sim::to_string(t.verdict));
      }
    };
    print_verdict_changes(b.trials.size(), b.unresolved, b.transitions);
    if (b.critical_offset_percent) {
      fmt::print(
          "  critical offset: {:.3f} % of r0 (the smallest outward offset from which the loop fails; {} at "
          "{:.3f} %, fails at {:.3f} %: {})\n",
          *b.critical_offset_percent, sim::to_string(b.critical_bracket->below), b.critical_bracket->below_percent,
          b.critical_bracket->above_percent, describe(*b.critical_failure));
    } else if (b.fails_at_low_end) {
      fmt::print(
          "  critical offset: at or below the lowest offset scanned, {:.3f} %, which already fails: {}; scan "
          "from 0 (--low 0) to bracket it\n",
          b.low_percent, describe(*b.critical_failure));
    } else {
      fmt::print("  critical offset: none — no outward offset up to {:.3f} % fails{}\n", b.high_percent,
                 b.nothing_fails ? " (nothing fails anywhere in the range)" : "");
    }
    const sim::StableOffsetPrediction& pr = b.prediction;
    std::string intervals;
    for (const auto& i : pr.stable)
      intervals += fmt::format("{}[{:.2f}, {:.2f}] %", intervals.empty() ? "" : ", ", i.from_percent, i.to_percent);
    fmt::print("  predicted (final equilibrium closed-loop stable): {}\n", intervals.empty() ? "nowhere" : intervals);
    if (pr.first_unstable_outward_percent) {
      fmt::print("    first predicted failure outward: {:.2f} %\n", *pr.first_unstable_outward_percent);
    }
    fmt::print("  wall time {:.3f} s\n", b.wall_time_s);
  });
}

}  // namespace emff::cli
