// `emff roa`, `emff sweep` and `emff montecarlo`: ensembles of closed-loop runs on threads and, with emff-mpi, across
// the ranks of an MPI job (docs/ensembles.md). Every task's record goes to a journal as it finishes; the outputs are
// written from the journal, sorted by index, so they are the same for any number of threads or ranks and after
// --resume.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "commands.hpp"
#include "emff/control/riccati.hpp"
#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/ensemble/formation_roa.hpp"
#include "emff/ensemble/grid_axis.hpp"
#include "emff/ensemble/montecarlo.hpp"
#include "emff/ensemble/montecarlo_sample.hpp"
#include "emff/ensemble/roa.hpp"
#include "emff/io/atomic_file.hpp"
#include "emff/io/digest.hpp"
#include "emff/io/json.hpp"
#include "emff/io/simulation_output.hpp"
#include "emff/sim/stability_boundary.hpp"
#include "emff/version.hpp"
#include "ensemble_support.hpp"
#include "formation_control_commands.hpp"

namespace emff::cli {
namespace {

nlohmann::json axis_json(const ensemble::GridAxis& a, const std::string& unit) {
  return {{"name", a.name},           {"low", a.low}, {"high", a.high},      {"points", a.points},
          {"geometric", a.geometric}, {"unit", unit}, {"values", a.values()}};
}

/// An ensemble's JSON output starts from its journal header (what names the run), without the emff version (so that
/// the file depends on the numbers alone), and names the scenario and its overrides.
nlohmann::json summary_from(const nlohmann::json& header, const io::Scenario& scenario, const RunOptions& o) {
  nlohmann::json summary = header;
  summary.erase("emff_version");
  summary["scenario"] = scenario.source;
  summary["overrides"] = o.scenario.set;
  return summary;
}

// ---------------------------------------------------------------------------------------------------------------
// roa

struct RoaOptions {
  EnsembleOptions e;
  std::string x, y;
};

char map_symbol(const nlohmann::json& record) {
  const std::string outcome = record["outcome"].get<std::string>();
  if (outcome == "converged") return '#';
  if (outcome == "diverged") return 'x';
  if (outcome == "unstable_equilibrium") return 'u';
  return '?';
}

/// A map's counts: converged, and each outcome's.
struct RoaCounts {
  long converged = 0;
  std::map<std::string, long> outcomes;
};

RoaCounts count_outcomes(const std::vector<nlohmann::json>& records) {
  RoaCounts counts;
  for (const auto& r : records) {
    counts.converged += r["converged"].get<bool>() ? 1 : 0;
    ++counts.outcomes[r["outcome"].get<std::string>()];
  }
  return counts;
}

/// The map in characters (at most 100 points across), y up.
void print_roa_map(const std::vector<nlohmann::json>& records, const ensemble::GridAxis& x,
                   const std::optional<ensemble::GridAxis>& y) {
  if (x.points > 100) return;
  const std::vector<double> ys = y ? y->values() : std::vector<double>{0.0};
  fmt::print("  map (# converged, x diverged, u unstable equilibrium, ? unresolved); {} across{}:\n", x.name,
             y ? ", " + y->name + " up" : std::string());
  for (long j = (y ? y->points : 1) - 1; j >= 0; --j) {
    std::string row;
    for (long i = 0; i < x.points; ++i) row += map_symbol(records[static_cast<std::size_t>(j * x.points + i)]);
    fmt::print("    {:>10.4g} |{}|\n", ys[static_cast<std::size_t>(j)], row);
  }
  fmt::print("    {:>10} {:<{}.4g}{:>.4g}\n", "", x.low, std::max<long>(1, x.points - 4), x.high);
}

/// `emff roa` on a closed-loop formation scenario: the map's axes are start coordinates of the formation
/// (ensemble/formation_roa.hpp), the start is the scenario's own, and the records name the craft.
void run_formation_roa(const RoaOptions& o) {
  const RunOptions& run = o.e.run;
  if (RunOptions::given(run.offset_given) || !run.initial.empty() || !run.jacobian.empty()) {
    throw std::invalid_argument(
        fmt::format("{}: --offset, --initial and --jacobian apply to the paper's closed loop; a "
                    "formation's start is each craft's initial_* keys (use --set)",
                    run.scenario.path));
  }
  require_finite_options(run);
  ensemble::FormationCase c;
  c.scenario = io::load_formation_scenario(run.scenario.path, run.scenario.overrides());
  c.formation = design_formation_scenario_at(c.scenario, run.cost);
  c.options = formation_run_options(run, c.scenario);
  const std::string& level = c.formation->design.cost_level;
  const ensemble::FormationRoaGrid grid = ensemble::formation_roa_grid(c, o.x, o.y);
  const long total = grid.size();
  const nlohmann::json header = {
      {"kind", "roa"},
      {"emff_version", kVersion},
      {"scenario_sha256", io::sha256_hex(c.scenario.text)},
      {"formation", c.scenario.name},
      {"cost", level},
      {"x", axis_json(grid.x, grid.x_coordinate.unit())},
      {"y", grid.y ? axis_json(*grid.y, grid.y_coordinate.unit()) : nlohmann::json()},
      {"simulation",
       {{"start",
         "the scenario's initial_* keys with the axes' coordinates replaced (expansion_percent replaces every craft's "
         "position offset)"},
        {"perturbation", {{"size", c.options.perturbation_size}, {"seed", c.options.perturbation_seed}}},
        {"horizon_s", c.options.horizon_s},
        {"output_interval_s", c.options.output_interval_s},
        {"relative_tolerance", c.options.integrator.relative_tolerance},
        {"method", c.options.integrator.method == sim::Method::kBdf ? "bdf" : "adams"},
        {"jacobian", "exact"},
        {"max_steps_per_output", c.options.integrator.max_steps},
        {"max_wall_time_s", c.options.integrator.max_wall_time_s},
        {"divergence",
         {{"separation_fraction", c.options.divergence_separation_fraction},
          {"angle_rad", c.options.divergence_angle_rad},
          {"rate_per_s", c.options.divergence_rate_per_s}}},
        {"convergence_fraction", c.options.convergence_fraction}}}};
  // The file names come from the scenario's name (checked like a craft name) and the axes' (start coordinates).
  const std::string stem_name =
      fmt::format("roa_{}_{}_{}{}", c.scenario.name, level, grid.x.name, grid.y ? "_" + grid.y->name : std::string());
  const std::filesystem::path stem = std::filesystem::path(run.out) / stem_name;
  if (process_group().rank() == 0) require_replaceable_outputs(stem, "roa");

  ensemble::EnsembleRunStatistics stats;
  const std::vector<nlohmann::json> records = run_tasks(
      o.e, stem.string() + ".journal.jsonl", header, total, "points",
      [&](long index) { return ensemble::formation_roa_point_record(c, grid, index); }, stats);
  if (process_group().rank() != 0) return;

  const auto [converged, outcomes] = count_outcomes(records);
  nlohmann::json summary = header;
  summary.erase("emff_version");
  summary["scenario"] = c.scenario.source;
  summary["overrides"] = run.scenario.set;
  summary["points"] = records;
  summary["points_count"] = total;
  summary["converged_count"] = converged;
  summary["outcome_counts"] = outcomes;
  const char* const keys[] = {"converged",
                              "outcome",
                              "class",
                              "diverged_at_s",
                              "first_failing_bound",
                              "final_spectral_abscissa",
                              "initial_scaled_deviation",
                              "final_scaled_deviation",
                              "final_time_s",
                              "peak_dipole_Am2",
                              "steps"};
  std::string csv = "index," + grid.x.name + (grid.y ? "," + grid.y->name : std::string());
  for (const char* key : keys) csv += std::string(",") + key;
  csv += "\n";
  for (const auto& r : records) {
    csv += fmt::format("{},{}", r["index"].get<long>(), csv_cell(r[grid.x.name]));
    if (grid.y) csv += "," + csv_cell(r[grid.y->name]);
    for (const char* key : keys) csv += "," + csv_cell(r[key]);
    csv += "\n";
  }
  write_ensemble_outputs(o.e, stem, summary, csv);
  if (run.json) {
    std::cout << summary.dump(2) << "\n";
    return;
  }
  fmt::print("emff roa: {} — formation \"{}\", cost \"{}\", {} × {} points over {}{}\n", c.scenario.source,
             c.scenario.name, level, grid.x.points, grid.y ? grid.y->points : 1, grid.x.name,
             grid.y ? " and " + grid.y->name : std::string());
  fmt::print("  converged {} of {}", converged, total);
  for (const auto& [name, count] : outcomes) fmt::print("; {} {}", name, count);
  fmt::print("\n");
  print_roa_map(records, grid.x, grid.y);
  fmt::print("  {}\n", run_line(stats, "points"));
  fmt::print("  wrote {}\n", summary["files"]["json"].get<std::string>());
}

void run_roa(const RoaOptions& o) {
  if (names_formation_scenario(o.e.run.scenario.path)) {
    run_formation_roa(o);
    return;
  }
  require_finite_options(o.e.run);
  const ensemble::ClosedLoopCase c = ensemble::prepare_case(load_scenario_option(o.e.run.scenario), o.e.run.cost);
  sim::SimulationOptions options = c.scenario.simulation;  // the loop's limits are the scenario's too
  apply_simulation_options(o.e.run, options);
  const double r0 = c.scenario.parameters.radius_m;
  // The start: --initial when given (it replaces the scenario's, as for simulate), else the scenario's
  // [simulation.initial], else the nominal; the axes then set their own deviations.
  const std::optional<sim::InitialDeviation> fixed = command_line_initial(o.e.run, r0);
  const sim::InitialDeviation base = fixed.value_or(c.scenario.initial_deviation.value_or(sim::InitialDeviation{}));
  const ensemble::GridAxis x = ensemble::roa_axis(o.x, "--x", fixed, options, r0);
  std::optional<ensemble::GridAxis> y;
  if (!o.y.empty()) {
    y = ensemble::roa_axis(o.y, "--y", fixed, options, r0);
    if (y->name == x.name) throw std::invalid_argument(fmt::format("--x and --y both map {}", x.name));
  }
  const int ix = *sim::initial_deviation_index(x.name);
  const int iy = y ? *sim::initial_deviation_index(y->name) : -1;
  const long total = x.points * (y ? y->points : 1);
  options.initial = base;
  const std::string unit_x(sim::initial_deviation_unit(ix));
  nlohmann::json header = {{"kind", "roa"},
                           {"emff_version", kVersion},
                           {"scenario_sha256", io::sha256_hex(c.scenario.text)},
                           {"cost", c.level},
                           {"x", axis_json(x, unit_x)},
                           {"y", y ? axis_json(*y, std::string(sim::initial_deviation_unit(iy))) : nlohmann::json()},
                           {"simulation", simulation_identity(options)}};
  const std::string stem_name = fmt::format("roa_{}_{}{}", c.level, x.name, y ? "_" + y->name : std::string());
  const std::filesystem::path stem = std::filesystem::path(o.e.run.out) / stem_name;
  if (process_group().rank() == 0) require_replaceable_outputs(stem, "roa");

  const ensemble::RoaGrid grid{x, y};
  ensemble::EnsembleRunStatistics stats;
  const std::vector<nlohmann::json> records = run_tasks(
      o.e, stem.string() + ".journal.jsonl", header, total, "points",
      [&](long index) { return ensemble::roa_point_record(c, options, grid, index); }, stats);
  if (process_group().rank() != 0) return;

  const auto [converged, outcomes] = count_outcomes(records);
  nlohmann::json summary = summary_from(header, c.scenario, o.e.run);
  summary["points"] = records;
  summary["points_count"] = total;
  summary["converged_count"] = converged;
  summary["outcome_counts"] = outcomes;
  std::string csv = "index," + x.name + (y ? "," + y->name : std::string()) +
                    ",converged,outcome,class,diverged_at_s,first_failing_dof,unstable_mode_dofs,settling_time_s,"
                    "final_scaled_deviation,final_time_s,peak_dipole_Am2,peak_torque_Nm,steps\n";
  for (const auto& r : records) {
    csv += fmt::format("{},{}", r["index"].get<long>(), csv_cell(r[x.name]));
    if (y) csv += "," + csv_cell(r[y->name]);
    for (const char* key :
         {"converged", "outcome", "class", "diverged_at_s", "first_failing_dof", "unstable_mode_dofs",
          "settling_time_s", "final_scaled_deviation", "final_time_s", "peak_dipole_Am2", "peak_torque_Nm", "steps"}) {
      csv += "," + csv_cell(r[key]);
    }
    csv += "\n";
  }
  write_ensemble_outputs(o.e, stem, summary, csv);
  if (o.e.run.json) {
    std::cout << summary.dump(2) << "\n";
    return;
  }
  fmt::print("emff roa: {} — cost \"{}\", {} × {} points over {}{}\n", c.scenario.source, c.level, x.points,
             y ? y->points : 1, x.name, y ? " and " + y->name : std::string());
  fmt::print("  converged {} of {}", converged, total);
  for (const auto& [name, count] : outcomes) fmt::print("; {} {}", name, count);
  fmt::print("\n");
  print_roa_map(records, x, y);
  fmt::print("  {}\n", run_line(stats, "points"));
  fmt::print("  wrote {}\n", summary["files"]["json"].get<std::string>());
}

// ---------------------------------------------------------------------------------------------------------------
// sweep

struct SweepOptions {
  EnsembleOptions e;
  std::string param;
  bool geometric = false;
};

nlohmann::json sweep_record(const io::Scenario& scenario, const SweepOptions& o, const sim::BoundaryScanOptions& scan) {
  const ensemble::ClosedLoopCase p = ensemble::prepare_case(scenario, o.e.run.cost);
  sim::SimulationOptions options = scenario.simulation;
  apply_simulation_options(o.e.run, options);
  if (auto initial = command_line_initial(o.e.run, scenario.parameters.radius_m)) options.initial = *initial;
  const sim::BoundaryScan b = sim::scan_stability_boundary(p.loop, p.linearization, options, scan);
  nlohmann::json transitions = nlohmann::json::array();
  for (const auto& t : b.transitions) {
    transitions.push_back({{"below_percent", t.below_percent},
                           {"above_percent", t.above_percent},
                           {"below", sim::to_string(t.below)},
                           {"above", sim::to_string(t.above)}});
  }
  double max_real = -INFINITY;
  for (Eigen::Index i = 0; i < p.design.lqr.closed_loop_eigenvalues.size(); ++i) {
    max_real = std::max(max_real, p.design.lqr.closed_loop_eigenvalues(i).real());
  }
  auto optional_number = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); };
  return {{"design", "ok"},
          {"critical_offset_percent", optional_number(b.critical_offset_percent)},
          {"critical_failure",
           b.critical_failure ? nlohmann::json(sim::to_string(b.critical_failure->verdict)) : nlohmann::json()},
          {"fails_at_low_end", b.fails_at_low_end},
          {"nothing_fails", b.nothing_fails},
          {"transitions", transitions},
          {"trials", b.trials.size()},
          {"unresolved", b.unresolved},
          {"predicted_first_unstable_outward_percent", optional_number(b.prediction.first_unstable_outward_percent)},
          {"closed_loop_max_real_per_s", max_real},
          {"message", nullptr}};
}

