// `emff near-field`: where the point-dipole idealization fails for a scenario's coils (docs/near-field.md), for the
// paper's pair or a closed-loop formation. The far field's error against the coils' exact loads over the separation,
// the separations at which it reaches 1 %, 10 % and 50 %, and the scenario's runs with the near-field plant beside the
// far-field ones (the same far-field design).
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "command_options.hpp"
#include "commands.hpp"
#include "emff/ensemble/parallel_for.hpp"
#include "emff/io/atomic_file.hpp"
#include "emff/io/csv_text.hpp"
#include "emff/io/json.hpp"
#include "emff/io/run_output.hpp"
#include "emff/sim/boundary_scan.hpp"
#include "emff/sim/closed_loop_run.hpp"
#include "emff/sizing/near_field_error.hpp"

namespace emff::cli {
namespace {

constexpr sizing::CoilArrangement kArrangements[] = {
    sizing::CoilArrangement::kAxial, sizing::CoilArrangement::kEquatorial, sizing::CoilArrangement::kWorstOfSampled};
constexpr double kFractions[] = {0.01, 0.10, 0.50};

/// d/R from 2.2 to 200, 40 points evenly spaced in log(d/R), and the scenario's own separation.
std::vector<double> separation_grid(double nominal) {
  std::vector<double> grid;
  for (int i = 0; i < 40; ++i) grid.push_back(2.2 * std::pow(200.0 / 2.2, i / 39.0));
  grid.push_back(nominal);
  std::sort(grid.begin(), grid.end());
  return grid;
}

/// One start run on both plants: an expansion (the pair: its radial offset), or the scenario's own start.
struct PlantRun {
  std::optional<double> offset_percent;
  sim::RunResult far, near;
};

/// A run's record (the fields every record has) with the pair's final Δr and the run's wall time.
nlohmann::json run_json(const sim::RunResult& r, bool pair) {
  nlohmann::json record = io::run_record(sim::summarize(r));
  record["final_radial_deviation_m"] = pair ? nlohmann::json(r.final_deviation(0)) : nlohmann::json();
  record["wall_time_s"] = r.wall_time_s;
  return record;
}

/// The closest nominal separation of two craft (the pair's 2 r0).
double closest_separation(const ensemble::ClosedLoopCase& c) {
  if (c.pair) return 2.0 * c.pair->linearization.trim.radius_m;
  double closest = INFINITY;
  const auto& places = c.formation->trim.positions_m;
  for (std::size_t i = 0; i < places.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) closest = std::min(closest, (places[i] - places[j]).norm());
  }
  return closest;
}

}  // namespace

