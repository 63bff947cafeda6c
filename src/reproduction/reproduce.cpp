#include "emff/reproduction/reproduce.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <future>
#include <initializer_list>
#include <map>
#include <new>
#include <optional>
#include <stdexcept>
#include <utility>

#include "emff/io/atomic_file.hpp"
#include "emff/io/digest.hpp"
#include "emff/io/output_error.hpp"
#include "emff/io/report_folder.hpp"
#include "emff/io/run_output.hpp"
#include "emff/reproduction/reference_values.hpp"
#include "emff/reproduction/report_data.hpp"
#include "emff/reproduction/steps.hpp"
#include "emff/reproduction/summary_contract.hpp"
#include "emff/sim/cancellation.hpp"
#include "emff/sim/closed_loop_run.hpp"
#include "emff/version.hpp"

namespace emff::reproduction {

namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

/// The most output rows the closed-loop runs of one report may hold together (about 2 GB of CSV).
constexpr std::size_t kMaxReportRows = 2'000'000;

/// Every row a complete reproduction of this scenario writes: the table's rows, one per cost level for per-level
/// ids, less those the scenario does not ask for (the 35 % and 40 % verdicts without those offsets, the N-craft
/// cross-check when RW-3 stores no momentum). A row missing at the end is reported "not computed", never dropped.
std::vector<ReferenceValue> expected_rows(const io::PairScenario& scenario) {
  const bool sec5_offsets = has_offset(scenario, 10.0) && has_offset(scenario, 35.0) && has_offset(scenario, 40.0);
  std::vector<ReferenceValue> rows;
  for (const ReferenceValue& ref : reference_values()) {
    if (ref.section == Section::kNCraft && !scenario.parameters.wheel_stores_momentum) continue;
    if (ref.id == "run35_converges" && !has_offset(scenario, 35.0)) continue;
    if (ref.id == "run10_on_paper_hardware" && !has_offset(scenario, 10.0)) continue;
    if (ref.id.rfind("run40_", 0) == 0 && !has_offset(scenario, 40.0)) continue;
    if (ref.id == "sec5_verdicts_{level}" && !sec5_offsets) continue;
    const bool per_level = ref.id.find("{level}") != std::string::npos;
    if (!per_level) {
      rows.push_back(reference(ref.id, paper_level(scenario)));
      continue;
    }
    for (const auto& [level, factor] : scenario.lqr.cost_levels) rows.push_back(reference(ref.id, level));
  }
  return rows;
}

bool written(const std::vector<Comparison>& rows, const std::string& id) {
  return std::any_of(rows.begin(), rows.end(), [&](const Comparison& c) { return c.id == id; });
}

/// The rows of `sections` a failed or skipped step would have written, "not computed" with its cause: every
/// expected row of those sections that no earlier part of the step wrote. The counts stay honest.
std::vector<Comparison> rows_not_computed(std::initializer_list<Section> sections, const io::PairScenario& scenario,
                                          const std::vector<Comparison>& rows_so_far, const std::string& cause) {
  std::vector<Comparison> rows;
  for (const ReferenceValue& ref : expected_rows(scenario)) {
    if (std::find(sections.begin(), sections.end(), ref.section) == sections.end()) continue;
    if (!written(rows_so_far, ref.id)) rows.push_back(not_computed(ref, cause));
  }
  return rows;
}

/// The cost level a per-level row belongs to ("" for other rows): the longest level name that ends the id after "_".
std::string level_of(const std::string& id, const io::PairScenario& scenario) {
  std::string found;
  for (const auto& [level, factor] : scenario.lqr.cost_levels) {
    const bool ends_with = id.size() > level.size() + 1 &&
                           id.compare(id.size() - level.size(), level.size(), level) == 0 &&
                           id[id.size() - level.size() - 1] == '_';
    if (ends_with && level.size() > found.size()) found = level;
  }
  return found;
}

}  // namespace

