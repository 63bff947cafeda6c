#include "emff/reproduction/formation_report.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <utility>
#include <vector>

#include "emff/control/riccati.hpp"
#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/ensemble/parallel_for.hpp"
#include "emff/io/atomic_file.hpp"
#include "emff/io/boundary_output.hpp"
#include "emff/io/digest.hpp"
#include "emff/io/formation_design_output.hpp"
#include "emff/io/report_folder.hpp"
#include "emff/io/run_output.hpp"
#include "emff/reproduction/renderer.hpp"
#include "emff/sim/boundary_scan.hpp"
#include "emff/sim/cancellation.hpp"
#include "emff/sim/closed_loop_run.hpp"
#include "emff/version.hpp"

namespace emff::reproduction {
namespace {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// The cost levels cheapest first (by their factor on the input weights), as the paper orders its designs.
std::vector<std::string> levels_by_factor(const control::FormationLqrWeights& weights) {
  std::vector<std::pair<double, std::string>> levels;
  for (const auto& [name, factor] : weights.cost_levels) levels.emplace_back(factor, name);
  std::sort(levels.begin(), levels.end());
  std::vector<std::string> names;
  for (const auto& level : levels) names.push_back(level.second);
  return names;
}

}  // namespace

FormationReportResult reproduce_formation(const io::FormationScenario& scenario,
                                          const FormationReportOptions& options) {
  if (!scenario.control) {
    throw std::invalid_argument(
        fmt::format("{}: an open-loop formation has no closed loop to report; give it a [spin] "
                    "and a [control] table (docs/n-craft-control.md)",
                    scenario.source));
  }
  const auto start = Clock::now();
  FormationReportResult result;
  io::ReportFolder folder(options.out);  // refuses a --out emff may not replace, before any work
  const std::filesystem::path& staging = folder.staging();
  std::filesystem::create_directories(staging / "data");
  auto progress = [&](const std::string& step) {
    if (options.progress && !options.quiet) options.progress(step);
  };

  const io::Scenario any(scenario);
  sim::RunOptions run_options = scenario.simulation;
  if (options.horizon_s) run_options.horizon_s = *options.horizon_s;
  if (options.max_steps_per_output) run_options.integrator.max_steps = *options.max_steps_per_output;
  if (options.max_wall_time_s) run_options.integrator.max_wall_time_s = *options.max_wall_time_s;

  json summary = {{"kind", "formation_report"},
                  {"emff_version", kVersion},
                  {"scenario", {{"source", scenario.source}, {"sha256", io::sha256_hex(scenario.text)}}},
                  {"formation", scenario.name},
                  {"spacecraft", json::array()},
                  {"default_cost_level", scenario.control->default_cost_level},
                  {"horizon_s", run_options.horizon_s}};
  for (const auto& craft : scenario.craft) summary["spacecraft"].push_back(craft.name);
  json steps = json::array(), levels = json::array(), failures = json::array();

  std::optional<ensemble::ClosedLoopCase> default_case;
  for (const std::string& level : levels_by_factor(scenario.control->weights)) {
    sim::throw_if_cancelled("between the designs");
    progress(fmt::format("design and closed loop, cost \"{}\"", level));
    const auto t0 = Clock::now();
    std::optional<ensemble::ClosedLoopCase> c;
    try {
      c = ensemble::prepare_case(any, level);
    } catch (const model::FormationTrimError&) {
      throw;  // no steady spin: nothing in the report could be computed
    } catch (const io::ScenarioError&) {
      throw;                             // a trim beyond the hardware: the scenario's fault, for every level
    } catch (const std::exception& e) {  // the design of this level (Riccati, stabilizability): the others go on
      failures.push_back({{"part", fmt::format("design at cost \"{}\"", level)}, {"message", e.what()}});
      continue;
    }
    ++result.levels;
    sim::RunOptions o = run_options;
    o.start = c->default_start();
    const sim::RunResult run = sim::run_closed_loop(*c->plant, o);
    if (run.outcome.converged()) ++result.converged;
    const std::string csv_name = fmt::format("data/run_{}.csv", level);
    io::write_file_atomically(staging / csv_name, io::run_csv(*c->plant, run));
    json design = io::formation_design_to_json(scenario, *c->formation);
    design.erase("gain");  // (m × n numbers; `emff design --json` prints it)
    json run_summary = io::run_summary_json(any, level, *c->plant, run);
    run_summary.erase("wall_time_s");
    levels.push_back({{"level", level}, {"design", design}, {"run", run_summary}, {"run_csv", csv_name}});
    steps.push_back({{"name", fmt::format("design and run ({})", level)}, {"wall_time_s", seconds_since(t0)}});
    if (level == scenario.control->default_cost_level) default_case = std::move(c);
  }
  summary["levels"] = levels;

  if (default_case) {
    progress(fmt::format("stability boundary along the expansion, cost \"{}\"", scenario.control->default_cost_level));
    const auto t0 = Clock::now();
    sim::BoundaryScanOptions scan;
    scan.grid_step_percent = options.boundary_step_percent;
    scan.precision_percent = options.boundary_precision_percent;
    scan.run_tasks = ensemble::task_runner(options.threads);
    const sim::BoundaryScan b = sim::scan_boundary(*default_case->plant, run_options, scan);
    result.critical_expansion_percent = b.critical_offset_percent;
    json boundary = io::boundary_json(any, default_case->level, *default_case->plant, run_options, b);
    boundary.erase("wall_time_s");
    summary["boundary"] = boundary;
    steps.push_back({{"name", "stability boundary"}, {"wall_time_s", seconds_since(t0)}});
  } else {
    summary["boundary"] = nullptr;
    failures.push_back({{"part", "stability boundary"},
                        {"message", fmt::format("not run: the default level \"{}\" has no design",
                                                scenario.control->default_cost_level)}});
  }
  summary["failures"] = failures;
  summary["partial"] = !failures.empty();
  result.failures = static_cast<int>(failures.size());
  io::write_file_atomically(staging / "scenario.toml", scenario.text);

  if (options.renderer) {
    progress("figures and report");
    const auto t0 = Clock::now();
    summary["steps"] = steps;
    io::write_file_atomically(staging / "summary.json", summary.dump(2) + "\n");
    render_formation_report(*options.renderer, staging);
    steps.push_back({{"name", "figures and report"}, {"wall_time_s", seconds_since(t0)}});
  }
  result.wall_time_s = seconds_since(start);
  summary["steps"] = steps;
  summary["wall_time_s"] = result.wall_time_s;
  io::write_file_atomically(staging / "summary.json", summary.dump(2) + "\n");
  sim::throw_if_cancelled("before the report was put in place");
  folder.commit();
  result.out = options.out;
  return result;
}

}  // namespace emff::reproduction
