// Options shared by the closed-loop commands.
#include "command_options.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace emff::cli {

std::optional<double> parse_finite(std::string_view text) {
  if (text.size() > 1 && text.front() == '+' && text[1] != '-') text.remove_prefix(1);  // from_chars takes no '+'
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || !std::isfinite(value)) return std::nullopt;
  return value;
}

void require_finite(double value, const char* option) {
  if (!std::isfinite(value)) throw std::invalid_argument(fmt::format("{} must be a finite number", option));
}

std::uint64_t parse_seed(const std::string& text) {
  constexpr std::uint64_t kMax = 9007199254740992ull;  // 2^53
  std::uint64_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || text.front() == '-' || ec != std::errc() || ptr != end || value > kMax) {
    throw std::invalid_argument(fmt::format("--seed {}: expected a whole number in [0, 2^53 = {}]", text, kMax));
  }
  return value;
}

void require_finite_options(const CommandOptions& o) {
  require_finite(o.horizon_s, "--horizon");
  require_finite(o.rtol, "--rtol");
  require_finite(o.precision_percent, "--precision");
  require_finite(o.step_percent, "--step");
  require_finite(o.max_wall_time_s, "--max-wall-time");
}

void apply_caps(const CommandOptions& o, sim::IntegratorOptions& integrator) {
  if (CommandOptions::given(o.max_steps_given)) integrator.max_steps = o.max_steps;
  if (CommandOptions::given(o.max_wall_time_given)) integrator.max_wall_time_s = o.max_wall_time_s;
}

std::optional<sim::NamedValues> command_line_start(const CommandOptions& o) {
  if (o.initial.empty() && !CommandOptions::given(o.offset_given)) return std::nullopt;
  sim::NamedValues start;
  for (const std::string& item : o.initial) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw std::invalid_argument(fmt::format(
          "--initial {}: expected NAME=VALUE with NAME a start coordinate (the pair's r, alpha1, ...; a formation's "
          "<craft>.offset_x_m, ...; expansion_percent)",
          item));
    }
    const std::string name = item.substr(0, eq);
    const std::optional<double> value = parse_finite(std::string_view(item).substr(eq + 1));
    if (!value) {
      throw std::invalid_argument(
          fmt::format("--initial {}: the value must be a finite number in SI units (m, rad, m/s, rad/s; %)", item));
    }
    if (std::any_of(start.begin(), start.end(), [&name](const auto& v) { return v.first == name; })) {
      throw std::invalid_argument(fmt::format("--initial {}: {} is given twice", item, name));
    }
    start.emplace_back(name, *value);
  }
  if (CommandOptions::given(o.offset_given)) {
    require_finite(o.offset_percent, "--offset");
    for (const auto& [name, value] : start) {
      if (name == "r" || name == sim::kExpansionAxis) {
        throw std::invalid_argument(fmt::format("--offset and --initial {}=... both set the offset; give one", name));
      }
    }
    start.emplace_back(sim::kExpansionAxis, o.offset_percent);
  }
  return start;
}

std::optional<Eigen::VectorXd> checked_command_line_start(const CommandOptions& o, const sim::ClosedLoopPlant& plant) {
  const std::optional<sim::NamedValues> named = command_line_start(o);
  if (!named) return std::nullopt;
  try {
    return plant.start(*named);
  } catch (const std::invalid_argument& e) {
    std::vector<std::string> given;
    for (const std::string& item : o.initial) given.push_back("--initial " + item);
    if (CommandOptions::given(o.offset_given)) given.push_back(fmt::format("--offset {:g}", o.offset_percent));
    throw std::invalid_argument(fmt::format("{}: {}", fmt::join(given, " "), e.what()));
  }
}

void apply_run_options(const CommandOptions& o, sim::RunOptions& options) {
  require_finite_options(o);
  if (o.horizon_s > 0) options.horizon_s = o.horizon_s;
  if (o.rtol > 0) options.integrator.relative_tolerance = o.rtol;
  if (o.method == "adams") options.integrator.method = sim::Method::kAdams;
  if (o.method == "bdf") options.integrator.method = sim::Method::kBdf;
  if (o.jacobian == "difference-quotient") options.integrator.jacobian = sim::JacobianSource::kDifferenceQuotient;
  if (o.jacobian == "exact") options.integrator.jacobian = sim::JacobianSource::kExact;
  apply_caps(o, options.integrator);
  if (CommandOptions::given(o.perturbation_given)) {
    require_finite(o.perturbation, "--perturbation");
    options.perturbation.size = o.perturbation;
  }
  if (CommandOptions::given(o.seed_given)) options.perturbation.seed = parse_seed(o.seed);
}

