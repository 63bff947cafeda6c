// `emff roa`, `emff sweep` and `emff montecarlo`: ensembles of closed-loop runs on either kind of scenario, on threads
// and, with emff-mpi, across the ranks of an MPI job (docs/ensembles.md). Every task's record goes to a journal as it
// finishes; the outputs are written from the journal, sorted by index, so they are the same for any number of threads
// or ranks and after --resume. The records, summaries and CSVs are the library's (ensemble/roa.hpp, sweep.hpp,
// montecarlo.hpp), as the Python module's are.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "command_options.hpp"
#include "commands.hpp"
#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/ensemble/grid_axis.hpp"
#include "emff/ensemble/montecarlo.hpp"
#include "emff/ensemble/montecarlo_sample.hpp"
#include "emff/ensemble/roa.hpp"
#include "emff/ensemble/sweep.hpp"
#include "emff/io/atomic_file.hpp"
#include "emff/io/run_output.hpp"
#include "ensemble_support.hpp"

namespace emff::cli {
namespace {

/// The output's own fields after the library's summary: the overrides the command line gave.
void add_command_line(nlohmann::json& summary, const CommandOptions& o) { summary["overrides"] = o.scenario.set; }

/// "scenarios/x.toml — formation "x"" or the pair's source alone.
std::string label(const io::Scenario& s) {
  return s.is_pair() ? s.common().source : fmt::format("{} — formation \"{}\"", s.common().source, s.name());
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

void run_roa(const RoaOptions& o) {
  const CommandOptions& run = o.e.run;
  Prepared p = prepare(run, load_scenario_option(run.scenario), "roa");
  const ensemble::ClosedLoopCase& c = p.c;
  // The start: --initial when given (its axes may not be mapped), else the scenario's, else the nominal; the axes then
  // set their own coordinates.
  const std::optional<sim::NamedValues> fixed = command_line_start(run);
  (void)checked_command_line_start(run, *c.plant);  // an unknown name is the option's error, not a corner's
  const sim::NamedValues base = fixed.value_or(c.scenario.common().start.value_or(sim::NamedValues{}));
  const ensemble::RoaGrid grid = ensemble::roa_grid(c, p.options, o.x, o.y, base, fixed.has_value());
  const nlohmann::json header = ensemble::roa_header(c, p.options, grid);
  // The file names come from the cost level (checked against the scenario's), the formation's name (checked like a
  // craft name) and the axes' names (the plant's start axes).
  const std::string stem_name =
      fmt::format("roa_{}{}_{}{}", c.scenario.is_formation() ? c.scenario.name() + "_" : std::string(), c.level,
                  grid.x.name, grid.y ? "_" + grid.y->name : std::string());
  const std::filesystem::path stem = std::filesystem::path(run.out) / stem_name;
  if (process_group().rank() == 0) require_replaceable_outputs(stem, "roa");

  ensemble::EnsembleRunStatistics stats;
  const std::vector<nlohmann::json> records = run_tasks(
      o.e, stem.string() + ".journal.jsonl", header, grid.size(), "points",
      [&](long index) { return ensemble::roa_point_record(c, p.options, grid, index); }, stats);
  if (!writes_outputs(o.e)) return;

  nlohmann::json summary = ensemble::roa_summary(c, header, records);
  add_command_line(summary, run);
  write_ensemble_outputs(o.e, stem, summary, ensemble::roa_csv(grid, records));
  if (run.json) {
    std::cout << summary.dump(2) << "\n";
    return;
  }
  fmt::print("emff roa: {} — cost \"{}\", {} × {} points over {}{}\n", label(c.scenario), c.level, grid.x.points,
             grid.y ? grid.y->points : 1, grid.x.name, grid.y ? " and " + grid.y->name : std::string());
  fmt::print("  converged {} of {}", summary["converged_count"].get<long>(), grid.size());
  for (const auto& [name, count] : summary["outcome_counts"].items()) fmt::print("; {} {}", name, count.get<long>());
  fmt::print("\n");
  print_roa_map(records, grid.x, grid.y);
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

void run_sweep(const SweepOptions& o) {
  const CommandOptions& run = o.e.run;
  require_finite_options(run);
  if (CommandOptions::given(run.offset_given))
    throw std::invalid_argument("sweep scans the offset itself: no --offset");
  const io::Scenario scenario = load_scenario_option(run.scenario);
  if (!scenario.closed_loop()) {
    throw std::invalid_argument(
        fmt::format("{}: an open-loop formation has no closed loop to sweep", scenario.common().source));
  }
  const ensemble::SweepSpec sweep = ensemble::parse_sweep(o.param, "--param", o.geometric);
  refuse_option_conflicts(run, sweep.keys, "--param");
  ensemble::SweepRun sweep_run;
  sweep_run.level = scenario.checked_cost_level(run.cost);  // before any file name is built from it
  // Every value checked like the file before any work, so that no value refused half-way stops the sweep.
  ensemble::check_sweep_values(scenario, sweep);
  sweep_run.adjust = [&run](sim::RunOptions& options) { apply_run_options(run, options); };
  if (CommandOptions::given(run.low_given)) sweep_run.scan.low_percent = run.low_percent;
  if (CommandOptions::given(run.high_given)) sweep_run.scan.high_percent = run.high_percent;
  sweep_run.scan.grid_step_percent = run.step_percent;
  sweep_run.scan.precision_percent = run.precision_percent;
  if (auto fixed = command_line_start(run)) sweep_run.base = *fixed;
  const ensemble::ClosedLoopCase nominal = ensemble::prepare_case(scenario, sweep_run.level);
  (void)checked_command_line_start(run, *nominal.plant);  // refuses an unknown start coordinate before any work
  const nlohmann::json header = ensemble::sweep_header(nominal, sweep, sweep_run);
  std::string safe_name;
  for (const char ch : sweep.keys.front()) safe_name += (ch == '[' || ch == ']' || ch == '.') ? '_' : ch;
  while (!safe_name.empty() && safe_name.back() == '_') safe_name.pop_back();
  if (sweep.keys.size() > 1) safe_name += fmt::format("_and_{}_more", sweep.keys.size() - 1);
  const std::filesystem::path stem =
      std::filesystem::path(run.out) / fmt::format("sweep_{}{}_{}",
                                                   scenario.is_formation() ? scenario.name() + "_" : std::string(),
                                                   sweep_run.level, safe_name);
  if (process_group().rank() == 0) require_replaceable_outputs(stem, "sweep");

  ensemble::EnsembleRunStatistics stats;
  const std::vector<nlohmann::json> records = run_tasks(
      o.e, stem.string() + ".journal.jsonl", header, sweep.axis.points, "values",
      [&](long index) { return ensemble::sweep_record(scenario, sweep, sweep_run, index); }, stats);
  if (!writes_outputs(o.e)) return;

  nlohmann::json summary = ensemble::sweep_summary(scenario, header, records);
  add_command_line(summary, run);
  write_ensemble_outputs(o.e, stem, summary, ensemble::sweep_csv(sweep, records));
  if (run.json) {
    std::cout << summary.dump(2) << "\n";
    return;
  }
  fmt::print("emff sweep: {} — cost \"{}\", {} from {:g} to {:g} ({} values{})\n", label(scenario), sweep_run.level,
             sweep.axis.name, sweep.axis.low, sweep.axis.high, sweep.axis.points,
             sweep.axis.geometric ? ", geometric" : "");
  fmt::print("  {:>14}  {:>16}  {}\n", sweep.axis.name.size() > 14 ? "value" : sweep.axis.name, "critical offset",
             "verdict changes at (%)");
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
  bool redesign = false;
  std::string sampling;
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

void run_montecarlo(const MonteCarloOptions& o) {
  const CommandOptions& run = o.e.run;
  require_finite_options(run);
  if (CommandOptions::given(run.offset_given)) {
    throw std::invalid_argument(
        "montecarlo draws the start from [montecarlo.dispersions]; set a fixed part of it with "
        "--set simulation.initial.NAME=VALUE");
  }
  io::Scenario scenario = load_scenario_option(run.scenario);
  if (!scenario.closed_loop()) {
    throw std::invalid_argument(
        fmt::format("{}: an open-loop formation has no closed loop to run", scenario.common().source));
  }
  if (o.redesign) scenario.common().montecarlo.gain = io::SampleGain::kRedesigned;
  if (!o.sampling.empty()) {
    scenario.common().montecarlo.sampling =
        o.sampling == "latin_hypercube" ? io::Sampling::kLatinHypercube : io::Sampling::kRandom;
  }
  ensemble::check_dispersions(scenario);
  const io::MonteCarloSpec& spec = scenario.common().montecarlo;
  std::vector<std::string> keys;
  for (const auto& d : spec.dispersions) keys.push_back(d.key);
  refuse_option_conflicts(run, keys, "[montecarlo.dispersions]");
  const long samples = CommandOptions::given(o.samples_given) ? o.samples : spec.samples;
  const std::uint64_t seed = CommandOptions::given(o.seed_given) ? parse_seed(o.seed) : spec.seed;
  const ensemble::ClosedLoopCase nominal = ensemble::prepare_case(scenario, run.cost);  // refuses a bad level
  sim::RunOptions identity_options = nominal.run_options();
  apply_run_options(run, identity_options);
  // The scenario's own start, which every sample starts from before its draws (each record holds its own).
  identity_options.start = nominal.scenario_start();
  const nlohmann::json header = ensemble::montecarlo_header(nominal, identity_options, samples, seed);
  const std::filesystem::path stem =
      std::filesystem::path(run.out) /
      fmt::format("montecarlo_{}{}", scenario.is_formation() ? scenario.name() + "_" : std::string(), nominal.level);
  if (process_group().rank() == 0) require_replaceable_outputs(stem, "montecarlo");
  const std::filesystem::path trajectory_folder = stem.string() + "_trajectories";
  if (o.trajectories && process_group().rank() == 0) require_trajectory_folder(trajectory_folder);

  ensemble::MonteCarloSampleOptions sample_options;
  sample_options.seed = seed;
  sample_options.samples = samples;
  sample_options.adjust = [&run](sim::RunOptions& options) { apply_run_options(run, options); };
  sample_options.derive_perturbation_seed = !CommandOptions::given(run.perturbation_given) || run.perturbation > 0;
  sample_options.keep_run = o.trajectories;
  ensemble::EnsembleRunStatistics stats;
  const std::vector<nlohmann::json> records = run_tasks(
      o.e, stem.string() + ".journal.jsonl", header, samples, "samples",
      [&](long index) {
        ensemble::MonteCarloSample sample = ensemble::run_montecarlo_sample(scenario, nominal, index, sample_options);
        if (o.trajectories && sample.run) {
          io::write_file_atomically(trajectory_folder / fmt::format("sample_{}.csv", index),
                                    io::run_csv(*sample.plant, *sample.run));
        }
        return std::move(sample.record);
      },
      stats);
  if (!writes_outputs(o.e)) return;

  nlohmann::json summary = ensemble::montecarlo_summary(scenario, header, records, o.worst);
  add_command_line(summary, run);
  write_ensemble_outputs(o.e, stem, summary, ensemble::montecarlo_csv(spec, records));
  if (run.json) {
    std::cout << summary.dump(2) << "\n";
    return;
  }
  const long converged = summary["converged_count"].get<long>();
  fmt::print("emff montecarlo: {} — cost \"{}\", {} samples{}, seed {}, {} dispersion(s){}\n", label(scenario),
             nominal.level, samples, spec.sampling == io::Sampling::kLatinHypercube ? " (Latin hypercube)" : "", seed,
             spec.dispersions.size(),
             spec.gain == io::SampleGain::kNominal   ? "; the nominal design on each sample's spacecraft"
             : ensemble::redesigns_each_sample(spec) ? "; each sample trimmed and designed anew"
                                                     : "; redesigned, but no draw changes the design");
  fmt::print("  converged {} of {}: {:.4f}, 95 % interval [{:.4f}, {:.4f}] (Wilson)\n", converged, samples,
             summary["converged_fraction"].get<double>(), summary["converged_fraction_interval"]["low"].get<double>(),
             summary["converged_fraction_interval"]["high"].get<double>());
  for (const auto& [name, count] : summary["outcome_counts"].items()) {
    // The causes beside a failure's count: "diverged 43 (runaway 40, collision 3)".
    std::string causes;
    for (const auto& [cause, n] : summary["outcome_cause_counts"][name].items()) {
      if (cause != "none") causes += fmt::format("{}{} {}", causes.empty() ? "" : ", ", cause, n.get<long>());
    }
    fmt::print("    {:<22} {}{}\n", name, count.get<long>(), causes.empty() ? "" : " (" + causes + ")");
  }
  if (converged < samples) {
    fmt::print("  worst samples:\n");
    for (const auto& w : summary["worst_samples"]) {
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
      "Region of attraction: the closed loop's verdict and settling time over a grid of one or two start coordinates "
      "(on all cores; across machines with emff-mpi), of the paper's pair or a closed-loop formation");
  add_ensemble_options(r, roa->e, "out/roa");
  r->add_option("--x", roa->x,
                "First axis NAME:LO:HI:N, NAME a start coordinate as for --initial (expansion_percent; the pair's r, "
                "alpha1, ...; a formation's <craft>.offset_x_m, .velocity_x_m_s, .attitude_x_rad, .rate_x_rad_s), "
                "values in SI units")
      ->required();
  r->add_option("--y", roa->y, "Second axis NAME:LO:HI:N (omit for a 1-D scan)");
  r->callback([roa] { run_roa(*roa); });

  auto sweep = std::make_shared<SweepOptions>();
  CLI::App* s = app.add_subcommand(
      "sweep",
      "The critical offset (emff boundary's scan along the expansion) against one scenario parameter, KEY:LO:HI:N "
      "with KEY a dotted key as for --set (lqr.input_weights[8], spacecraft.body_inertia_kg_m2[2], "
      "array.spin_period_s; a formation's spin.period_s, spacecraft.<craft>.mass_kg, ...)");
  add_ensemble_options(s, sweep->e, "out/sweep");
  s->add_option("--param", sweep->param, "The parameter and its range, KEY:LO:HI:N")->required();
  s->add_flag("--log", sweep->geometric, "Space the values geometrically (LO and HI of one sign)");
  s->add_option("--precision", sweep->e.run.precision_percent, "Width each transition is bisected to, % (0.5)")
      ->check(CLI::Range(1e-6, 50.0));
  s->add_option("--step", sweep->e.run.step_percent, "Spacing of each scan's first grid, % (default 2.5)")
      ->check(CLI::Range(1e-3, 100.0));
  sweep->e.run.low_given = s->add_option("--low", sweep->e.run.low_percent, "Lowest offset, % (default: the bounds')");
  sweep->e.run.high_given =
      s->add_option("--high", sweep->e.run.high_percent, "Highest offset, % (default: the bounds')");
  s->callback([sweep] { run_sweep(*sweep); });

  auto mc = std::make_shared<MonteCarloOptions>();
  CLI::App* m = app.add_subcommand(
      "montecarlo",
      "Seeded Monte Carlo over the scenario's [montecarlo] dispersions (the paper scenario ships a documented "
      "default), the nominal design on each sample's spacecraft (or --redesign): the converged fraction with its "
      "interval, per outcome and cause, the metrics' statistics, the worst samples, which dispersion matters");
  add_ensemble_options(m, mc->e, "out/montecarlo", false);
  m->remove_option(m->get_option("--initial"));  // the start is drawn: --set simulation.initial.NAME fixes a part
  mc->samples_given = m->add_option("--samples", mc->samples, "Number of samples (default: [montecarlo] samples)")
                          ->check(CLI::Range(1L, 10'000'000L));
  mc->seed_given = m->add_option("--seed", mc->seed,
                                 "The run's seed, a whole number in [0, 2^53]; sample i draws from (seed, i) alone "
                                 "(default: [montecarlo] seed)");
  m->add_option("--worst", mc->worst, "How many worst samples to list (default 10)")->check(CLI::Range(0, 1000));
  m->add_option("--sampling", mc->sampling,
                "random (independent draws) or latin_hypercube (each dispersion stratified into as many strata as "
                "samples; its values then depend on --samples) (default: [montecarlo] sampling, random)")
      ->check(CLI::IsMember({"random", "latin_hypercube"}));
  m->add_flag("--redesign", mc->redesign,
              "Trim and design each sample anew for its own parameters (tests the design procedure; default: the "
              "nominal design, once, on each sample's spacecraft; or [montecarlo] gain = \"redesigned\")");
  m->add_flag("--trajectories", mc->trajectories,
              "Also write each sample's nonlinear time series to <out>/montecarlo_<level>_trajectories/sample_<i>.csv "
              "(off by default: an ensemble keeps one record per sample, never its trajectory)");
  m->callback([mc] { run_montecarlo(*mc); });
}

}  // namespace emff::cli
