// `emff simulate` and `emff boundary`: closed-loop free responses and the stability boundary (paper Sec. V), and
// open-loop runs of N-spacecraft formation scenarios (a file with a [formation] table).
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <stdexcept>

#include "commands.hpp"
#include "emff/control/steady_spin_lqr.hpp"
#include "emff/io/atomic_file.hpp"
#include "emff/io/formation_output.hpp"
#include "emff/io/formation_scenario.hpp"
#include "emff/io/simulation_output.hpp"
#include "emff/linear/linearize.hpp"
#include "emff/model/two_craft_model.hpp"
#include "emff/sim/closed_loop_simulation.hpp"
#include "emff/sim/formation_simulation.hpp"

namespace emff::cli {
namespace {

struct RunOptions {
  std::string scenario, cost, out = "out/simulate", method, jacobian;
  double offset_percent = -1, horizon_s = -1, rtol = -1, precision_percent = 0.5, low_percent = 0, high_percent = 80;
  bool json = false;
};

/// Everything a closed-loop command needs, built from the scenario and the command-line overrides.
struct Prepared {
  io::Scenario scenario;
  std::string level;
  model::TwoCraftModel model;
  linear::Linearization linearization;
  control::SteadySpinLqr design;
  sim::SimulationOptions options;
};

Prepared prepare(const RunOptions& o) {
  io::Scenario scenario = load_scenario_option(o.scenario);
  const std::string level = o.cost.empty() ? scenario.default_cost_level : o.cost;
  model::TwoCraftModel model(scenario.parameters);
  linear::Linearization lin = linear::linearize_about_steady_spin(model, 0.0);
  control::SteadySpinLqr design = control::design_steady_spin_lqr(lin, scenario.lqr, level);
  sim::SimulationOptions options = scenario.simulation;
  if (o.horizon_s > 0) options.horizon_s = o.horizon_s;
  if (o.rtol > 0) options.relative_tolerance = o.rtol;
  if (o.method == "adams") options.method = sim::Method::kAdams;
  if (o.method == "bdf") options.method = sim::Method::kBdf;
  if (o.jacobian == "difference-quotient") options.jacobian = sim::JacobianSource::kDifferenceQuotient;
  if (o.jacobian == "exact") options.jacobian = sim::JacobianSource::kExact;
  return {std::move(scenario), level, model, std::move(lin), std::move(design), options};
}

void add_common(CLI::App* cmd, RunOptions& o) {
  cmd->add_option("--scenario", o.scenario, "Scenario TOML file (default: the paper's, embedded)");
  cmd->add_option("--cost", o.cost, "Cost level (default: the scenario's default_cost_level)");
  cmd->add_option("--horizon", o.horizon_s, "Simulated time in s (default: [simulation] horizon_s, 36000)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--rtol", o.rtol, "CVODE relative tolerance (default: [simulation] relative_tolerance, 1e-10)")
      ->check(CLI::Range(1e-14, 1e-2));
  cmd->add_option("--method", o.method, "bdf (stiff) or adams (non-stiff) (default: [simulation] method, bdf)")
      ->check(CLI::IsMember({"bdf", "adams"}));
  cmd->add_option("--jacobian", o.jacobian, "exact (AutoDiff, default) or difference-quotient (CVODE's)")
      ->check(CLI::IsMember({"exact", "difference-quotient"}));
  cmd->add_flag("--json", o.json, "Print the summary as one JSON object on stdout");
}

/// True when --scenario names a readable file with a [formation] table. An unreadable file is left to the paper
/// reader, which refuses it with the usual message.
bool names_formation_scenario(const std::string& path) {
  if (path.empty()) return false;
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return io::is_formation_scenario_text(buffer.str());
}

/// Options of the paper's closed loop that mean nothing for an open-loop formation run are refused, not ignored.
void refuse_closed_loop_options(const RunOptions& o) {
  std::string given;
  auto note = [&given](bool present, const char* option) {
    if (present) given += (given.empty() ? "" : ", ") + std::string(option);
  };
  note(!o.cost.empty(), "--cost");
  note(o.offset_percent >= 0, "--offset");
  note(!o.jacobian.empty(), "--jacobian");
  if (!given.empty()) {
    throw std::invalid_argument(fmt::format(
        "{}: a formation scenario runs open loop with constant inputs; {} apply only to the paper's closed loop "
        "(allowed with a formation: --horizon, --rtol, --method, --out, --json)",
        o.scenario, given));
  }
}

void simulate_formation_scenario(const RunOptions& o) {
  refuse_closed_loop_options(o);
  io::FormationScenario scenario = io::load_formation_scenario(o.scenario);
  if (o.horizon_s > 0) scenario.simulation.horizon_s = o.horizon_s;
  if (o.rtol > 0) scenario.simulation.relative_tolerance = o.rtol;
  if (o.method == "adams") scenario.simulation.method = sim::Method::kAdams;
  if (o.method == "bdf") scenario.simulation.method = sim::Method::kBdf;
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
  io::write_file_atomically(states, io::formation_states_csv(scenario, r));
  io::write_file_atomically(invariants, io::formation_invariants_csv(scenario, r));
  io::write_file_atomically(summary_path, summary.dump(2) + "\n");
  if (o.json) {
    std::cout << summary.dump(2) << "\n";
  } else {
    fmt::print("emff simulate: {} — formation \"{}\", {} spacecraft, open loop, horizon {:g} s, rtol {:g}\n",
               scenario.source, scenario.name, scenario.craft.size(), r.options.horizon_s,
               r.options.relative_tolerance);
    auto drift_line = [](const char* label, const sim::ConservationDrift& d, bool expected) {
      fmt::print("  {:<17} max change {:.3e} (scale {:.3e}, relative {:.2e}){}\n", label, d.max_change, d.scale,
                 d.relative, expected ? "" : " — not conserved with these motor torques");
    };
    drift_line("linear momentum:", r.linear_momentum_drift, r.expected.linear_momentum);
    drift_line("angular momentum:", r.angular_momentum_drift, r.expected.angular_momentum);
    drift_line("energy:", r.energy_drift, r.expected.energy);
    fmt::print("  max | |q| - 1 |:  {:.3e}\n", r.max_quaternion_norm_error);
    fmt::print("  CVODE: {} steps, {} RHS (+{} for Jacobians), {} Jacobians, {} error-test failures, wall {:.4f} s\n",
               r.stats.steps, r.stats.rhs_evaluations, r.stats.rhs_evaluations_for_jacobian,
               r.stats.jacobian_evaluations, r.stats.error_test_failures, r.wall_time_s);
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
    throw std::runtime_error(fmt::format("{}: integrator failed at t = {:.6g} s ({}): {}", scenario.source,
                                         r.final_time_s, r.solver_flag, r.solver_message));
  }
}

}  // namespace

void register_simulate(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand("simulate",
                                     "Nonlinear and linear closed-loop free response from a radial offset "
                                     "(paper Sec. V, Figs. 6-11); a formation scenario (a "
                                     "[formation] table) runs open loop instead");
  add_common(cmd, *o);
  cmd->add_option("--offset", o->offset_percent, "Initial radial offset in percent of r0 (default 10)")
      ->check(CLI::Range(0.0, 89.0));
  cmd->add_option("--out", o->out, "Directory for the CSV time series and JSON summary (default out/simulate)");
  cmd->callback([o] {
    if (names_formation_scenario(o->scenario)) {
      simulate_formation_scenario(*o);
      return;
    }
    Prepared p = prepare(*o);
    p.options.radial_offset_fraction = (o->offset_percent >= 0 ? o->offset_percent : 10.0) / 100.0;
    const sim::ClosedLoop loop(p.model, p.design.lqr.K, p.options.limits);
    const sim::SimulationResult r = sim::simulate_closed_loop(loop, p.linearization, p.options);
    nlohmann::json summary = io::simulation_summary_json(r, p.level);
    summary["scenario"] = p.scenario.source;
    const std::string stem = fmt::format("simulation_{}_{:g}pct", p.level, 100.0 * p.options.radial_offset_fraction);
    const std::filesystem::path csv = std::filesystem::path(o->out) / (stem + ".csv");
    const std::filesystem::path json = std::filesystem::path(o->out) / (stem + "_summary.json");
    summary["files"] = {{"csv", csv.string()}, {"summary", json.string()}};
    io::write_file_atomically(csv, io::simulation_csv(r));
    io::write_file_atomically(json, summary.dump(2) + "\n");
    if (o->json) {
      std::cout << summary.dump(2) << "\n";
      if (r.outcome.solver_failed) throw std::runtime_error(r.outcome.solver_message);
      return;
    }
    fmt::print("emff simulate: {} — cost \"{}\", Δr(0) = {:g} % of r0, horizon {:g} s\n", p.scenario.source, p.level,
               100.0 * p.options.radial_offset_fraction, p.options.horizon_s);
    if (r.outcome.converged) {
      fmt::print("  nonlinear closed loop: converged (final scaled deviation {:.2e})\n",
                 r.outcome.final_scaled_deviation);
    } else if (r.outcome.diverged_at_s) {
      fmt::print("  nonlinear closed loop: diverged at t = {:.6g} s, first in DOF {}\n", *r.outcome.diverged_at_s,
                 r.outcome.first_failing_dof);
    } else if (r.outcome.solver_failed) {
      fmt::print("  nonlinear closed loop: integrator failed: {}\n", r.outcome.solver_message);
    } else {
      fmt::print("  nonlinear closed loop: did not converge within the horizon (final scaled deviation {:.2e})\n",
                 r.outcome.final_scaled_deviation);
    }
    fmt::print("  peak |dipole| {:.4e} A·m², peak |wheel torque| {:.4e} N·m\n", r.peak_input.head(6).maxCoeff(),
               r.peak_input.tail(6).maxCoeff());
    fmt::print("  CVODE: {} steps, {} RHS, {} Jacobians, {} error-test failures, wall {:.4f} s\n", r.stats.steps,
               r.stats.rhs_evaluations, r.stats.jacobian_evaluations, r.stats.error_test_failures, r.wall_time_s);
    fmt::print("  wrote {} and {}\n", csv.string(), json.string());
    if (r.outcome.solver_failed) throw std::runtime_error(r.outcome.solver_message);
  });
}

void register_boundary(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand("boundary",
                                     "Bisection for the largest initial radial offset from which the "
                                     "nonlinear closed loop converges (paper Sec. V: 35 % yes, 40 % no)");
  add_common(cmd, *o);
  cmd->add_option("--precision", o->precision_percent, "Width of the final bracket in percent of r0 (default 0.5)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--low", o->low_percent, "Lower start of the bracket, percent (default 0)")
      ->check(CLI::Range(0.0, 90.0));
  cmd->add_option("--high", o->high_percent, "Upper start of the bracket, percent (default 80)")
      ->check(CLI::Range(0.0, 90.0));
  cmd->callback([o] {
    Prepared p = prepare(*o);
    const sim::ClosedLoop loop(p.model, p.design.lqr.K, p.options.limits);
    const sim::BoundaryResult b = sim::find_stability_boundary(loop, p.linearization, p.options, o->low_percent,
                                                               o->high_percent, o->precision_percent);
    nlohmann::json j = io::boundary_json(b, p.level);
    j["scenario"] = p.scenario.source;
    if (o->json) {
      std::cout << j.dump(2) << "\n";
      return;
    }
    fmt::print("emff boundary: {} — cost \"{}\", precision {:g} % of r0\n", p.scenario.source, p.level,
               o->precision_percent);
    for (const auto& t : b.trials) {
      fmt::print("  {:7.3f} %  {}\n", t.offset_percent,
                 t.converged ? std::string("converged")
                 : t.diverged_at_s
                     ? fmt::format("diverged at t = {:.5g} s in {}", *t.diverged_at_s, t.first_failing_dof)
                     : std::string("did not converge within the horizon"));
    }
    if (b.bracketed) {
      fmt::print(
          "  critical offset: {:.3f} % of r0 (converges at {:.3f} %, not at {:.3f} %); beyond it {} fails first\n",
          b.critical_offset_percent, b.converged_offset_percent, b.diverged_offset_percent,
          b.first_failing_dof.empty() ? "no bound (slow non-convergence)" : b.first_failing_dof);
    } else {
      fmt::print("  converges up to the upper start {:.3f} %: the boundary lies above it\n", b.critical_offset_percent);
    }
    fmt::print("  wall time {:.3f} s for {} runs\n", b.wall_time_s, b.trials.size());
  });
}

}  // namespace emff::cli
