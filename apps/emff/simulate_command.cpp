// `emff simulate` and `emff boundary`: closed-loop free responses and the stability boundary (paper Sec. V) of either
// kind of scenario, and open-loop runs of N-spacecraft formation scenarios (a [formation] table without [spin]).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <numbers>
#include <stdexcept>

#include "command_options.hpp"
#include "commands.hpp"
#include "emff/ensemble/parallel_for.hpp"
#include "emff/io/atomic_file.hpp"
#include "emff/io/boundary_output.hpp"
#include "emff/io/formation_output.hpp"
#include "emff/io/output_manifest.hpp"
#include "emff/io/run_output.hpp"
#include "emff/sim/boundary_scan.hpp"
#include "emff/sim/cancellation.hpp"
#include "emff/sim/closed_loop_run.hpp"
#include "emff/sim/formation_simulation.hpp"
#include "emff/sim/initial_deviation.hpp"

namespace emff::cli {
namespace {

/// Each limited actuator: its limit, peak demand, and how long (from when) the demand exceeded it; and the same for the
/// linear loop, which is never saturated.
void print_limit_use(const sim::RunResult& r) {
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

/// The name of a run's files. The pair: simulation_<cost>_<offset>pct for a radial start (the paper's), else the
/// non-zero start coordinates, e.g. simulation_reasonable_alpha1=0.05_r=0.75. A formation: <name>_<cost>_closed_loop.
std::string run_stem(const ensemble::ClosedLoopCase& c, const Eigen::VectorXd& start) {
  if (c.scenario.is_formation()) return fmt::format("{}_{}_closed_loop", c.scenario.name(), c.level);
  const double r0 = c.pair->linearization.trim.radius_m;
  const bool radial_only = (start.array() != 0.0).count() == (start(model::kR) != 0.0 ? 1 : 0);
  if (radial_only) return fmt::format("simulation_{}_{:g}pct", c.level, 100.0 * start(model::kR) / r0);
  std::string tag;
  for (int i = 0; i < sim::kInitialDeviations; ++i) {
    if (start(i) != 0.0)
      tag += fmt::format("_{}={:g}", sim::initial_deviation_names()[static_cast<std::size_t>(i)], start(i));
  }
  return "simulation_" + c.level + tag;
}

/// "scenarios/x.toml — formation "x", 3 spacecraft" or the pair's source alone.
std::string scenario_label(const io::Scenario& s) {
  if (s.is_pair()) return s.common().source;
  return fmt::format("{} — formation \"{}\", {} spacecraft", s.common().source, s.name(), s.craft_names().size());
}

/// One line per verdict, for the text output.
std::string verdict_line(const sim::RunResult& r, bool plant_differs_from_design) {
  const sim::Outcome& o = r.outcome;
  switch (o.verdict) {
    case sim::Verdict::kConverged:
      if (plant_differs_from_design) {
        // Its spacecraft or coils are not the design's: it came to rest at an offset of its own.
        return fmt::format(
            "converged: at rest on a closed-loop-stable equilibrium offset from the design's (final scaled deviation "
            "{:.2e}, its final error: the spacecraft or coils are not the ones the law was designed for)",
            o.final_scaled_deviation);
      }
      return fmt::format("converged (final scaled deviation {:.2e}) on a closed-loop-stable equilibrium",
                         o.final_scaled_deviation);
    case sim::Verdict::kDiverged:
      return fmt::format("diverged at t = {:.6g} s ({})", *o.diverged_at_s, o.cause->detail);
    case sim::Verdict::kLimitExceeded:
      return fmt::format("failed at t = {:.6g} s: {}", *o.diverged_at_s, o.cause->detail);
    case sim::Verdict::kUnstableEquilibrium: {
      std::string dofs;
      for (const auto& m : r.final_equilibrium->unstable_modes) {
        std::string mode;
        for (const auto& p : m.dominant) mode += (mode.empty() ? "" : " ") + p.dof;
        dofs += fmt::format("{}λ = {:.3e}{:+.3e}i in {}", dofs.empty() ? "" : "; ", m.eigenvalue.real(),
                            m.eigenvalue.imag(), mode);
      }
      return fmt::format(
          "NOT converged: settled near an equilibrium whose closed loop is unstable ({}); final scaled deviation "
          "{:.2e}",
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

void print_run(const ensemble::ClosedLoopCase& c, const sim::RunResult& r) {
  const sim::ClosedLoopPlant& plant = *c.plant;
  std::string start;
  for (int i = 0; i < plant.start_size(); ++i) {
    if (r.options.start.size() && r.options.start(i) != 0.0) {
      start += fmt::format("{}{} = {:g}", start.empty() ? "" : ", ", plant.start_names()[static_cast<std::size_t>(i)],
                           r.options.start(i));
    }
  }
  fmt::print("emff simulate: {} — cost \"{}\", start {}, horizon {:g} s\n", scenario_label(c.scenario), c.level,
             start.empty() ? "on the nominal" : start, r.options.horizon_s);
  fmt::print("  perturbation: size {:g} of each start coordinate's scale, seed {}{}\n", r.options.perturbation.size,
             r.options.perturbation.seed, r.options.perturbation.size == 0 ? " (off)" : "");
  fmt::print("  nonlinear closed loop: {}\n", verdict_line(r, plant.plant_differs_from_design()));
  fmt::print("  scaled deviation: {:.3e} at the start, {:.3e} at the end; {}\n", r.outcome.initial_scaled_deviation,
             r.outcome.final_scaled_deviation,
             r.outcome.settling_time_s ? fmt::format("settled ({:g} % of the start) at {:.1f} s",
                                                     100 * r.options.settling_fraction, *r.outcome.settling_time_s)
                                       : std::string("not settled"));
  const auto& wheels = plant.wheel_channels();
  for (std::size_t k = 0; k < wheels.size() && r.wheel_momenta_Nms.cols() > 0; ++k) {
    const auto i = static_cast<Eigen::Index>(k);
    fmt::print("  {} momentum: {:.6g} N·m·s at the start, {:.6g} at the end{}\n", wheels[k].label,
               r.wheel_momenta_Nms(i, 0), r.final_wheel_momenta_Nms(i),
               r.predicted ? fmt::format("; conservation predicts {:.6g}", r.predicted->wheel_momenta_Nms(i)) : "");
  }
  const sim::AngularMomentumBudget& H = r.angular_momentum;
  fmt::print(
      "  angular momentum: start ({:.6g}, {:.6g}, {:.6g}), end ({:.6g}, {:.6g}, {:.6g}) N·m·s, external impulse "
      "{:.3e}; budget residual {:.2e} of {:.4g}\n",
      H.initial_Nms(0), H.initial_Nms(1), H.initial_Nms(2), H.final_Nms(0), H.final_Nms(1), H.final_Nms(2),
      H.external_impulse_Nms.norm(), H.residual_Nms, H.scale_Nms);
  if (r.linear_momentum) {
    fmt::print("  linear momentum: changed by {:.2e} of {:.4g} N·s\n", r.linear_momentum->change_Ns,
               r.linear_momentum->scale_Ns);
  }
  if (r.predicted) {
    fmt::print("  predicted final equilibrium: closed loop {} (max Re λ {:.3e} 1/s)\n",
               r.predicted->equilibrium.stable ? "stable" : "UNSTABLE", r.predicted->equilibrium.max_real_part);
  }
  if (r.final_equilibrium) {
    fmt::print("  loop at the equilibrium the run ended on: {} (max Re λ {:.3e} 1/s)\n",
               r.final_equilibrium->stable ? "stable" : "NOT stable", r.final_equilibrium->max_real_part);
  }
  if (r.linear_deviation.cols() > 0) {
    const double until_s = r.times_s.empty() ? 0.0 : r.times_s.back();
    const bool ended_early = until_s < r.options.horizon_s * (1 - 1e-12);
    fmt::print("  nonlinear minus linear: {:.3e} (scaled, largest over the output times{})\n",
               r.max_nonlinear_minus_linear,
               ended_early ? fmt::format(" up to {:.6g} s, where the nonlinear run ended", until_s) : "");
  }
  fmt::print("  peak |dipole| {:.4e} A·m², peak |wheel torque| {:.4e} N·m (over every internal step)\n",
             r.peaks.max_dipole_Am2, r.peaks.max_torque_Nm);
  if (const auto& coils = plant.description().coils) {
    fmt::print("  plant: near-field coils (R = {:g} m, {} quadrature nodes); the controller is the far field's\n",
               coils->radius_m, coils->quadrature_nodes);
  }
  print_limit_use(r);
  fmt::print("  CVODE: {} steps, {} RHS, {} Jacobians, {} error-test failures, wall {:.4f} s\n", r.statistics.steps,
             r.statistics.rhs_evaluations, r.statistics.jacobian_evaluations, r.statistics.error_test_failures,
             r.wall_time_s);
}

/// Options of the closed loop that mean nothing for an open-loop formation run are refused, not ignored.
void refuse_closed_loop_options(const CommandOptions& o) {
  std::string given;
  auto note = [&given](bool present, const char* option) {
    if (present) given += (given.empty() ? "" : ", ") + std::string(option);
  };
  note(!o.cost.empty(), "--cost");
  note(CommandOptions::given(o.offset_given), "--offset");
  note(!o.initial.empty(), "--initial");
  note(CommandOptions::given(o.perturbation_given), "--perturbation");
  note(CommandOptions::given(o.seed_given), "--seed");
  note(!o.jacobian.empty(), "--jacobian");
  if (!given.empty()) {
    throw std::invalid_argument(fmt::format(
        "{}: an open-loop formation runs with constant inputs; {} apply only to a closed loop (allowed here: "
        "--horizon, --rtol, --method, --max-steps, --max-wall-time, --out, --json)",
        o.scenario.path, given));
  }
}

void simulate_open_loop_formation(const CommandOptions& o, io::FormationScenario scenario) {
  refuse_closed_loop_options(o);
  require_finite_options(o);
  if (o.horizon_s > 0) scenario.open_loop.horizon_s = o.horizon_s;
  if (o.rtol > 0) scenario.open_loop.integrator.relative_tolerance = o.rtol;
  if (o.method == "adams") scenario.open_loop.integrator.method = sim::Method::kAdams;
  if (o.method == "bdf") scenario.open_loop.integrator.method = sim::Method::kBdf;
  apply_caps(o, scenario.open_loop.integrator);
  const model::NCraftModel model = scenario.model();
  const sim::FormationSimulationResult r =
      sim::simulate_formation(model, scenario.initial_state(), scenario.inputs(), scenario.open_loop);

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

/// --design-from FILE: that scenario's design (trim, reference, gain at --cost) on this scenario's plant.
Prepared prepare_on_design_of(const CommandOptions& o, io::Scenario plant, const std::string& design_path) {
  require_finite_options(o);
  if (!plant.closed_loop()) {
    throw std::invalid_argument(fmt::format("{}: an open-loop formation has no closed loop to run the design of {} on",
                                            plant.common().source, design_path));
  }
  io::Scenario design = io::load_scenario(design_path);
  if (!design.closed_loop()) {
    throw std::invalid_argument(fmt::format("--design-from {}: an open-loop formation has no design", design_path));
  }
  const ensemble::ClosedLoopCase nominal = ensemble::prepare_case(std::move(design), o.cost);
  Prepared p{ensemble::with_scenario(nominal, std::move(plant)), {}, nominal.scenario.common().source};
  p.options = p.c.run_options();
  apply_run_options(o, p.options);
  return p;
}

void simulate(const CommandOptions& o, const std::string& design_from) {
  io::Scenario scenario = load_scenario_option(o.scenario);
  if (scenario.is_formation() && !scenario.closed_loop()) {
    simulate_open_loop_formation(o, *scenario.formation());
    return;
  }
  Prepared p = design_from.empty() ? prepare(o, std::move(scenario), "simulate")
                                   : prepare_on_design_of(o, std::move(scenario), design_from);
  const ensemble::ClosedLoopCase& c = p.c;
  p.options.start = checked_command_line_start(o, *c.plant).value_or(c.default_start());
  const sim::RunResult r = sim::run_closed_loop(*c.plant, p.options);
  nlohmann::json summary = io::run_summary_json(c.scenario, c.level, *c.plant, r);
  if (!design_from.empty()) summary["design_from"] = p.design_source;
  const std::string stem = run_stem(c, p.options.start);
  const std::filesystem::path csv = std::filesystem::path(o.out) / (stem + ".csv");
  const std::filesystem::path json = std::filesystem::path(o.out) / (stem + "_summary.json");
  summary["files"] = {{"csv", csv.string()}, {"summary", json.string()}};
  // The CSV first, the summary with its manifest last: a run interrupted between them is detectable.
  const std::string csv_text = io::run_csv(*c.plant, r);
  summary["manifest"] = {{"csv", io::manifest_entry(csv.filename().string(), csv_text)}};
  sim::throw_if_cancelled("before the outputs were written");  // a signal after the run: nothing is written
  io::write_file_atomically(csv, csv_text);
  io::write_file_atomically(json, summary.dump(2) + "\n");
  if (o.json) {
    std::cout << summary.dump(2) << "\n";
  } else {
    print_run(c, r);
    fmt::print("  wrote {} and {}\n", csv.string(), json.string());
  }
  if (r.outcome.solver_failed()) throw NumericalFailure(r.outcome.solver_message);
}

std::string describe(const sim::BoundaryTrial& t) {
  switch (t.verdict) {
    case sim::Verdict::kDiverged:
    case sim::Verdict::kLimitExceeded:
      return fmt::format("{} at t = {:.5g} s ({})", sim::to_string(t.verdict), *t.diverged_at_s, t.cause->detail);
    case sim::Verdict::kUnstableEquilibrium: {
      std::string h;
      for (Eigen::Index k = 0; k < t.final_wheel_momenta_Nms.size() && k < 4; ++k) {
        h += fmt::format("{}{:.3g}", k ? ", " : "", t.final_wheel_momenta_Nms(k));
      }
      return fmt::format("settled on an unstable equilibrium (wheel momenta {} N·m·s; unstable in {})", h,
                         t.unstable_mode_dofs);
    }
    default:
      return std::string(sim::to_string(t.verdict));
  }
}

void boundary(const CommandOptions& o, const std::string& along, int threads) {
  if (CommandOptions::given(o.offset_given))
    throw std::invalid_argument("boundary scans the offset: give --low/--high");
  Prepared p = prepare(o, load_scenario_option(o.scenario), "boundary");
  const ensemble::ClosedLoopCase& c = p.c;
  sim::BoundaryScanOptions scan;
  const std::optional<Eigen::VectorXd> given = checked_command_line_start(o, *c.plant);
  if (along == "start") {
    scan.direction = sim::ScanDirection::kScaledStart;
    scan.start = given.value_or(c.scenario_start());
    if (scan.start.isZero(0.0)) {
      throw std::invalid_argument(fmt::format(
          "{}: --along start scales the start (--initial, or the scenario's [simulation.initial] or initial_* keys), "
          "and its coordinates are all zero; give one, or scan --along expansion",
          c.scenario.common().source));
    }
  } else if (given) {
    scan.start = *given;  // the fixed part; the scan refuses one that moves what the expansion moves
  }
  if (CommandOptions::given(o.low_given)) {
    require_finite(o.low_percent, "--low");
    scan.low_percent = o.low_percent;
  }
  if (CommandOptions::given(o.high_given)) {
    require_finite(o.high_percent, "--high");
    scan.high_percent = o.high_percent;
  }
  scan.grid_step_percent = o.step_percent;
  scan.precision_percent = o.precision_percent;
  scan.run_tasks = ensemble::task_runner(threads);
  const sim::BoundaryScan b = sim::scan_boundary(*c.plant, p.options, scan);
  sim::throw_if_cancelled("before the output was written");
  if (o.json) {
    std::cout << io::boundary_json(c.scenario, c.level, *c.plant, p.options, b).dump(2) << "\n";
    return;
  }
  const bool expansion = b.direction == sim::ScanDirection::kExpansion;
  fmt::print(
      "emff boundary: {} — cost \"{}\", {} from {:g} % to {:g} % (the first divergence bound outward, {}, is at "
      "{:.4g} %); grid {:g} %, precision {:g} %, perturbation {:g} (seed {})\n",
      scenario_label(c.scenario), c.level,
      expansion ? (c.pair ? "the radial offset in % of r0"
                          : "the array expanded about its centre of mass by p % of each craft's distance from it")
                : "p % of the start",
      b.low_percent, b.high_percent, b.reach_bound, b.reach_percent, b.grid_step_percent, b.precision_percent,
      p.options.perturbation.size, p.options.perturbation.seed);
  print_verdict_changes(b);
  if (b.critical_offset_percent) {
    fmt::print(
        "  critical offset: {:.3f} % (the smallest outward offset from which the loop fails; {} at {:.3f} %, fails "
        "at {:.3f} %: {})\n",
        *b.critical_offset_percent, sim::to_string(b.critical_bracket->below), b.critical_bracket->below_percent,
        b.critical_bracket->above_percent, describe(*b.critical_failure));
  } else if (b.fails_at_low_end) {
    fmt::print(
        "  critical offset: at or below the lowest offset scanned, {:.3f} %, which already fails: {}; scan from 0 "
        "(--low 0) to bracket it\n",
        b.low_percent, describe(*b.critical_failure));
  } else {
    fmt::print("  critical offset: none — no outward offset up to {:.3f} % fails{}\n", b.high_percent,
               b.nothing_fails ? " (nothing fails anywhere in the range)" : "");
  }
  if (b.prediction) {
    std::string intervals;
    for (const auto& i : b.prediction->stable) {
      intervals += fmt::format("{}[{:.2f}, {:.2f}] %", intervals.empty() ? "" : ", ", i.from_percent, i.to_percent);
    }
    fmt::print("  predicted (final equilibrium closed-loop stable): {}\n", intervals.empty() ? "nowhere" : intervals);
    if (b.prediction->first_unstable_outward_percent) {
      fmt::print("    first predicted failure outward: {:.2f} %\n", *b.prediction->first_unstable_outward_percent);
    }
  }
  fmt::print("  wall time {:.3f} s\n", b.wall_time_s);
}

}  // namespace

void register_simulate(CLI::App& app) {
  auto o = std::make_shared<CommandOptions>();
  CLI::App* cmd = app.add_subcommand("simulate",
                                     "Nonlinear and linear closed-loop free response from any start (paper Sec. V, "
                                     "Figs. 6-11), on the paper's pair or a closed-loop formation; an open-loop "
                                     "formation (a [formation] table without [spin]) runs with its constant inputs");
  add_common(cmd, *o);
  o->offset_given = cmd->add_option("--offset", o->offset_percent,
                                    "The array expanded by P % about its centre of mass, negative inward (for the "
                                    "pair Δr = P % of r0; default: the scenario's start, for the pair 10 %); "
                                    "shortcut for --initial expansion_percent=P");
  cmd->add_option("--out", o->out, "Directory for the CSV time series and JSON summary (default out/simulate)");
  auto design_from = std::make_shared<std::string>();
  cmd->add_option("--design-from", *design_from,
                  "Run the design (trim, reference and gain at --cost) of this scenario file on the spacecraft of "
                  "--scenario with --set: the nominal controller on other spacecraft, as a Monte Carlo sample runs it; "
                  "the operating point must be the same")
      ->check([](const std::string& v) { return v.empty() ? std::string("an empty path") : std::string(); });
  cmd->callback([o, design_from] { simulate(*o, *design_from); });
}

void register_boundary(CLI::App& app) {
  auto o = std::make_shared<CommandOptions>();
  CLI::App* cmd = app.add_subcommand("boundary",
                                     "Scan of the start along the array's expansion (for the pair the radial offset, "
                                     "inward to the collision bound and outward to the divergence bound) or along the "
                                     "scenario's own start (--along start), with every change of verdict bisected "
                                     "(paper Sec. V: 35 % converges, 40 % does not), beside the final-equilibrium "
                                     "prediction where the plant has one");
  add_common(cmd, *o);
  cmd->add_option("--precision", o->precision_percent, "Width each transition is bisected to, percent (0.5)")
      ->check(CLI::Range(1e-6, 50.0));
  cmd->add_option("--step", o->step_percent, "Spacing of the first scan, percent (default 2.5)")
      ->check(CLI::Range(1e-3, 100.0));
  o->low_given = cmd->add_option("--low", o->low_percent,
                                 "Lowest offset, percent (default: just above the collision bound, -89.5 for the "
                                 "paper)");
  o->high_given = cmd->add_option("--high", o->high_percent,
                                  "Highest offset, percent (default: just below the escape bound, 299.5 for the "
                                  "paper)");
  auto threads = std::make_shared<int>(0);
  cmd->add_option("--threads", *threads,
                  "Threads of the scan's trials: the grid, then each round of bisection (default 0: all cores); the "
                  "result does not depend on it")
      ->check(CLI::Range(0, 4096));
  auto along = std::make_shared<std::string>("expansion");
  cmd->add_option("--along", *along,
                  "The family of starts scanned: 'expansion' (the array expanded about its centre of mass by p %; for "
                  "the pair the paper's Δr; --initial fixes the other start coordinates) or 'start' (p % of the "
                  "start: --initial, or the scenario's)")
      ->check(CLI::IsMember({"expansion", "start"}));
  cmd->callback([o, along, threads] { boundary(*o, *along, *threads); });
}

}  // namespace emff::cli
