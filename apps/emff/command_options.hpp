#pragma once
// Options shared by the closed-loop commands (simulate, boundary, roa, sweep, montecarlo, near-field), and how they
// become a designed case and a run's settings, for either kind of scenario.
#include <CLI/CLI.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "commands.hpp"
#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/sim/boundary_scan.hpp"
#include "emff/sim/run_options.hpp"
#include "emff/sim/verdict_scan.hpp"

namespace emff::cli {

struct CommandOptions {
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

/// A finite number, the whole text: "1e-3" and "+0.5" yes, "nan", "inf", "3x" and "" no.
std::optional<double> parse_finite(std::string_view text);
void require_finite(double value, const char* option);
/// The perturbation seed: a whole number in [0, 2^53] (the scenario's perturbation_seed range), digits only.
std::uint64_t parse_seed(const std::string& text);
/// CLI11 2.1's PositiveNumber and Range checks let NaN through: refuse every non-finite number option here.
void require_finite_options(const CommandOptions& o);
/// --max-steps and --max-wall-time over the scenario's max_steps_per_output and max_wall_time_s.
void apply_caps(const CommandOptions& o, sim::IntegratorOptions& integrator);
/// --initial NAME=VALUE (repeatable) and --offset P (the expansion in %; for the pair Δr = P % of r0) as named start
/// values; nullopt when neither was given. The names are the plant's start axes, checked when the start is built.
std::optional<sim::NamedValues> command_line_start(const CommandOptions& o);
/// The plant's start of those values (see command_line_start), nullopt when neither option was given. Throws
/// std::invalid_argument naming the options for a name the plant has no axis of or a value it cannot start from.
std::optional<Eigen::VectorXd> checked_command_line_start(const CommandOptions& o, const sim::ClosedLoopPlant& plant);
/// The command-line overrides of the scenario's [simulation] settings (horizon, tolerances, caps, perturbation).
void apply_run_options(const CommandOptions& o, sim::RunOptions& options);
/// What `emff boundary` prints of a scan's verdict changes: the trial count, then one line per change.
/// The scan's trial count and each verdict change, with the cause of the failure beside it.
void print_verdict_changes(const sim::BoundaryScan& scan);

/// A closed-loop command's design and run settings: the scenario (with --set) designed at --cost, and its
/// [simulation] with the command line's overrides.
struct Prepared {
  ensemble::ClosedLoopCase c;
  sim::RunOptions options;
  std::string design_source;  ///< the scenario the design came from, when not c.scenario (simulate --design-from)
};
/// Designs the scenario at --cost and applies the run options. Refuses an open-loop formation (it has no closed loop)
/// naming the command.
Prepared prepare(const CommandOptions& o, io::Scenario scenario, const std::string& command);
/// --scenario, --set, --cost, --horizon, --rtol, --method, --jacobian, --initial, --perturbation, --seed,
/// --max-steps, --max-wall-time, --json. Without `with_perturbation_seed` there is no --seed (montecarlo has its own).
void add_common(CLI::App* cmd, CommandOptions& o, bool with_perturbation_seed = true);

}  // namespace emff::cli
