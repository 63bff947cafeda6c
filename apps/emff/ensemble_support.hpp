#pragma once
// What roa, sweep and montecarlo share: their options (threads, journal, progress, figures), the identity that names
// a run in its journal, and the writing of the final outputs (JSON, CSV and the figure) on rank 0.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "command_options.hpp"
#include "emff/ensemble/ensemble_run.hpp"

namespace emff::cli {

struct EnsembleOptions {
  CommandOptions run;
  int threads = 0;
  bool resume = false, fresh = false, quiet = false, no_figures = false;
  std::string shard;  ///< --shard K/N or "slurm"; empty: the whole run
};

/// The shard --shard names (K/N with 1 <= K <= N, or "slurm": the job array's SLURM_ARRAY_TASK_ID − MIN + 1 of
/// SLURM_ARRAY_TASK_COUNT), the whole run without it. Throws std::invalid_argument naming the option or variable.
ensemble::Shard shard_of(const EnsembleOptions& o);

/// Whether this process writes the command's outputs: rank 0 of a run that is not a shard of several.
bool writes_outputs(const EnsembleOptions& o);

/// Set by `emff merge` while it re-runs a command on the merged journal: every task must come from it.
void set_merging(bool merging);

/// --threads, --out, --resume, --fresh, --quiet, --no-figures (and the closed-loop options of add_common).
void add_ensemble_options(CLI::App* cmd, EnsembleOptions& o, const std::string& default_out,
                          bool with_perturbation_seed = true);

/// The journal mode of --resume / --fresh (both: refused).
ensemble::Journal::Mode journal_mode(const EnsembleOptions& o);

/// Runs the tasks on the process group with the options' threads, journal and progress line.
std::vector<nlohmann::json> run_tasks(const EnsembleOptions& o, const std::filesystem::path& journal,
                                      const nlohmann::json& header, long total, const std::string& label,
                                      const std::function<nlohmann::json(long)>& task,
                                      ensemble::EnsembleRunStatistics& statistics);

/// Refuses (std::invalid_argument, exit 2) to run when <stem>.json, .csv, .png or .svg exists and is not the output
/// of an earlier `emff <kind>`: emff replaces only its own outputs, which it knows by <stem>.json (a JSON object whose
/// "kind" is `kind` and which lists its "files"). Checked before any task runs.
void require_replaceable_outputs(const std::filesystem::path& stem, const std::string& kind);

/// Refuses a swept or dispersed scenario key that a given command-line option would override (--horizon and
/// simulation.horizon_s, ...): the run would report values it never used.
void refuse_option_conflicts(const CommandOptions& o, const std::vector<std::string>& keys, const std::string& what);

/// Writes <stem>.json and <stem>.csv atomically (rank 0), then the figure <stem>.png/.svg unless --no-figures; adds
/// "files" to `summary`. The JSON holds no wall time, thread or rank: it is the same for any way of running.
void write_ensemble_outputs(const EnsembleOptions& o, const std::filesystem::path& stem, nlohmann::json& summary,
                            const std::string& csv);

/// "threads 2 × ranks 1, 37 computed + 13 resumed, wall 12.3 s".
std::string run_line(const ensemble::EnsembleRunStatistics& s, const std::string& label);

}  // namespace emff::cli