Prepared prepare(const CommandOptions& o, io::Scenario scenario, const std::string& command) {
  require_finite_options(o);
  if (!scenario.closed_loop()) {
    throw std::invalid_argument(fmt::format(
        "{}: emff {} runs a closed loop, and an open-loop formation has none; give it a [spin] table (the steady "
        "spin) and a [control] table (docs/n-craft-control.md)",
        scenario.common().source, command));
  }
  ensemble::ClosedLoopCase c = ensemble::prepare_case(std::move(scenario), o.cost);
  sim::RunOptions options = c.run_options();
  apply_run_options(o, options);
  return {std::move(c), options, {}};
}

void add_common(CLI::App* cmd, CommandOptions& o, bool with_perturbation_seed) {
  add_scenario_option(cmd, o.scenario);
  cmd->add_option("--cost", o.cost, "Cost level (default: the scenario's default_cost_level)");
  cmd->add_option("--horizon", o.horizon_s, "Simulated time in s (default: [simulation] horizon_s, 36000)")
      ->check(CLI::Range(1e-3, 1e8));  // the scenario's range for horizon_s
  cmd->add_option("--rtol", o.rtol, "CVODE relative tolerance (default: [simulation] relative_tolerance, 1e-10)")
      ->check(CLI::Range(1e-14, 1e-2));
  cmd->add_option("--method", o.method, "bdf (stiff) or adams (non-stiff) (default: [simulation] method, bdf)")
      ->check(CLI::IsMember({"bdf", "adams"}));
  cmd->add_option("--jacobian", o.jacobian, "exact (AutoDiff, default) or difference-quotient (CVODE's)")
      ->check(CLI::IsMember({"exact", "difference-quotient"}));
  cmd->add_option("--initial", o.initial,
                  "Start coordinate NAME=VALUE in SI units (m, rad, m/s, rad/s; % for expansion_percent), repeatable: "
                  "for the paper's pair r phi psi alpha1 alpha2 alpha3 beta1 beta2 beta3, the same with _dot, "
                  "delta3_dot or epsilon3_dot (the RW-3 rates of A and B relative to their bodies); for a formation "
                  "<craft>.offset_x_m, .velocity_y_m_s, .attitude_z_rad, .rate_x_rad_s, .wheel_rate_3_rad_s; for both "
                  "expansion_percent");
  o.perturbation_given =
      cmd->add_option("--perturbation", o.perturbation,
                      "Size of the seeded perturbation added to every start coordinate, as a fraction of its natural "
                      "scale; 0 switches it off (default: [simulation] perturbation_size, 1e-6)")
          ->check(CLI::Range(0.0, sim::kMaxPerturbationSize));
  if (with_perturbation_seed)
    o.seed_given = cmd->add_option("--seed", o.seed,
                                   "Seed of the perturbation, a whole number in [0, 2^53] (default: [simulation] "
                                   "perturbation_seed, 1)");
  o.max_steps_given = cmd->add_option("--max-steps", o.max_steps,
                                      "CVODE steps allowed between two output times (default: [simulation] "
                                      "max_steps_per_output)")
                          ->check(CLI::Range(1L, 1'000'000'000L));
  o.max_wall_time_given = cmd->add_option("--max-wall-time", o.max_wall_time_s,
                                          "Wall-clock seconds a run may take (default: [simulation] "
                                          "max_wall_time_s, unlimited)")
                              ->check(CLI::Range(0.0, 1e6));
  cmd->add_flag("--json", o.json, "Print the summary as one JSON object on stdout");
}

void print_verdict_changes(const sim::BoundaryScan& scan) {
  fmt::print("  {} trials, {} unresolved; verdict changes:\n", scan.trials.size(), scan.unresolved);
  for (const auto& t : scan.transitions) {
    const sim::BoundaryTrial* failing = sim::failing_trial(scan, t);
    fmt::print("    {:8.3f} %  {} → {} (between {:.3f} % and {:.3f} %){}\n", t.at_percent(), sim::to_string(t.below),
               sim::to_string(t.above), t.below_percent, t.above_percent,
               failing && failing->cause ? fmt::format(": {}", failing->cause->detail) : std::string());
  }
  if (scan.transitions.empty()) {
    fmt::print("    none: one verdict over the whole scanned range, {:g} % to {:g} %\n", scan.low_percent,
               scan.high_percent);
  }
}

}  // namespace emff::cli
