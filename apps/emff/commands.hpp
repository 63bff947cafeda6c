#pragma once
// Subcommands of the emff command line. Each registers itself on the app; the library does the work.
#include <CLI/CLI.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "emff/ensemble/process_group.hpp"
#include "emff/io/scenario.hpp"

namespace emff::cli {

/// Exit codes (README): 0 success, 1 internal error, 2 bad input (scenario, options), 3 numerical failure, 4 I/O or
/// environment, 5 partial result, 130 interrupted.
inline constexpr int kExitInternalError = 1;
inline constexpr int kExitBadInput = 2;
inline constexpr int kExitNumericalFailure = 3;
inline constexpr int kExitEnvironment = 4;
inline constexpr int kExitPartial = 5;
inline constexpr int kExitInterrupted = 130;

/// A command finished with some of its work failed (emff reproduce: the report is complete but for marked steps).
class PartialResult : public std::runtime_error {
 public:
  explicit PartialResult(const std::string& what) : std::runtime_error(what) {}
};

/// The solver could not finish a run the command was asked for (its outputs up to there are written): exit 3.
class NumericalFailure : public std::runtime_error {
 public:
  explicit NumericalFailure(const std::string& what) : std::runtime_error(what) {}
};

/// --scenario FILE: where it goes, and whether it was given (an empty path given is refused, never the default).
/// --set KEY=VALUE (repeatable): overrides applied to the scenario before it is checked (docs/ensembles.md).
struct ScenarioOption {
  std::string path;
  std::vector<std::string> set;
  CLI::Option* option = nullptr;
  [[nodiscard]] bool given() const { return option != nullptr && option->count() > 0; }
  /// The parsed --set overrides (ScenarioError for a malformed one).
  [[nodiscard]] std::vector<io::Override> overrides() const;
};
void add_scenario_option(CLI::App* cmd, ScenarioOption& scenario);

/// Loads --scenario FILE (either kind) when it was given (an empty path is refused), else the embedded paper scenario,
/// with the --set overrides applied and checked like the file.
io::Scenario load_scenario_option(const ScenarioOption& scenario);

/// The processes this executable runs on: emff has one; emff-mpi has the ranks mpirun or srun started
/// (process_group_single.cpp or process_group_mpi.cpp, one per executable). Made once, at the start of main.
std::unique_ptr<ensemble::ProcessGroup> make_process_group(int& argc, char**& argv);
/// The group main made.
ensemble::ProcessGroup& process_group();
/// "emff" or "emff-mpi".
const char* executable_name();
/// The command line main was given, without the program's name (what a shard's journal records for `emff merge`).
const std::vector<std::string>& command_arguments();

void register_analyze(CLI::App& app);
void register_design(CLI::App& app);
void register_simulate(CLI::App& app);
void register_merge(CLI::App& app);
void register_boundary(CLI::App& app);
void register_reproduce(CLI::App& app);
void register_ensembles(CLI::App& app);   // roa, sweep, montecarlo (ensemble_commands.cpp)
void register_near_field(CLI::App& app);  // near_field_command.cpp

}  // namespace emff::cli
