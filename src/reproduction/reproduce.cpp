#include "emff/reproduction/reproduce.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <initializer_list>
#include <new>

#include "emff/io/atomic_file.hpp"
#include "emff/io/digest.hpp"
#include "emff/io/output_error.hpp"
#include "emff/io/report_folder.hpp"
#include "emff/io/simulation_output.hpp"
#include "emff/reproduction/reference_values.hpp"
#include "emff/reproduction/report_data.hpp"
#include "emff/reproduction/steps.hpp"
#include "emff/reproduction/summary_contract.hpp"
#include "emff/sim/cancellation.hpp"
#include "emff/sim/closed_loop_simulation.hpp"
#include "emff/version.hpp"

namespace emff::reproduction {

namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

/// The rows a failed step would have written, "not computed" with its cause: every reference value of its sections
/// (one per cost level for per-level rows) that no earlier part of the step wrote. The counts stay honest.
std::vector<Comparison> rows_not_computed(std::initializer_list<Section> sections, const io::Scenario& scenario,
                                          const std::vector<Comparison>& written, const std::string& cause) {
  std::vector<Comparison> rows;
  auto add_row = [&](const ReferenceValue& ref) {
    const bool present = std::any_of(written.begin(), written.end(), [&](const Comparison& c) { return c.id == ref.id; });
    if (!present) rows.push_back(not_computed(ref, cause));
  };
  for (const ReferenceValue& ref : reference_values()) {
    if (std::find(sections.begin(), sections.end(), ref.section) == sections.end()) continue;
    if (ref.id.find("{level}") == std::string::npos) {
      add_row(reference(ref.id, paper_level(scenario)));
    } else {
      for (const auto& [level, factor] : scenario.lqr.cost_levels) add_row(reference(ref.id, level));
    }
  }
  return rows;
}

}  // namespace

