#include "ensemble_support.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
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
}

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
  return ensemble::run_ensemble(process_group(), run, task, &statistics);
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