void run_sweep(const SweepOptions& o) {
  require_finite_options(o.e.run);
  if (RunOptions::given(o.e.run.offset_given))
    throw std::invalid_argument("sweep scans the offset itself: no --offset");
  const io::Scenario scenario = load_scenario_option(o.e.run.scenario);
  const ensemble::GridAxis axis = ensemble::parse_grid_axis(o.param, "--param", o.geometric);
  // KEY or KEY,KEY,...: several keys set to the same value (the RW-3 torque weights of both craft).
  std::vector<std::string> keys;
  for (std::size_t start = 0;;) {
    const auto comma = axis.name.find(',', start);
    keys.push_back(axis.name.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  for (const std::string& key : keys) {
    (void)io::parse_override_path(key, "--param " + o.param);
    if (key.rfind("simulation.initial", 0) == 0 || key.rfind("montecarlo", 0) == 0) {
      throw std::invalid_argument(
          fmt::format("--param {}: sweep scans the boundary from --initial; map starts with "
                      "emff roa instead",
                      key));
    }
    if (std::count(keys.begin(), keys.end(), key) > 1) {
      throw std::invalid_argument(fmt::format("--param {}: {} is given twice", o.param, key));
    }
  }
  refuse_option_conflicts(o.e.run, keys, "--param");
  auto overrides_for = [&keys](double v, const std::string& origin) {
    std::vector<io::Override> out;
    for (const std::string& key : keys) out.push_back(io::number_override(key, v, origin));
    return out;
  };
  const std::string chosen_level = o.e.run.cost.empty() ? scenario.default_cost_level : o.e.run.cost;
  if (!scenario.lqr.cost_levels.count(chosen_level)) {  // before any file name is built from it
    std::string levels;
    for (const auto& [name, factor] : scenario.lqr.cost_levels) levels += (levels.empty() ? "" : ", ") + name;
    throw std::invalid_argument(
        fmt::format("--cost {}: unknown cost level; the scenario has {}", chosen_level, levels));
  }
  // Every value checked like the file before any work, so that no value refused half-way stops the sweep.
  for (const double v : axis.values()) {
    (void)io::reparse_scenario(scenario, overrides_for(v, fmt::format("--param {}={:.17g}", axis.name, v)));
  }
  sim::BoundaryScanOptions scan;
  if (RunOptions::given(o.e.run.low_given)) scan.low_percent = o.e.run.low_percent;
  if (RunOptions::given(o.e.run.high_given)) scan.high_percent = o.e.run.high_percent;
  scan.grid_step_percent = o.e.run.step_percent;
  scan.precision_percent = o.e.run.precision_percent;
  if (auto initial = command_line_initial(o.e.run, scenario.parameters.radius_m);
      initial && initial->values(model::kR) != 0.0) {
    throw std::invalid_argument("sweep scans Δr itself: --initial may set the other deviations only");
  }
  sim::SimulationOptions identity_options = scenario.simulation;
  apply_simulation_options(o.e.run, identity_options);
  if (auto initial = command_line_initial(o.e.run, scenario.parameters.radius_m)) identity_options.initial = *initial;
  const std::string level = o.e.run.cost.empty() ? scenario.default_cost_level : o.e.run.cost;
  const std::vector<double> values = axis.values();
  const nlohmann::json header = {
      {"kind", "sweep"},
      {"emff_version", kVersion},
      {"scenario_sha256", io::sha256_hex(scenario.text)},
      {"cost", level},
      {"parameter", axis_json(axis, "")},
      {"scan",
       {{"low_percent", scan.low_percent ? nlohmann::json(*scan.low_percent) : nlohmann::json()},
        {"high_percent", scan.high_percent ? nlohmann::json(*scan.high_percent) : nlohmann::json()},
        {"grid_step_percent", scan.grid_step_percent},
        {"precision_percent", scan.precision_percent}}},
      {"simulation", simulation_identity(identity_options)}};
  std::string safe_name;
  for (const char ch : keys.front()) safe_name += (ch == '[' || ch == ']' || ch == '.') ? '_' : ch;
  while (!safe_name.empty() && safe_name.back() == '_') safe_name.pop_back();
  if (keys.size() > 1) safe_name += fmt::format("_and_{}_more", keys.size() - 1);
  const std::filesystem::path stem = std::filesystem::path(o.e.run.out) / fmt::format("sweep_{}_{}", level, safe_name);
  if (process_group().rank() == 0) require_replaceable_outputs(stem, "sweep");

  ensemble::EnsembleRunStatistics stats;
  const std::vector<nlohmann::json> records = run_tasks(
      o.e, stem.string() + ".journal.jsonl", header, axis.points, "values",
      [&](long index) {
        const double v = values[static_cast<std::size_t>(index)];
        const io::Scenario s = io::reparse_scenario(scenario, overrides_for(v, fmt::format("--param value {}", index)));
        nlohmann::json record;
        try {
          record = sweep_record(s, o, scan);
        } catch (const control::CareSolutionError& e) {
          record = {{"design", "failed"}, {"message", e.what()}};
        } catch (const control::SlicotError& e) {
          record = {{"design", "failed"}, {"message", e.what()}};
        } catch (const std::domain_error& e) {
          record = {{"design", "failed"}, {"message", e.what()}};
        }
        record["value"] = v;
        return record;
      },
      stats);
  if (process_group().rank() != 0) return;

  nlohmann::json summary = summary_from(header, scenario, o.e.run);
  summary["values"] = records;
  std::string csv = std::string("index,") + (keys.size() == 1 ? keys.front() : "value") +
                    ",design,critical_offset_percent,critical_failure,fails_at_low_end,nothing_fails,transitions,"
                    "unresolved,predicted_first_unstable_outward_percent,closed_loop_max_real_per_s\n";
  for (const auto& r : records) {
    std::string transitions;
    if (r.contains("transitions")) {
      for (const auto& t : r["transitions"]) {
        transitions += fmt::format("{}{:.6g}", transitions.empty() ? "" : " ",
                                   0.5 * (t["below_percent"].get<double>() + t["above_percent"].get<double>()));
      }
    }
    auto cell = [&r](const char* key) { return r.contains(key) ? csv_cell(r[key]) : std::string(); };
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n", r["index"].get<long>(), csv_cell(r["value"]),
                       cell("design"), cell("critical_offset_percent"), cell("critical_failure"),
                       cell("fails_at_low_end"), cell("nothing_fails"), transitions, cell("unresolved"),
                       cell("predicted_first_unstable_outward_percent"), cell("closed_loop_max_real_per_s"));
  }
  write_ensemble_outputs(o.e, stem, summary, csv);
  if (o.e.run.json) {
    std::cout << summary.dump(2) << "\n";
    return;
  }
  fmt::print("emff sweep: {} — cost \"{}\", {} from {:g} to {:g} ({} values{})\n", scenario.source, level, axis.name,
             axis.low, axis.high, axis.points, axis.geometric ? ", geometric" : "");
  fmt::print("  {:>14}  {:>16}  {}\n", axis.name.size() > 14 ? "value" : axis.name, "critical offset",
             "verdict changes at (% of r0)");
  for (const auto& r : records) {
    std::string critical = "design failed";
    std::string changes;
    if (r["design"] == "ok") {
      critical = r["critical_offset_percent"].is_null()
                     ? (r["fails_at_low_end"].get<bool>() ? "at the low end" : "none")
                     : fmt::format("{:.3f} %", r["critical_offset_percent"].get<double>());
      for (const auto& t : r["transitions"]) {
        changes += fmt::format("{}{:.2f} ({}→{})", changes.empty() ? "" : ", ",
                               0.5 * (t["below_percent"].get<double>() + t["above_percent"].get<double>()),
                               t["below"].get<std::string>(), t["above"].get<std::string>());
      }
    }
    fmt::print("  {:>14.6g}  {:>16}  {}\n", r["value"].get<double>(), critical, changes);
  }
  fmt::print("  {}\n", run_line(stats, "values"));
  fmt::print("  wrote {}\n", summary["files"]["json"].get<std::string>());
}

// ---------------------------------------------------------------------------------------------------------------
// montecarlo

struct MonteCarloOptions {
  EnsembleOptions e;
  long samples = 0;
  std::string seed;
  CLI::Option *samples_given = nullptr, *seed_given = nullptr;
  int worst = 10;
  bool trajectories = false;
};

/// The folder of --trajectories: absent, or emff's own (nothing in it but sample_<i>.csv files).
void require_trajectory_folder(const std::filesystem::path& folder) {
  std::error_code ec;
  const auto status = std::filesystem::symlink_status(folder, ec);
  if (!std::filesystem::exists(status)) return;
  bool ours = std::filesystem::is_directory(status);
  if (ours) {
    for (const auto& entry : std::filesystem::directory_iterator(folder)) {
      const std::string name = entry.path().filename().string();
      const bool sample_csv = name.rfind("sample_", 0) == 0 && name.size() > 11 &&
                              name.compare(name.size() - 4, 4, ".csv") == 0 &&
                              name.find_first_not_of("0123456789", 7) == name.size() - 4;
      if (!sample_csv || !entry.is_regular_file()) ours = false;
    }
  }
  if (!ours) {
    throw std::invalid_argument(
        fmt::format("--trajectories: {} exists and holds more than emff's sample_<i>.csv files; "
                    "choose another --out, or move it away",
                    folder.string()));
  }
}

/// A histogram of `values` over [low, high] in `bins` equal bins, split by converged or not.
nlohmann::json histogram(const std::vector<double>& values, const std::vector<bool>& converged, double low, double high,
                         int bins) {
  std::vector<long> pass(static_cast<std::size_t>(bins), 0), fail(static_cast<std::size_t>(bins), 0);
  std::vector<double> edges(static_cast<std::size_t>(bins + 1));
  if (!(high > low)) high = low + 1.0;
  for (int k = 0; k <= bins; ++k) edges[static_cast<std::size_t>(k)] = low + (high - low) * k / bins;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const int k = std::clamp(static_cast<int>((values[i] - low) / (high - low) * bins), 0, bins - 1);
    (converged[i] ? pass : fail)[static_cast<std::size_t>(k)]++;
  }
  return {{"edges", edges}, {"converged", pass}, {"not_converged", fail}};
}