ReproductionResult reproduce_paper(const io::PairScenario& scenario, const ReproductionOptions& options) {
  const auto start = Clock::now();
  Context context{scenario,
                  model::TwoCraftModel(scenario.parameters),
                  scenario.simulation,
                  options.boundary_precision_percent,
                  options.roa_points_r,
                  options.roa_points_attitude,
                  options.threads};
  if (options.horizon_s) context.base.horizon_s = *options.horizon_s;
  if (options.max_steps_per_output) context.base.integrator.max_steps = *options.max_steps_per_output;
  if (options.max_wall_time_s) context.base.integrator.max_wall_time_s = *options.max_wall_time_s;

  // Options that can only be refused (an output grid beyond its bound) are refused now, as bad input, not as a
  // failure of every run later.
  const std::size_t rows_per_run = sim::closed_loop_output_times(context.base).size();
  const std::size_t run_count = scenario.lqr.cost_levels.size() * scenario.offsets_percent.size() * 2;
  if (rows_per_run * run_count > kMaxReportRows) {
    // About 1 kB of CSV per output row (nonlinear and linear states and inputs): refused before any work.
    throw std::invalid_argument(fmt::format(
        "the report would hold {} runs ({} cost levels × {} offsets × 2 starts) of {} output times each, {} rows "
        "(about {:.1f} GB of CSV); the limit is {} rows. Use fewer cost levels or offsets, a shorter --horizon, or a "
        "longer [simulation] output_interval_s",
        run_count, scenario.lqr.cost_levels.size(), scenario.offsets_percent.size(), rows_per_run,
        rows_per_run * run_count, 1e-9 * 1000.0 * static_cast<double>(rows_per_run * run_count), kMaxReportRows));
  }
  io::ReportFolder folder(options.out);  // refuses a --out emff may not replace, before any work
  const std::filesystem::path& staging = folder.staging();

  json summary;
  summary["emff_version"] = kVersion;
  summary["scenario"] = {{"source", scenario.source}, {"sha256", io::sha256_hex(scenario.text)}};
  summary["default_cost_level"] = paper_level(scenario);
  std::vector<Comparison> comparisons;
  std::vector<StepFailure> failures;
  json steps = json::array();
  auto add = [&](const std::vector<Comparison>& rows) {
    comparisons.insert(comparisons.end(), rows.begin(), rows.end());
  };
  auto add_failures = [&](const std::vector<StepFailure>& f) { failures.insert(failures.end(), f.begin(), f.end()); };
  auto section_names = [](std::initializer_list<Section> sections) {
    json names = json::array();
    for (Section s : sections) names.push_back(to_string(s));
    return names;
  };
  // A step that cannot run because an earlier one failed is recorded as failed ("not run"), its rows not computed.
  auto skip = [&](const std::string& name, std::initializer_list<Section> sections, const std::string& needs) {
    const std::string cause = fmt::format("not run: it needs {}", needs);
    failures.push_back({name, "", std::nullopt, "", cause});
    add(rows_not_computed(sections, scenario, comparisons, cause));
    steps.push_back({{"name", name},
                     {"sections", section_names(sections)},
                     {"ok", false},
                     {"ran", false},
                     {"wall_time_s", nullptr}});
  };
  // Runs one step: timed, and a failure of the whole step is recorded, not thrown, unless it is an interruption or
  // the environment (a disk that cannot be written fails every later step too).
  // A step computed on its own thread (below) reports its computation's wall time, not the time spent waiting for it.
  std::optional<double> computed_in_s;
  auto step = [&](const std::string& name, std::initializer_list<Section> sections, auto&& body) -> bool {
    sim::throw_if_cancelled(fmt::format("before the step \"{}\"", name));
    if (options.progress && !options.quiet) options.progress(name);
    const auto t0 = Clock::now();
    computed_in_s.reset();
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
      add(rows_not_computed(sections, scenario, comparisons,
                            fmt::format("the step \"{}\" failed: {}", name, e.what())));
      ok = false;
    }
    steps.push_back(
        {{"name", name},
         {"sections", section_names(sections)},
         {"ok", ok},
         {"ran", true},
         {"wall_time_s", computed_in_s.value_or(std::chrono::duration<double>(Clock::now() - t0).count())}});
    return ok;
  };
  // Starts a step's computation on its own thread; `take` waits for it, rethrowing what it threw.
  auto start_computing = [](auto&& compute) {
    return std::async(std::launch::async, [compute = std::forward<decltype(compute)>(compute)] {
      const auto t0 = Clock::now();
      auto value = compute();
      return std::make_pair(std::move(value), std::chrono::duration<double>(Clock::now() - t0).count());
    });
  };
  auto take = [&computed_in_s](auto& started) {
    auto [value, wall_time_s] = started.get();
    computed_in_s = wall_time_s;
    return std::move(value);
  };

  step("parameters", {Section::kParameters}, [&] { add(parameters_step(context).comparisons); });
  std::optional<SpectrumStep> spectrum;
  step("trim, open-loop spectrum and controllability", {Section::kTrim, Section::kOpenLoop, Section::kControllability},
       [&] {
         spectrum = spectrum_step(context);
         summary.update(write_spectrum(staging, *spectrum));
         add(spectrum->comparisons);
       });
  std::optional<DesignsStep> designs;
  std::optional<RunsStep> runs;
  bool have_stiffening = false, have_boundary = false, have_roa = false, have_robustness = false;
  const std::string spectrum_name = "trim, open-loop spectrum and controllability", designs_name = "LQR designs";
  const std::string level = paper_level(scenario);
  const std::string needs_designs =
      fmt::format("at least one design, and every level's design failed (step \"{}\")", designs_name);
  if (spectrum) {
    const linear::Linearization& lin = spectrum->open_loop.linearization;
    step(designs_name, {Section::kLqr}, [&] {
      designs = designs_step(context, lin);
      summary["designs"] = write_designs(staging, *designs);
      add(designs->comparisons);
      add_failures(designs->failures);
    });
    const bool any_design = designs && !designs->designs.empty();
    const control::SteadySpinLqr* paper_design =
        designs && designs->designs.count(level) ? &designs->designs.at(level) : nullptr;
    // The steps after the designs need only the designs and the linearization, so their computations start together,
    // each on its own thread (and each spreads its runs over the context's threads): the last long run of one step
    // no longer leaves a core idle. Their results are taken, and written, in the order below, so the report is the
    // same for any timing.
    const auto* all_designs = any_design ? &designs->designs : nullptr;
    std::future<std::pair<RunsStep, double>> runs_started;
    std::future<std::pair<SaturationStep, double>> saturation_started;
    std::future<std::pair<StiffeningStep, double>> stiffening_started;
    std::future<std::pair<NCraftStep, double>> n_craft_started;
    std::future<std::pair<BoundaryStep, double>> boundary_started;
    std::future<std::pair<RoaStep, double>> roa_started;
    std::future<std::pair<RobustnessStep, double>> robustness_started;
    if (any_design) {
      runs_started = start_computing([&context, &lin, all_designs] { return runs_step(context, lin, *all_designs); });
      saturation_started =
          start_computing([&context, &lin, all_designs] { return saturation_step(context, lin, *all_designs); });
      boundary_started =
          start_computing([&context, &lin, all_designs] { return boundary_step(context, lin, *all_designs); });
      roa_started = start_computing([&context, &lin, all_designs] { return roa_step(context, lin, *all_designs); });
    }
    if (paper_design) {
      robustness_started = start_computing([&context, &level] { return robustness_step(context, level); });
      stiffening_started =
          start_computing([&context, &lin, paper_design] { return stiffening_step(context, lin, *paper_design); });
    }
    if (scenario.parameters.wheel_stores_momentum) {
      const SpectrumStep* spectrum_done = &*spectrum;
      n_craft_started = start_computing(
          [&context, spectrum_done, paper_design] { return n_craft_step(context, *spectrum_done, paper_design); });
    }
    if (any_design) {
      step("closed-loop runs", {Section::kRuns}, [&] {
        runs = take(runs_started);
        summary["attitude_error"] = initial_deviation_json(report_attitude_error());
        summary["runs"] = write_runs(staging, *runs, scenario);
        add(runs->comparisons);
        add_failures(runs->failures);
      });
    } else {
      skip("closed-loop runs", {Section::kRuns}, needs_designs);
    }
    if (any_design) {
      step("saturation", {Section::kSaturation}, [&] {
        const SaturationStep saturation = take(saturation_started);
        summary["saturation"] = write_saturation(staging, saturation, runs ? &*runs : nullptr, scenario);
        add(saturation.comparisons);
        add_failures(saturation.failures);
      });
    } else {
      skip("saturation", {Section::kSaturation}, needs_designs);
    }
    if (paper_design) {
      have_stiffening = step("gyroscopic stiffening", {Section::kStiffening}, [&] {
        const StiffeningStep stiffening = take(stiffening_started);
        summary["stiffening"] = write_stiffening(staging, stiffening);
        add_failures(stiffening.failures);
      });
    } else {
      skip("gyroscopic stiffening", {Section::kStiffening},
           fmt::format("the \"{}\" design, which failed (step \"{}\")", level, designs_name));
    }
    if (scenario.parameters.wheel_stores_momentum) {
      // The spectrum part needs no design; the 10 % cross-check needs the paper level's (a missing one is
      // reported by the final pass below, with the design's failure as its cause).
      step("independent N-craft model", {Section::kNCraft}, [&] {
        const NCraftStep n = take(n_craft_started);
        summary["n_craft"] = n_craft_json(n);
        add(n.comparisons);
        add_failures(n.failures);
      });
    }
    if (any_design) {
      have_boundary = step("stability boundary", {Section::kBoundary}, [&] {
        const BoundaryStep b = take(boundary_started);
        summary["boundary"] = write_boundary(staging, b, scenario, context.base);
        add(b.comparisons);
        add_failures(b.failures);
      });
    } else {
      skip("stability boundary", {Section::kBoundary}, needs_designs);
    }
    if (any_design) {
      step("region of attraction", {Section::kRoa}, [&] {
        const RoaStep roa = take(roa_started);
        summary["roa"] = write_roa(staging, roa);
        add_failures(roa.failures);
        have_roa = !roa.maps.empty();
      });
    } else {
      skip("region of attraction", {Section::kRoa}, needs_designs);
    }
    if (paper_design) {
      step("robustness", {Section::kRobustness}, [&] {
        const RobustnessStep r = take(robustness_started);
        summary["robustness"] = write_robustness(staging, r);
        add_failures(r.failures);
        have_robustness = !r.summary.is_null();
      });
    } else {
      skip("robustness", {Section::kRobustness},
           fmt::format("the \"{}\" design, which failed (step \"{}\")", level, designs_name));
    }
  } else {
    const std::string needs_spectrum = fmt::format("the step \"{}\", which failed", spectrum_name);
    skip(designs_name, {Section::kLqr}, needs_spectrum);
    skip("closed-loop runs", {Section::kRuns}, needs_spectrum);
    skip("saturation", {Section::kSaturation}, needs_spectrum);
    skip("gyroscopic stiffening", {Section::kStiffening}, needs_spectrum);
    if (scenario.parameters.wheel_stores_momentum)
      skip("independent N-craft model", {Section::kNCraft}, needs_spectrum);
    skip("stability boundary", {Section::kBoundary}, needs_spectrum);
    skip("region of attraction", {Section::kRoa}, needs_spectrum);
    skip("robustness", {Section::kRobustness}, needs_spectrum);
  }
  const bool have_sizing = step("coil sizing", {Section::kCoil}, [&] {
    const SizingStep s = sizing_step();
    summary["sizing"] = write_sizing(staging, s);
    add(s.comparisons);
  });

  // Rows of a cost level whose design failed, which no step could write: not computed, naming the design's failure.
  std::map<std::string, std::string> design_failures;
  if (designs) {
    for (const StepFailure& f : designs->failures) design_failures.emplace(f.cost_level, f.cause);
  }
  for (const ReferenceValue& ref : expected_rows(scenario)) {
    if (written(comparisons, ref.id)) continue;
    std::string row_level = level_of(ref.id, scenario);
    const bool paper_level_row =
        ref.section == Section::kRuns || ref.section == Section::kSaturation || ref.section == Section::kNCraft;
    if (row_level.empty() && paper_level_row) row_level = level;
    const auto failed = design_failures.find(row_level);
    // Without a failed design no row should be missing; if one is, it is still shown (and tests look for it).
    comparisons.push_back(not_computed(
        ref, failed != design_failures.end()
                 ? fmt::format("the \"{}\" design failed: {}", row_level, failed->second)
                 : std::string("no step wrote this row (an emff defect: please report it with the scenario)")));
  }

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
  summary["figures"] =
      figure_specs(runs ? &*runs : nullptr, level, spectrum.has_value(), have_boundary, have_roa, have_stiffening,
                   designs.has_value() && !designs->designs.empty(), have_sizing, have_robustness);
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
