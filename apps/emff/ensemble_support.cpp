#include "ensemble_support.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "commands.hpp"
#include "emff/io/atomic_file.hpp"
#include "emff/io/simulation_output.hpp"
#include "emff/reproduction/renderer.hpp"
#include "emff/sim/cancellation.hpp"

namespace emff::cli {

void add_ensemble_options(CLI::App* cmd, EnsembleOptions& o, const std::string& default_out,
                          bool with_perturbation_seed) {
  add_common(cmd, o.run, with_perturbation_seed);
  o.run.out = default_out;
  cmd->add_option("--out", o.run.out, fmt::format("Folder of the journal, JSON, CSV and figure (default {})", default_out));
  cmd->add_option("--threads", o.threads, "Threads per process (default 0: all cores)")->check(CLI::Range(0, 4096));
  cmd->add_flag("--resume", o.resume, "Continue the journal of an interrupted run of the same command");
  cmd->add_flag("--fresh", o.fresh, "Discard an unfinished journal of an earlier run and start again");
  cmd->add_flag("--quiet", o.quiet, "No progress line on stderr (it is off anyway when stderr is not a terminal)");
  cmd->add_flag("--no-figures", o.no_figures, "Write the JSON and CSV only (no matplotlib figure)");
}

ensemble::Journal::Mode journal_mode(const EnsembleOptions& o) {
  if (o.resume && o.fresh) throw std::invalid_argument("--resume continues a journal and --fresh discards it: give one");
  return o.resume ? ensemble::Journal::Mode::kResume
                  : o.fresh ? ensemble::Journal::Mode::kFresh : ensemble::Journal::Mode::kNew;
}

nlohmann::json simulation_identity(const sim::SimulationOptions& s) {
  const sim::IntegratorOptions& i = s.integrator;
  return {
      {"initial", io::initial_deviation_to_json(s.initial)},
      {"perturbation", {{"size", s.perturbation.size}, {"seed", s.perturbation.seed}}},
      {"horizon_s", s.horizon_s},
      {"output_interval_s", s.output_interval_s},
      {"initial_output_interval_s", s.initial_output_interval_s},
      {"initial_output_until_s", s.initial_output_until_s},
      {"relative_tolerance", i.relative_tolerance},
      {"method", i.method == sim::Method::kBdf ? "bdf" : "adams"},
      {"jacobian", i.jacobian == sim::JacobianSource::kExact ? "exact" : "difference-quotient"},
      {"max_steps_per_output", i.max_steps},
      {"max_wall_time_s", i.max_wall_time_s},
      {"dipole_limit_Am2", s.limits.dipole_Am2 ? nlohmann::json(*s.limits.dipole_Am2) : nlohmann::json()},
      {"torque_limit_Nm", s.limits.torque_Nm ? nlohmann::json(*s.limits.torque_Nm) : nlohmann::json()},
      {"divergence", {{"radius_fraction", s.bounds.radius_fraction},
                      {"angle_rad", s.bounds.angle_rad},
                      {"rate_per_s", s.bounds.rate_per_s}}},
      {"convergence_fraction", s.convergence_fraction},
      {"settling_fraction", s.settling_fraction},
  };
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

std::string csv_cell(const nlohmann::json& value) {
  if (value.is_null()) return "";
  if (value.is_boolean()) return value.get<bool>() ? "true" : "false";
  if (value.is_number_float()) return fmt::format("{:.17g}", value.get<double>());
  if (value.is_number()) return value.dump();
  if (value.is_string()) return value.get<std::string>();
  return value.dump();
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