double sample_mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

double sample_variance(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = sample_mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return s / static_cast<double>(v.size() - 1);
}

void run_montecarlo(const MonteCarloOptions& o) {
  require_finite_options(o.e.run);
  if (RunOptions::given(o.e.run.offset_given)) {
    throw std::invalid_argument(
        "montecarlo draws the start from [montecarlo.dispersions]; set a fixed part of it with "
        "--set simulation.initial.NAME=VALUE");
  }
  const io::Scenario scenario = load_scenario_option(o.e.run.scenario);
  ensemble::check_dispersions(scenario);
  const ensemble::MonteCarloSpec& spec = scenario.montecarlo;
  std::vector<std::string> keys;
  for (const auto& d : spec.dispersions) {
    keys.push_back(d.key);
  }
  refuse_option_conflicts(o.e.run, keys, "[montecarlo.dispersions]");
  const long samples = RunOptions::given(o.samples_given) ? o.samples : spec.samples;
  const std::uint64_t seed = RunOptions::given(o.seed_given) ? parse_seed(o.seed) : spec.seed;
  const std::string level = o.e.run.cost.empty() ? scenario.default_cost_level : o.e.run.cost;
  const bool redesign = ensemble::disperses_the_design(spec);
  const ensemble::ClosedLoopCase nominal = ensemble::prepare_case(scenario, level);  // refuses a bad level up front
  sim::SimulationOptions identity_options = scenario.simulation;
  apply_simulation_options(o.e.run, identity_options);
  const nlohmann::json dispersions = io::dispersions_to_json(spec);
  const nlohmann::json header = {{"kind", "montecarlo"},
                                 {"emff_version", kVersion},
                                 {"scenario_sha256", io::sha256_hex(scenario.text)},
                                 {"cost", level},
                                 {"samples", samples},
                                 {"seed", seed},
                                 {"dispersions", dispersions},
                                 {"redesign_per_sample", redesign},
                                 {"simulation", simulation_identity(identity_options)}};
  const std::filesystem::path stem = std::filesystem::path(o.e.run.out) / fmt::format("montecarlo_{}", level);
  if (process_group().rank() == 0) require_replaceable_outputs(stem, "montecarlo");
  const std::filesystem::path trajectory_folder = stem.string() + "_trajectories";
  if (o.trajectories && process_group().rank() == 0) require_trajectory_folder(trajectory_folder);

  ensemble::MonteCarloSampleOptions sample_options;
  sample_options.seed = seed;
  sample_options.adjust = [&o](sim::SimulationOptions& options) { apply_simulation_options(o.e.run, options); };
  sample_options.derive_perturbation_seed = !RunOptions::given(o.e.run.perturbation_given) || o.e.run.perturbation > 0;
  sample_options.keep_run = o.trajectories;
  ensemble::EnsembleRunStatistics stats;
  const std::vector<nlohmann::json> records = run_tasks(
      o.e, stem.string() + ".journal.jsonl", header, samples, "samples",
      [&](long index) {
        ensemble::MonteCarloSample sample = ensemble::run_montecarlo_sample(scenario, nominal, index, sample_options);
        if (o.trajectories && sample.run) {
          io::write_file_atomically(trajectory_folder / fmt::format("sample_{}.csv", index),
                                    io::simulation_csv(*sample.run));
        }
        return std::move(sample.record);
      },
      stats);
  if (process_group().rank() != 0) return;

  long converged = 0;
  std::map<std::string, long> outcomes;
  std::vector<bool> passed;
  for (const auto& r : records) {
    const bool c = r["converged"].get<bool>();
    converged += c ? 1 : 0;
    passed.push_back(c);
    ++outcomes[r["outcome"].get<std::string>()];
  }
  const ensemble::ProportionInterval ci = ensemble::wilson_interval(converged, samples);
  // The worst samples: failures first (diverged, unstable), then unresolved, then the slowest to converge; within a
  // class the largest final/initial scaled deviation first, then the index.
  std::vector<std::size_t> order(records.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  auto rank_of = [](const nlohmann::json& r) {
    const std::string c = r["class"].get<std::string>();
    return c == "fail" ? 0 : c == "unresolved" ? 1 : 2;
  };
  auto ratio = [](const nlohmann::json& r) -> double {
    if (!r.contains("final_scaled_deviation") || !r.contains("initial_scaled_deviation") ||
        !r["final_scaled_deviation"].is_number() || !r["initial_scaled_deviation"].is_number()) {
      return INFINITY;  // a sample that never ran (or a non-finite number, which JSON holds as null): worst
    }
    const double initial = r["initial_scaled_deviation"].get<double>();
    return initial > 0 ? r["final_scaled_deviation"].get<double>() / initial : 0.0;
  };
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const int ra = rank_of(records[a]), rb = rank_of(records[b]);
    if (ra != rb) return ra < rb;
    return ratio(records[a]) > ratio(records[b]);
  });
  nlohmann::json worst = nlohmann::json::array();
  for (std::size_t k = 0; k < std::min<std::size_t>(order.size(), static_cast<std::size_t>(o.worst)); ++k) {
    const auto& r = records[order[k]];
    worst.push_back({{"index", r["index"]},
                     {"outcome", r["outcome"]},
                     {"values", r["values"]},
                     {"final_to_initial_scaled_deviation", ratio(r)}});
  }
  nlohmann::json statistics = nlohmann::json::array();
  nlohmann::json histograms;
  for (std::size_t k = 0; k < spec.dispersions.size(); ++k) {
    const auto& d = spec.dispersions[k];
    std::vector<double> v;
    for (const auto& r : records) v.push_back(r["values"][d.key].get<double>());
    statistics.push_back({{"key", d.key},
                          {"sample_mean", sample_mean(v)},
                          {"sample_variance", sample_variance(v)},
                          {"expected_mean", d.expected_mean()},
                          {"expected_variance", d.expected_variance()}});
    histograms[d.key] = histogram(v, passed, d.support_low(), d.support_high(), 20);
  }
  std::vector<double> settling;
  for (const auto& r : records) {
    if (r["converged"].get<bool>() && r.contains("settling_time_s") && !r["settling_time_s"].is_null()) {
      settling.push_back(r["settling_time_s"].get<double>());
    }
  }
  if (!settling.empty()) {
    histograms["settling_time_s"] = histogram(settling, std::vector<bool>(settling.size(), true), 0.0,
                                              *std::max_element(settling.begin(), settling.end()), 20);
  }
  nlohmann::json summary = summary_from(header, scenario, o.e.run);
  summary["samples"] = records;
  summary["sample_count"] = samples;
  summary["converged_count"] = converged;
  summary["converged_fraction"] = static_cast<double>(converged) / static_cast<double>(samples);
  summary["converged_fraction_interval"] = {
      {"low", ci.low}, {"high", ci.high}, {"confidence", 0.95}, {"method", "Wilson score"}};
  summary["outcome_counts"] = outcomes;
  summary["worst_samples"] = worst;
  summary["dispersion_statistics"] = statistics;
  summary["histograms"] = histograms;
  std::string csv =
      "index,converged,outcome,class,diverged_at_s,first_failing_dof,settling_time_s,"
      "final_scaled_deviation,peak_dipole_Am2,peak_torque_Nm,steps";
  for (const auto& d : spec.dispersions) csv += "," + d.key;
  csv += "\n";
  for (const auto& r : records) {
    csv += fmt::format("{}", r["index"].get<long>());
    for (const char* key : {"converged", "outcome", "class", "diverged_at_s", "first_failing_dof", "settling_time_s",
                            "final_scaled_deviation", "peak_dipole_Am2", "peak_torque_Nm", "steps"}) {
      csv += "," + (r.contains(key) ? csv_cell(r[key]) : std::string());
    }
    for (const auto& d : spec.dispersions) csv += "," + csv_cell(r["values"][d.key]);
    csv += "\n";
  }
  write_ensemble_outputs(o.e, stem, summary, csv);
  if (o.e.run.json) {
    std::cout << summary.dump(2) << "\n";
    return;
  }
  fmt::print("emff montecarlo: {} — cost \"{}\", {} samples, seed {}, {} dispersion(s){}\n", scenario.source, level,
             samples, seed, spec.dispersions.size(), redesign ? " (each sample trimmed and designed anew)" : "");
  fmt::print("  converged {} of {}: {:.4f}, 95 % interval [{:.4f}, {:.4f}] (Wilson)\n", converged, samples,
             static_cast<double>(converged) / static_cast<double>(samples), ci.low, ci.high);
  for (const auto& [name, count] : outcomes) fmt::print("    {:<22} {}\n", name, count);
  if (converged < samples) {
    fmt::print("  worst samples:\n");
    for (const auto& w : worst) {
      if (w["outcome"] == "converged") break;
      std::string values;
      for (const auto& [key, value] : w["values"].items()) {
        const std::string name = key.rfind("simulation.initial.", 0) == 0 ? key.substr(19) : key;
        values += fmt::format("{}{}={:.4g}", values.empty() ? "" : " ", name, value.get<double>());
      }
      fmt::print("    #{:<6} {:<22} {}\n", w["index"].get<long>(), w["outcome"].get<std::string>(), values);
    }
  }
  fmt::print("  {}\n", run_line(stats, "samples"));
  fmt::print("  wrote {}\n", summary["files"]["json"].get<std::string>());
}

}  // namespace

