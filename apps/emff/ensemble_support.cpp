#include "ensemble_support.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <stdexcept>

#include "commands.hpp"
#include "emff/io/atomic_file.hpp"
#include "emff/reproduction/renderer.hpp"
#include "emff/sim/cancellation.hpp"

namespace emff::cli {

void add_ensemble_options(CLI::App* cmd, EnsembleOptions& o, const std::string& default_out,
                          bool with_perturbation_seed) {
  add_common(cmd, o.run, with_perturbation_seed);
  o.run.out = default_out;
  cmd->add_option("--out", o.run.out,
                  fmt::format("Folder of the journal, JSON, CSV and figure (default {})", default_out));
  cmd->add_option("--threads", o.threads, "Threads per process (default 0: all cores)")->check(CLI::Range(0, 4096));
  cmd->add_flag("--resume", o.resume, "Continue the journal of an interrupted run of the same command");
  cmd->add_flag("--fresh", o.fresh, "Discard an unfinished journal of an earlier run and start again");
  cmd->add_flag("--quiet", o.quiet, "No progress line on stderr (it is off anyway when stderr is not a terminal)");
  cmd->add_flag("--no-figures", o.no_figures, "Write the JSON and CSV only (no matplotlib figure)");
  cmd->add_option(
      "--shard", o.shard,
      "Run shard K of N (K/N): the tasks whose index is K-1 modulo N, into <stem>.shard-K-of-N.journal.jsonl "
      "and no other output; \"slurm\" takes K and N from a job array (SLURM_ARRAY_TASK_ID, _MIN, _COUNT). "
      "`emff merge` writes the outputs of the whole run from the N journals");
}

namespace {

bool g_merging = false;

/// A whole number in [low, high] from the whole text, or nullopt.
std::optional<long> whole_number(const std::string& text, long low, long high) {
  if (text.empty() || text.size() > 9 || text.find_first_not_of("0123456789") != std::string::npos) {
    return std::nullopt;
  }
  const long v = std::stol(text);
  if (v < low || v > high) return std::nullopt;
  return v;
}

constexpr long kMaxShards = 1'000'000;

ensemble::Shard slurm_shard() {
  auto variable = [](const char* name) -> std::optional<std::string> {
    const char* v = std::getenv(name);
    return v ? std::optional<std::string>(v) : std::nullopt;
  };
  const auto id = variable("SLURM_ARRAY_TASK_ID"), count = variable("SLURM_ARRAY_TASK_COUNT");
  if (!id || !count) {
    throw std::invalid_argument(
        "--shard slurm: SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT are not set (run it as a Slurm job array, "
        "sbatch --array=1-N, or give --shard K/N)");
  }
  const std::string min = variable("SLURM_ARRAY_TASK_MIN").value_or("0");
  const std::string step = variable("SLURM_ARRAY_TASK_STEP").value_or("1");
  const auto n = whole_number(*count, 1, kMaxShards), first = whole_number(min, 0, 4'000'000'000L);
  const auto task = whole_number(*id, 0, 4'000'000'000L);
  if (!n || !first || !task || step != "1") {
    throw std::invalid_argument(fmt::format(
        "--shard slurm: SLURM_ARRAY_TASK_ID={}, _MIN={}, _STEP={}, _COUNT={} is not a contiguous job array of whole "
        "numbers (allowed: --array=A-B with step 1, at most {} tasks)",
        *id, min, step, *count, kMaxShards));
  }
  const long k = *task - *first;
  if (k < 0 || k >= *n) {
    throw std::invalid_argument(
        fmt::format("--shard slurm: task {} is outside the array {}..{}", *task, *first, *first + *n - 1));
  }
  return {k, *n};
}

}  // namespace

ensemble::Shard shard_of(const EnsembleOptions& o) {
  if (o.shard.empty()) return {};
  if (o.shard == "slurm") return slurm_shard();
  const std::size_t slash = o.shard.find('/');
  const auto k = slash == std::string::npos ? std::nullopt : whole_number(o.shard.substr(0, slash), 1, kMaxShards);
  const auto n = slash == std::string::npos ? std::nullopt : whole_number(o.shard.substr(slash + 1), 1, kMaxShards);
  if (!k || !n || *k > *n) {
    throw std::invalid_argument(fmt::format(
        "--shard {}: expected K/N with whole numbers 1 <= K <= N <= {} (shard K of N), or slurm", o.shard, kMaxShards));
  }
  return {*k - 1, *n};
}

bool writes_outputs(const EnsembleOptions& o) { return process_group().rank() == 0 && o.shard.empty(); }

void set_merging(bool merging) { g_merging = merging; }

ensemble::Journal::Mode journal_mode(const EnsembleOptions& o) {
  if (o.resume && o.fresh)
    throw std::invalid_argument("--resume continues a journal and --fresh discards it: give one");
  return o.resume  ? ensemble::Journal::Mode::kResume
         : o.fresh ? ensemble::Journal::Mode::kFresh
                   : ensemble::Journal::Mode::kNew;
}

std::vector<nlohmann::json> run_tasks(const EnsembleOptions& o, const std::filesystem::path& journal,
                                      const nlohmann::json& header, long total, const std::string& label,
                                      const std::function<nlohmann::json(long)>& task,
                                      ensemble::EnsembleRunStatistics& statistics) {
  ensemble::EnsembleRunOptions run;
  run.journal = journal;
  run.header = header;
  run.total = total;
  run.mode = journal_mode(o);
  run.threads = o.threads;
  run.progress = !o.quiet && !o.run.json;
  run.label = label;
  if (!o.shard.empty()) {
    run.shard = shard_of(o);
    const long k = run.shard.index + 1, n = run.shard.count;
    // <stem>.journal.jsonl becomes <stem>.shard-K-of-N.journal.jsonl; the header names the shard and the command,
    // without the options that only say how to run it (--shard, --resume, --fresh), for `emff merge` to re-run.
    const std::string name = journal.filename().string();
    const std::string stem = name.substr(0, name.size() - std::string(".journal.jsonl").size());
    run.journal = journal.parent_path() / fmt::format("{}.shard-{}-of-{}.journal.jsonl", stem, k, n);
    std::vector<std::string> command;
    const std::vector<std::string>& arguments = command_arguments();
    for (std::size_t i = 0; i < arguments.size(); ++i) {
      const std::string& a = arguments[i];
      if (a == "--shard") {
        ++i;
      } else if (a.rfind("--shard=", 0) != 0 && a != "--resume" && a != "--fresh") {
        command.push_back(a);
      }
    }
    run.header["shard"] = {{"index", k}, {"count", n}, {"command", command}};
  }
  if (g_merging) {
    // emff merge re-runs the command on the merged journal: a task missing from it is the merge's failure, not work
    // to redo here.
    const ensemble::JournalContents merged = ensemble::Journal::read(journal);
    if (static_cast<long>(merged.records.size()) != total) {
      throw ensemble::JournalRefused(
          fmt::format("{} holds {} of the command's {} tasks: the shards merged are not "
                      "this command's",
                      journal.string(), merged.records.size(), total));
    }
  }
  std::vector<nlohmann::json> records = ensemble::run_ensemble(process_group(), run, task, &statistics);
  if (!o.shard.empty() && process_group().rank() == 0 && !o.run.json) {
    fmt::print("{}: shard {} of {}: {} {} computed, {} resumed; wrote {} (emff merge writes the outputs)\n",
               executable_name(), run.shard.index + 1, run.shard.count, statistics.computed, label, statistics.resumed,
               run.journal.string());
  }
  return records;
}

void require_replaceable_outputs(const std::filesystem::path& stem, const std::string& kind) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path json_path = stem.string() + ".json";
  bool ours = false;
  if (fs::is_regular_file(fs::symlink_status(json_path, ec))) {
    std::ifstream in(json_path);
    const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
    ours = j.is_object() && j.contains("kind") && j["kind"] == kind && j.contains("files");
  }
  for (const char* ext : {".json", ".csv", ".png", ".svg"}) {
    const fs::path p = stem.string() + ext;
    const fs::file_status status = fs::symlink_status(p, ec);
    if (!fs::exists(status)) continue;
    if (!fs::is_regular_file(status) || !ours) {
      throw std::invalid_argument(fmt::format(
          "{} exists and is not an output of an earlier emff {} (emff replaces only its own outputs); choose another "
          "--out, or move it away",
          p.string(), kind));
    }
  }
}

void refuse_option_conflicts(const CommandOptions& o, const std::vector<std::string>& keys, const std::string& what) {
  const std::pair<const char*, bool> options[] = {
      {"simulation.horizon_s", o.horizon_s > 0},
      {"simulation.relative_tolerance", o.rtol > 0},
      {"simulation.method", !o.method.empty()},
      {"simulation.jacobian", !o.jacobian.empty()},
      {"simulation.max_steps_per_output", CommandOptions::given(o.max_steps_given)},
      {"simulation.max_wall_time_s", CommandOptions::given(o.max_wall_time_given)},
      {"simulation.perturbation_size", CommandOptions::given(o.perturbation_given)},
      {"simulation.perturbation_seed", CommandOptions::given(o.seed_given)},
  };
  for (const std::string& key : keys) {
    for (const auto& [option_key, given] : options) {
      if (given && key == option_key) {
        throw std::invalid_argument(
            fmt::format("{} {} is also set by a command-line option, which would win over it; "
                        "give one of the two",
                        what, key));
      }
    }
  }
}

void write_ensemble_outputs(const EnsembleOptions& o, const std::filesystem::path& stem, nlohmann::json& summary,
                            const std::string& csv) {
  const std::filesystem::path json_path = stem.string() + ".json", csv_path = stem.string() + ".csv";
  summary["files"] = {{"json", json_path.string()}, {"csv", csv_path.string()}};
  if (!o.no_figures) {
    summary["files"]["png"] = stem.string() + ".png";
    summary["files"]["svg"] = stem.string() + ".svg";
  }
  sim::throw_if_cancelled("before the outputs were written");
  io::write_file_atomically(csv_path, csv);
  io::write_file_atomically(json_path, summary.dump(2) + "\n");
  if (!o.no_figures) {
    reproduction::render_ensemble_figure(reproduction::find_renderer(EMFF_PYTHON_EXECUTABLE), json_path, stem);
  }
}

std::string run_line(const ensemble::EnsembleRunStatistics& s, const std::string& label) {
  return fmt::format("{} thread(s) × {} process(es); {} {} computed, {} resumed from the journal; wall {:.2f} s",
                     s.threads, s.ranks, s.computed, label, s.resumed, s.wall_time_s);
}

}  // namespace emff::cli
