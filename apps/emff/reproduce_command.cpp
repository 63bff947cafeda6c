// `emff reproduce`: the whole paper in one command, written as a report folder (docs/reproduce.md).
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "commands.hpp"
#include "emff/reproduction/formation_report.hpp"
#include "emff/reproduction/reproduce.hpp"

namespace emff::cli {

void register_reproduce(CLI::App& app) {
  struct Options {
    ScenarioOption scenario;
    std::string out = "out/paper";
    double horizon_s = 0, precision = 0.5, max_wall_time_s = 0;
    long max_steps = 0;
    bool quiet = false, no_render = false;
    std::string roa_grid = "9x5";
    int threads = 0;
    CLI::Option *horizon = nullptr, *max_steps_option = nullptr, *max_wall_time = nullptr, *out_option = nullptr,
                *roa_grid_option = nullptr, *threads_option = nullptr;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("reproduce",
                                     "Run the whole paper and write a report folder (report.md/.html, "
                                     "figures, CSV data, summary.json); a closed-loop formation "
                                     "scenario gets a report of its own (trim, designs, runs, boundary)");
  add_scenario_option(cmd, o->scenario);
  o->out_option = cmd->add_option("--out", o->out,
                                  "Report folder (default out/paper, or out/<name> for a formation); replaced only "
                                  "when the new one is complete, and only if emff "
                                  "made it (or it is empty or absent)");
  o->horizon = cmd->add_option("--horizon", o->horizon_s, "Closed-loop horizon in s (default: [simulation] horizon_s)")
                   ->check(CLI::Range(1e-3, 1e8));  // the scenario's range for horizon_s
  cmd->add_option("--precision", o->precision, "Boundary search precision in percent of r0 (default 0.5)")
      ->check(CLI::Range(1e-6, 50.0));
  o->max_steps_option = cmd->add_option("--max-steps", o->max_steps,
                                        "CVODE steps allowed between two output times of every run (default: "
                                        "[simulation] max_steps_per_output, 100000)")
                            ->check(CLI::Range(1L, 1'000'000'000L));
  o->max_wall_time = cmd->add_option("--max-wall-time", o->max_wall_time_s,
                                     "Wall-clock seconds each run may take; a run that takes longer is unresolved "
                                     "(default: [simulation] max_wall_time_s, unlimited)")
                         ->check(CLI::Range(0.0, 1e6));
  o->roa_grid_option =
      cmd->add_option("--roa-grid", o->roa_grid,
                      "Region-of-attraction grid NRxNA: NR initial Δr by NA initial Δα1 per design (default 9x5; "
                      "finer, e.g. 41x21, on request)");
  o->threads_option =
      cmd->add_option(
             "--threads", o->threads,
             "Threads of each step's runs (the runs, the stiffening, the boundary scans, the region of attraction; a "
             "formation report's boundary scan) (default 0: all cores)")
          ->check(CLI::Range(0, 4096));
  cmd->add_flag("--quiet", o->quiet, "No progress messages");
  cmd->add_flag("--no-render", o->no_render, "Write the data and summary.json only (no figures or report)");
  cmd->callback([o] {
    // CLI11 2.1's range checks let NaN through: refuse it before any work is done.
    for (const auto& [value, name] : {std::pair{o->horizon_s, "--horizon"}, std::pair{o->precision, "--precision"},
                                      std::pair{o->max_wall_time_s, "--max-wall-time"}}) {
      if (!std::isfinite(value)) throw std::invalid_argument(fmt::format("{} must be a finite number", name));
    }
    const io::Scenario loaded = load_scenario_option(o->scenario);
    if (const io::FormationScenario* formation = loaded.formation()) {
      if (o->roa_grid_option->count() > 0) {
        throw std::invalid_argument(
            fmt::format("{}: --roa-grid belongs to the paper's report; a formation's report "
                        "scans its boundary instead (map its region of attraction with emff "
                        "roa)",
                        o->scenario.path));
      }
      const io::FormationScenario& scenario = *formation;
      reproduction::FormationReportOptions options;
      options.out =
          o->out_option->count() > 0 ? std::filesystem::path(o->out) : std::filesystem::path("out") / scenario.name;
      if (o->horizon->count() > 0) options.horizon_s = o->horizon_s;
      if (o->max_steps_option->count() > 0) options.max_steps_per_output = o->max_steps;
      if (o->max_wall_time->count() > 0) options.max_wall_time_s = o->max_wall_time_s;
      options.boundary_precision_percent = o->precision;
      options.threads = o->threads;
      if (!o->no_render) options.renderer = reproduction::find_renderer(EMFF_PYTHON_EXECUTABLE);
      options.quiet = o->quiet;
      options.progress = [](const std::string& step) { fmt::print(stderr, "emff reproduce: {} ...\n", step); };
      const reproduction::FormationReportResult r = reproduction::reproduce_formation(scenario, options);
      fmt::print(
          "emff reproduce: formation \"{}\", {} spacecraft: {} cost level(s) designed, {} of them converge from "
          "the scenario's start; critical expansion at the default level {}\n",
          scenario.name, scenario.craft.size(), r.levels, r.converged,
          r.critical_expansion_percent ? fmt::format("{:.3f} %", *r.critical_expansion_percent)
                                       : std::string("none in range"));
      if (options.renderer) {
        fmt::print("report: {}/report.md and {}/report.html ({:.1f} s)\n", r.out.string(), r.out.string(),
                   r.wall_time_s);
      } else {
        fmt::print("data: {}/summary.json and {}/data/ ({:.1f} s; no figures or report with --no-render)\n",
                   r.out.string(), r.out.string(), r.wall_time_s);
      }
      if (r.failures > 0) {
        throw PartialResult(
            fmt::format("{} part(s) of the report could not be computed; each is named, with its "
                        "cause, in {}/summary.json (\"failures\") and the report",
                        r.failures, r.out.string()));
      }
      return;
    }
    const io::PairScenario& scenario = *loaded.pair();
    reproduction::ReproductionOptions options;
    options.out = o->out;
    if (o->horizon->count() > 0) options.horizon_s = o->horizon_s;
    if (o->max_steps_option->count() > 0) options.max_steps_per_output = o->max_steps;
    if (o->max_wall_time->count() > 0) options.max_wall_time_s = o->max_wall_time_s;
    options.boundary_precision_percent = o->precision;
    {
      const auto x = o->roa_grid.find('x');
      long nr = 0, na = 0;
      const bool parsed = x != std::string::npos && std::sscanf(o->roa_grid.c_str(), "%ldx%ld", &nr, &na) == 2 &&
                          o->roa_grid.find_first_not_of("0123456789x") == std::string::npos;
      if (!parsed || nr < 2 || na < 2 || nr > 1000 || na > 1000) {
        throw std::invalid_argument(
            fmt::format("--roa-grid {}: expected NRxNA with 2 to 1000 points per axis, "
                        "e.g. 9x5",
                        o->roa_grid));
      }
      options.roa_points_r = nr;
      options.roa_points_attitude = na;
    }
    options.threads = o->threads;
    if (!o->no_render) options.renderer = reproduction::find_renderer(EMFF_PYTHON_EXECUTABLE);
    options.quiet = o->quiet;
    options.progress = [](const std::string& step) { fmt::print(stderr, "emff reproduce: {} ...\n", step); };
    const reproduction::ReproductionResult r = reproduction::reproduce_paper(scenario, options);
    const int independent_not_computed = r.independent - r.independent_passed - r.independent_differing;
    fmt::print(
        "emff reproduce: {} independent comparisons with the paper: {} pass, {} differ{} (explained in the "
        "report); {} rows in all, with the inputs, identities and emff's own bars\n",
        r.independent, r.independent_passed, r.independent_differing,
        independent_not_computed > 0 ? fmt::format(", {} not computed", independent_not_computed) : "", r.comparisons);
    if (options.renderer) {
      fmt::print("report: {}/report.md and {}/report.html ({:.1f} s)\n", r.out.string(), r.out.string(), r.wall_time_s);
    } else {
      fmt::print("data: {}/summary.json and {}/data/ ({:.1f} s; no figures or report with --no-render)\n",
                 r.out.string(), r.out.string(), r.wall_time_s);
    }
    if (r.failures > 0) {
      throw PartialResult(
          fmt::format("{} part(s) of the report could not be computed ({} rows not computed); each "
                      "is marked, with its cause, in {}/summary.json (\"failures\") and the report",
                      r.failures, r.not_computed, r.out.string()));
    }
  });
}

}  // namespace emff::cli
