#pragma once
// Options shared by the closed-loop commands (simulate, boundary, roa, sweep, montecarlo) and how they become a
// prepared design and simulation options.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "commands.hpp"
#include "emff/control/steady_spin_lqr.hpp"
#include "emff/linear/linearize.hpp"
#include "emff/model/two_craft_model.hpp"
#include "emff/sim/closed_loop_simulation.hpp"
#include "emff/sim/verdict_scan.hpp"

namespace emff::cli {

struct RunOptions {
  ScenarioOption scenario;
  std::string cost, out = "out/simulate", method, jacobian;
  std::vector<std::string> initial;  // NAME=VALUE
  double offset_percent = 0, horizon_s = -1, rtol = -1, perturbation = 0;
  std::string seed;
  double precision_percent = 0.5, low_percent = 0, high_percent = 0, step_percent = 2.5;
  long max_steps = 0;
  double max_wall_time_s = 0;
  bool json = false;
  // Which options the user gave (CLI11 2.1 has no std::optional options).
  CLI::Option *offset_given = nullptr, *perturbation_given = nullptr, *seed_given = nullptr, *low_given = nullptr,
              *high_given = nullptr, *max_steps_given = nullptr, *max_wall_time_given = nullptr;
  [[nodiscard]] static bool given(const CLI::Option* option) { return option != nullptr && option->count() > 0; }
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

/// A finite number, the whole text: "1e-3" and "+0.5" yes, "nan", "inf", "3x" and "" no.
std::optional<double> parse_finite(std::string_view text);
void require_finite(double value, const char* option);
/// The perturbation seed: a whole number in [0, 2^53] (the scenario's perturbation_seed range), digits only.
std::uint64_t parse_seed(const std::string& text);
/// CLI11 2.1's PositiveNumber and Range checks let NaN through: refuse every non-finite number option here.
void require_finite_options(const RunOptions& o);
/// --max-steps and --max-wall-time over the scenario's max_steps_per_output and max_wall_time_s.
void apply_caps(const RunOptions& o, sim::IntegratorOptions& integrator);
/// --initial NAME=VALUE (repeatable) and --offset P, as one initial deviation; nullopt when neither was given.
std::optional<sim::InitialDeviation> command_line_initial(const RunOptions& o, double r0);
/// The command-line overrides of the scenario's [simulation] settings (horizon, tolerances, caps, perturbation).
void apply_simulation_options(const RunOptions& o, sim::SimulationOptions& options);
/// What `emff boundary` prints of a scan's verdict changes: the trial count, then one line per change.
void print_verdict_changes(std::size_t trials, int unresolved, const std::vector<sim::BoundaryTransition>& transitions);

/// Loads the scenario (with --set), designs at --cost and applies the simulation options.
Prepared prepare(const RunOptions& o);
/// --scenario, --set, --cost, --horizon, --rtol, --method, --jacobian, --initial, --perturbation, --seed,
/// --max-steps, --max-wall-time, --json. Without `with_perturbation_seed` there is no --seed (montecarlo has its own).
void add_common(CLI::App* cmd, RunOptions& o, bool with_perturbation_seed = true);

}  // namespace emff::cli