void register_near_field(CLI::App& app) {
  auto o = std::make_shared<CommandOptions>();
  o->out = "out/near_field";
  auto boundary = std::make_shared<bool>(false);
  auto threads = std::make_shared<int>(0);
  CLI::App* cmd = app.add_subcommand(
      "near-field",
      "Where the point dipoles fail for the scenario's coils: the far field's error against the exact "
      "loads, and the runs with the near-field plant beside the far-field ones");
  add_common(cmd, *o);
  cmd->add_option("--out", o->out, "Directory for near_field_error.csv and near_field.json (default out/near_field)");
  cmd->add_flag("--boundary", *boundary, "Also scan the stability boundary with both plants (slower)");
  cmd->add_option("--threads", *threads, "Threads for the runs and the boundary scans (default 0: all cores)")
      ->check(CLI::Range(0, 4096));
  cmd->callback([o, boundary, threads] {
    if (CommandOptions::given(o->offset_given) || !o->initial.empty()) {
      throw std::invalid_argument(
          "near-field runs the scenario's offsets_percent (else its own start) with both plants: set them with --set "
          "simulation.offsets_percent=[...], not --offset or --initial");
    }
    Prepared p = prepare(*o, load_scenario_option(o->scenario), "near-field");
    const ensemble::ClosedLoopCase& c = p.c;
    const io::ScenarioCommon& scenario = c.scenario.common();
    model::CoilGeometry coils;  // the paper's 0.75 m coils unless the scenario has [coils]
    if (scenario.near_field_coils) coils = *scenario.near_field_coils;
    if (scenario.coil_design) coils.radius_m = scenario.coil_design->radius_m;
    const double separation_m = closest_separation(c);
    const double nominal = separation_m / coils.radius_m;
    // The error curves and the crossings.
    const std::vector<double> grid = separation_grid(nominal);
    std::vector<std::vector<sizing::FarFieldError>> curves(3, std::vector<sizing::FarFieldError>(grid.size()));
    std::vector<long> points;
    for (long k = 0; k < static_cast<long>(3 * grid.size()); ++k) points.push_back(k);
    ensemble::parallel_for(points, *threads, [&](long k) {
      const auto arrangement = static_cast<std::size_t>(k) / grid.size(), i = static_cast<std::size_t>(k) % grid.size();
      curves[arrangement][i] = sizing::far_field_errors(kArrangements[arrangement], {grid[i]}).front();
    });
    io::CsvText csv(
        "separation_over_radius,separation_m,axial_force_error,equatorial_force_error,worst_force_error,"
        "worst_torque_error,largest_quadrature_error",
        grid.size(), 7);
    for (std::size_t i = 0; i < grid.size(); ++i) {
      double quadrature = 0.0;
      for (const auto& curve : curves) quadrature = std::max(quadrature, curve[i].quadrature_error);
      const double row[] = {grid[i],
                            grid[i] * coils.radius_m,
                            curves[0][i].force_error,
                            curves[1][i].force_error,
                            curves[2][i].force_error,
                            curves[2][i].torque_error,
                            quadrature};
      csv.numbers(row);
      csv.end_row();
    }
    std::array<double, 9> crossing{};
    std::vector<long> combinations = {0, 1, 2, 3, 4, 5, 6, 7, 8};
    ensemble::parallel_for(combinations, *threads, [&](long k) {
      crossing[static_cast<std::size_t>(k)] =
          sizing::separation_for_far_field_error(kArrangements[k / 3], kFractions[k % 3]);
    });
    nlohmann::json crossings = nlohmann::json::object();
    for (int a = 0; a < 3; ++a) {
      const auto arrangement = kArrangements[a];
      nlohmann::json row = nlohmann::json::object();
      for (int f = 0; f < 3; ++f) {
        const double fraction = kFractions[f];
        const double s = crossing[static_cast<std::size_t>(3 * a + f)];
        row[fmt::format("{:g}%", 100 * fraction)] = {{"separation_over_radius", s},
                                                     {"separation_m", s * coils.radius_m}};
      }
      crossings[sizing::to_string(arrangement)] = row;
    }
    const auto nominal_at =
        std::find(grid.begin(), grid.end(), nominal) - grid.begin();  // the scenario's separation is in the grid

    // The scenario's runs, far-field and near-field plants, the same far-field design.
    const model::CoilGeometry plant_coils = coils;
    std::vector<PlantRun> runs;
    for (double offset : scenario.offsets_percent) runs.push_back({offset, {}, {}});
    if (runs.empty()) runs.push_back({std::nullopt, {}, {}});  // no offsets: the scenario's own start
    std::vector<long> tasks;
    for (long k = 0; k < static_cast<long>(2 * runs.size()); ++k) tasks.push_back(k);
    const auto far_plant = ensemble::plant_with_force_model(c, std::nullopt);
    const auto near_plant = ensemble::plant_with_force_model(c, plant_coils);
    ensemble::parallel_for(tasks, *threads, [&](long k) {
      PlantRun& run = runs[static_cast<std::size_t>(k / 2)];
      sim::RunOptions options = p.options;
      options.linear = false;
      options.start = run.offset_percent ? far_plant->expansion(*run.offset_percent) : c.scenario_start();
      (k % 2 == 0 ? run.far : run.near) = sim::run_closed_loop(k % 2 == 0 ? *far_plant : *near_plant, options);
    });
    nlohmann::json runs_json = nlohmann::json::array();
    for (const PlantRun& run : runs) {
      runs_json.push_back({{"offset_percent", io::optional_number_json(run.offset_percent)},
                           {"far_field_plant", run_json(run.far, c.pair != nullptr)},
                           {"near_field_plant", run_json(run.near, c.pair != nullptr)}});
    }
    nlohmann::json j = {{"kind", "near_field"},
                        {"scenario", scenario.source},
                        {"scenario_kind", c.scenario.kind()},
                        {"cost_level", c.level},
                        {"coil_radius_m", coils.radius_m},
                        {"quadrature_nodes", plant_coils.quadrature_nodes},
                        {"nominal_separation_m", separation_m},
                        {"nominal_separation_over_radius", nominal},
                        {"axial_force_error_at_nominal", curves[0][static_cast<std::size_t>(nominal_at)].force_error},
                        {"separations_for_far_field_error", crossings},
                        {"runs", runs_json},
                        {"error_definition",
                         "|F_far - F_near| / |F_far| (torques likewise); worst of 256 seeded orientations whose "
                         "far-field load is at least a quarter of its scale"},
                        {"controller", "designed on the far-field linearization for both plants"}};

    std::optional<std::pair<sim::BoundaryScan, sim::BoundaryScan>> scans;
    if (*boundary) {
      sim::BoundaryScanOptions scan;
      scan.low_percent = 0.0;
      scan.precision_percent = o->precision_percent;
      scan.run_tasks = ensemble::task_runner(*threads);
      scans.emplace(sim::scan_boundary(*far_plant, p.options, scan), sim::scan_boundary(*near_plant, p.options, scan));
      auto critical = [](const sim::BoundaryScan& b) { return io::optional_number_json(b.critical_offset_percent); };
      j["critical_offset_percent"] = {{"far_field_plant", critical(scans->first)},
                                      {"near_field_plant", critical(scans->second)}};
    }

    const std::filesystem::path out(o->out);
    std::filesystem::create_directories(out);
    io::write_file_atomically(out / "near_field_error.csv", csv.take());
    io::write_file_atomically(out / "near_field.json", j.dump(2) + "\n");
    if (o->json) {
      std::cout << j.dump(2) << "\n";
      return;
    }
    fmt::print("emff near-field: {} — coils R = {:g} m, closest nominal separation {:g} m = {:.4g} R\n",
               scenario.source, coils.radius_m, separation_m, nominal);
    fmt::print("  the far field errs at the nominal separation by {:.3f} % (axial, the pair trim's arrangement)\n",
               100 * curves[0][static_cast<std::size_t>(nominal_at)].force_error);
    fmt::print("  separation below which the far-field force errs by more than     1 %        10 %        50 %\n");
    for (auto arrangement : kArrangements) {
      const auto& row = crossings[sizing::to_string(arrangement)];
      fmt::print("    {:<28}", sizing::to_string(arrangement));
      for (double fraction : kFractions) {
        const auto& cross = row[fmt::format("{:g}%", 100 * fraction)];
        fmt::print("  {:6.3g} m ({:5.3g} R)", cross["separation_m"].get<double>(),
                   cross["separation_over_radius"].get<double>());
      }
      fmt::print("\n");
    }
    fmt::print("  runs (cost \"{}\", the far-field design for both plants):\n", c.level);
    for (const PlantRun& run : runs) {
      const std::string start = run.offset_percent ? fmt::format("{:>5g} %", *run.offset_percent) : "  start";
      fmt::print("    {}  far field: {:<20} final scaled deviation {:.3e}   near field: {:<20} final {:.3e}\n", start,
                 sim::to_string(run.far.outcome.verdict), run.far.outcome.final_scaled_deviation,
                 sim::to_string(run.near.outcome.verdict), run.near.outcome.final_scaled_deviation);
    }
    if (scans) {
      auto text = [](const sim::BoundaryScan& b) {
        return b.critical_offset_percent ? fmt::format("{:.3g} %", *b.critical_offset_percent)
                                         : std::string("none in range");
      };
      fmt::print("  critical outward offset: far-field plant {}, near-field plant {}\n", text(scans->first),
                 text(scans->second));
    }
    fmt::print("  wrote {} and {}\n", (out / "near_field_error.csv").string(), (out / "near_field.json").string());
  });
}

}  // namespace emff::cli