ReproductionResult reproduce_paper(const io::Scenario& scenario, const ReproductionOptions& options) {
  const auto start = Clock::now();
  Context context{scenario, model::TwoCraftModel(scenario.parameters), scenario.simulation,
                  options.boundary_precision_percent};
  if (options.horizon_s) context.base.horizon_s = *options.horizon_s;
  if (options.max_steps_per_output) context.base.integrator.max_steps = *options.max_steps_per_output;
  if (options.max_wall_time_s) context.base.integrator.max_wall_time_s = *options.max_wall_time_s;

  // Options that can only be refused (an output grid beyond its bound) are refused now, as bad input, not as a
  // failure of every run later.
  (void)sim::closed_loop_output_times(context.base);
  io::ReportFolder folder(options.out);  // refuses a --out emff may not replace, before any work
  const std::filesystem::path& staging = folder.staging();

  json summary;
  summary["emff_version"] = kVersion;
  summary["scenario"] = {{"source", scenario.source}, {"sha256", io::sha256_hex(scenario.text)}};
  summary["default_cost_level"] = paper_level(scenario);
  std::vector<Comparison> comparisons;
  std::vector<StepFailure> failures;
  json steps = json::array();
  auto add = [&](const std::vector<Comparison>& rows) { comparisons.insert(comparisons.end(), rows.begin(), rows.end()); };
  auto add_failures = [&](const std::vector<StepFailure>& f) { failures.insert(failures.end(), f.begin(), f.end()); };
  // Runs one step: timed, and a failure of the whole step is recorded, not thrown, unless it is an interruption or
  // the environment (a disk that cannot be written fails every later step too).
  auto step = [&](const std::string& name, std::initializer_list<Section> sections, auto&& body) -> bool {
    if (options.progress && !options.quiet) options.progress(name);
    const auto t0 = Clock::now();
    bool ok = true;
    try {
      body();
    } catch (const sim::Cancelled&) {
      throw;
    } catch (const io::OutputError&) {
      throw;
    } catch (const std::bad_alloc&) {
      throw;
    } catch (const std::exception& e) {
      failures.push_back({name, "", std::nullopt, "", e.what()});
      add(rows_not_computed(sections, scenario, comparisons, fmt::format("the step \"{}\" failed: {}", name, e.what())));
      ok = false;
    }
    json section_names = json::array();
    for (Section s : sections) section_names.push_back(to_string(s));
    steps.push_back({{"name", name},
                     {"sections", section_names},
                     {"ok", ok},
                     {"wall_time_s", std::chrono::duration<double>(Clock::now() - t0).count()}});
    return ok;
  };

  step("parameters", {Section::kParameters}, [&] { add(parameters_step(context).comparisons); });
  std::optional<SpectrumStep> spectrum;
  step("trim, open-loop spectrum and controllability",
       {Section::kTrim, Section::kOpenLoop, Section::kControllability}, [&] {
    spectrum = spectrum_step(context);
    summary.update(write_spectrum(staging, *spectrum));
    add(spectrum->comparisons);
  });
  std::optional<DesignsStep> designs;
  std::optional<RunsStep> runs;
  bool have_stiffening = false, have_boundary = false;
  if (spectrum) {
    const linear::Linearization& lin = spectrum->open_loop.linearization;
    step("LQR designs", {Section::kLqr}, [&] {
      designs = designs_step(context, lin);
      summary["designs"] = write_designs(staging, *designs);
      add(designs->comparisons);
      add_failures(designs->failures);
    });
    if (designs && !designs->designs.empty()) {
      const std::string level = paper_level(scenario);
      const control::SteadySpinLqr* paper_design = designs->designs.count(level) ? &designs->designs.at(level) : nullptr;
      step("closed-loop runs", {Section::kRuns}, [&] {
        runs = runs_step(context, lin, designs->designs);
        summary["attitude_error"] = io::initial_deviation_to_json(report_attitude_error());
        summary["runs"] = write_runs(staging, *runs, scenario.parameters.radius_m);
        add(runs->comparisons);
        add_failures(runs->failures);
      });
      if (paper_design) {
        have_stiffening = step("gyroscopic stiffening", {Section::kStiffening}, [&] {
          const StiffeningStep stiffening = stiffening_step(context, lin, *paper_design);
          summary["stiffening"] = write_stiffening(staging, stiffening);
          add_failures(stiffening.failures);
        });
      }
      if (scenario.parameters.wheel_stores_momentum) {
        step("independent N-craft model", {Section::kNCraft}, [&] {
          const NCraftStep n = n_craft_step(context, *spectrum, paper_design);
          summary["n_craft"] = n_craft_json(n);
          add(n.comparisons);
          add_failures(n.failures);
        });
      }
      have_boundary = step("stability boundary", {Section::kBoundary}, [&] {
        const BoundaryStep b = boundary_step(context, lin, designs->designs);
        summary["boundary"] = write_boundary(staging, b, context.base.perturbation);
        add(b.comparisons);
        add_failures(b.failures);
      });
    }
  }
  const bool have_sizing = step("coil sizing", {Section::kCoil}, [&] {
    const SizingStep s = sizing_step();
    summary["sizing"] = write_sizing(staging, s);
    add(s.comparisons);
  });

  ReproductionResult result;
  result.out = folder.target();
  json rows = json::array();
  for (const Comparison& c : comparisons) {
    rows.push_back(to_json(c));
    ++result.comparisons;
    result.not_computed += c.status == "not computed";
    if (c.kind != ComparisonKind::kIndependent) continue;
    ++result.independent;
    result.independent_passed += c.status == "pass";
    result.independent_differing += c.status == "differs";
  }
  summary["comparisons"] = rows;
  summary["counts"] = {{"comparisons", result.comparisons},
                       {"independent", result.independent},
                       {"independent_pass", result.independent_passed},
                       {"independent_differ", result.independent_differing},
                       {"not_computed", result.not_computed}};
  json failed = json::array();
  for (const StepFailure& f : failures) failed.push_back(failure_json(f));
  summary["failures"] = failed;
  summary["partial"] = !failures.empty();
  result.failures = static_cast<int>(failures.size());
  summary["figures"] = figure_specs(runs ? &*runs : nullptr, paper_level(scenario), have_boundary, have_stiffening,
                                    designs.has_value() && !designs->designs.empty(), have_sizing);
  io::write_file_atomically(staging / "scenario.toml", scenario.text);

  if (options.renderer) {
    if (options.progress && !options.quiet) options.progress("figures and report");
    const auto t0 = Clock::now();
    summary["steps"] = steps;
    io::write_file_atomically(staging / "summary.json", check_summary_text(summary.dump(2) + "\n"));
    render(*options.renderer, staging);
    steps.push_back({{"name", "figures and report"},
                     {"sections", json::array()},
                     {"ok", true},
                     {"wall_time_s", std::chrono::duration<double>(Clock::now() - t0).count()}});
  }
  result.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  summary["steps"] = steps;
  summary["wall_time_s"] = result.wall_time_s;
  io::write_file_atomically(staging / "summary.json", check_summary_text(summary.dump(2) + "\n"));
  sim::throw_if_cancelled("before the report was put in place");
  folder.commit();
  return result;
}

}  // namespace emff::reproduction