void register_ensembles(CLI::App& app) {
  auto roa = std::make_shared<RoaOptions>();
  CLI::App* r = app.add_subcommand(
      "roa",
      "Region of attraction: the closed loop's verdict and settling time over a grid of one or two initial "
      "deviations (on all cores; across machines with emff-mpi); on a closed-loop formation scenario, over its "
      "start coordinates (expansion_percent, <craft>.offset_x_m, ...)");
  add_ensemble_options(r, roa->e, "out/roa");
  r->add_option("--x", roa->x,
                "First axis NAME:LO:HI:N, NAME as in --initial (a formation's: expansion_percent or "
                "<craft>.offset_x_m, .velocity_x_m_s, .attitude_x_rad, .rate_x_rad_s), values in SI units")
      ->required();
  r->add_option("--y", roa->y, "Second axis NAME:LO:HI:N (omit for a 1-D scan)");
  r->callback([roa] { run_roa(*roa); });

  auto sweep = std::make_shared<SweepOptions>();
  CLI::App* s = app.add_subcommand(
      "sweep",
      "The critical offset (emff boundary's scan) against one scenario parameter, KEY:LO:HI:N with KEY a "
      "dotted key as for --set (lqr.input_weights[8], spacecraft.body_inertia_kg_m2[2], array.spin_period_s)");
  add_ensemble_options(s, sweep->e, "out/sweep");
  s->add_option("--param", sweep->param, "The parameter and its range, KEY:LO:HI:N")->required();
  s->add_flag("--log", sweep->geometric, "Space the values geometrically (LO and HI of one sign)");
  s->add_option("--precision", sweep->e.run.precision_percent, "Width each transition is bisected to, % of r0 (0.5)")
      ->check(CLI::Range(1e-6, 50.0));
  s->add_option("--step", sweep->e.run.step_percent, "Spacing of each scan's first grid, % of r0 (default 2.5)")
      ->check(CLI::Range(1e-3, 100.0));
  sweep->e.run.low_given = s->add_option("--low", sweep->e.run.low_percent, "Lowest offset, % (default -89.5)");
  sweep->e.run.high_given = s->add_option("--high", sweep->e.run.high_percent, "Highest offset, % (default 89.5)");
  s->callback([sweep] { run_sweep(*sweep); });

  auto mc = std::make_shared<MonteCarloOptions>();
  CLI::App* m = app.add_subcommand(
      "montecarlo",
      "Seeded Monte Carlo over the scenario's [montecarlo] dispersions (the paper scenario ships a "
      "documented default): the converged fraction with its interval, the worst samples, histograms");
  add_ensemble_options(m, mc->e, "out/montecarlo", false);
  m->remove_option(m->get_option("--initial"));  // the start is drawn: --set simulation.initial.NAME fixes a part
  mc->samples_given = m->add_option("--samples", mc->samples, "Number of samples (default: [montecarlo] samples)")
                          ->check(CLI::Range(1L, 10'000'000L));
  mc->seed_given = m->add_option("--seed", mc->seed,
                                 "The run's seed, a whole number in [0, 2^53]; sample i draws from (seed, i) alone "
                                 "(default: [montecarlo] seed)");
  m->add_option("--worst", mc->worst, "How many worst samples to list (default 10)")->check(CLI::Range(0, 1000));
  m->add_flag("--trajectories", mc->trajectories,
              "Also write each sample's nonlinear time series to <out>/montecarlo_<level>_trajectories/sample_<i>.csv "
              "(off by default: an ensemble keeps one record per sample, never its trajectory)");
  m->callback([mc] { run_montecarlo(*mc); });
}

}  // namespace emff::cli
