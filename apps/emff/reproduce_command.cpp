// `emff reproduce`: the whole paper in one command, written as a report folder (docs/reproduce.md).
#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "commands.hpp"
#include "emff/io/paper_reproduction.hpp"

namespace emff::cli {

void register_reproduce(CLI::App& app) {
  struct Options {
    std::string scenario, out = "out/paper";
    double horizon_s = -1, precision = 0.5;
    bool quiet = false, no_render = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand("reproduce", "Run the whole paper and write a report folder (report.md/.html, "
                                                  "figures, CSV data, summary.json)");
  cmd->add_option("--scenario", o->scenario, "Scenario TOML file (default: the paper's, embedded)");
  cmd->add_option("--out", o->out, "Report folder (default out/paper); replaced only when the new one is complete");
  cmd->add_option("--horizon", o->horizon_s, "Closed-loop horizon in s (default: [simulation] horizon_s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--precision", o->precision, "Boundary search precision in percent of r0 (default 0.5)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--quiet", o->quiet, "No progress messages on stderr");
  cmd->add_flag("--no-render", o->no_render, "Write the data and summary.json only (no figures or report)");
  cmd->callback([o] {
    // CLI11 2.1's PositiveNumber check lets NaN through: refuse it before any work is done.
    if (!std::isfinite(o->horizon_s)) throw std::invalid_argument("--horizon must be a finite number");
    if (!std::isfinite(o->precision)) throw std::invalid_argument("--precision must be a finite number");
    const io::Scenario scenario = load_scenario_option(o->scenario);
    io::ReproductionOptions options;
    options.out = o->out;
    if (o->horizon_s > 0) options.horizon_s = o->horizon_s;
    options.boundary_precision_percent = o->precision;
    options.render = !o->no_render;
    options.python = EMFF_PYTHON_EXECUTABLE;
    options.python_path = EMFF_PYTHON_PACKAGE_DIR;
    if (!o->quiet) options.progress = [](const std::string& step) { fmt::print(stderr, "emff reproduce: {} ...\n", step); };
    const io::ReproductionResult r = io::reproduce_paper(scenario, options);
    fmt::print("emff reproduce: {} comparisons with the paper: {} pass, {} differ (explained in the report), {} reported\n",
               r.comparisons, r.passed, r.differing, r.comparisons - r.passed - r.differing);
    if (options.render) {
      fmt::print("report: {}/report.md and {}/report.html ({:.1f} s)\n", r.out.string(), r.out.string(), r.wall_time_s);
    } else {
      fmt::print("data: {}/summary.json and {}/data/ ({:.1f} s; no figures or report with --no-render)\n",
                 r.out.string(), r.out.string(), r.wall_time_s);
    }
  });
}

}  // namespace emff::cli
