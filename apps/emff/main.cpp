// emff: dynamics and control of electromagnetic formation flight. Thin front end over the library.
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <new>
#include <string>

#include "commands.hpp"
#include "emff/control/riccati.hpp"
#include "emff/ensemble/journal.hpp"
#include "emff/io/output_error.hpp"
#include "emff/model/formation_trim.hpp"
#include "emff/sim/cancellation.hpp"
#include "emff/sim/cvode_integrator.hpp"
#include "emff/version.hpp"

namespace emff::cli {

void add_scenario_option(CLI::App* cmd, ScenarioOption& scenario) {
  scenario.option = cmd->add_option("--scenario", scenario.path, "Scenario TOML file (default: the paper's, embedded)");
  cmd->add_option("--set", scenario.set,
                  "Override one scenario key, KEY=VALUE with KEY a dotted path (array.radius_m, lqr.input_weights[8], "
                  "simulation.initial.alpha1) and VALUE in TOML syntax; repeatable, checked like the file");
}

std::vector<io::Override> ScenarioOption::overrides() const {
  std::vector<io::Override> out;
  for (const std::string& s : set) out.push_back(io::parse_override(s));
  return out;
}

io::Scenario load_scenario_option(const ScenarioOption& scenario) {
  if (scenario.given() && scenario.path.empty()) {
    throw std::invalid_argument("--scenario '': an empty path names no file (omit --scenario for the paper's)");
  }
  const std::vector<io::Override> overrides = scenario.overrides();
  if (scenario.given()) return io::load_scenario(scenario.path, overrides);
  return io::paper_scenario(overrides);
}

namespace {
ensemble::ProcessGroup* g_process_group = nullptr;
std::vector<std::string> g_command_arguments;
}  // namespace

ensemble::ProcessGroup& process_group() { return *g_process_group; }
const std::vector<std::string>& command_arguments() { return g_command_arguments; }
void set_command_arguments(int argc, char** argv) { g_command_arguments.assign(argv + 1, argv + argc); }

}  // namespace emff::cli

namespace {

/// Only rank 0 of an MPI job speaks: the other ranks hold the same errors.
bool g_silent_rank = false;

/// SIGINT and SIGTERM ask the running computation to stop: it unwinds, removes its partial outputs and exits with
/// kExitInterrupted. A second signal takes the default action at once (SA_RESETHAND). No SA_RESTART, so a wait for
/// the renderer returns and can pass the request on.
extern "C" void on_signal(int) { emff::sim::request_cancellation(); }

void install_signal_handlers() {
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

int report(const char* what, const std::exception& e, int code) {
  emff::ensemble::ProcessGroup& group = emff::cli::process_group();
  // A rank that fails before the ensemble's first collective releases the others (they would wait for ever).
  if (group.size() > 1 && !group.agreed()) group.agree(false);
  if (group.rank() == 0) {
    fmt::print(stderr, "{}: {}: {}\n", emff::cli::executable_name(), what, e.what());
  } else if (dynamic_cast<const emff::ensemble::PeerFailure*>(&e) == nullptr) {
    // Another rank's own failure (it may be the only one that failed: a file missing on one machine).
    fmt::print(stderr, "{} (rank {}): {}: {}\n", emff::cli::executable_name(), group.rank(), what, e.what());
  }
  return code;
}

/// Under an MPI job with more than one rank, only the ensemble commands run (split across the ranks); every other
/// command is refused before any work, so that K ranks never compute and write the same thing K times.
bool refuse_outside_ensembles(int argc, char** argv) {
  if (emff::cli::process_group().size() <= 1 || argc < 2) return false;
  const std::string command = argv[1];
  if (command == "roa" || command == "sweep" || command == "montecarlo" || command.rfind("-", 0) == 0) return false;
  if (!g_silent_rank) {
    fmt::print(stderr,
               "{}: invalid input: under mpirun only roa, sweep and montecarlo run (split across the {} ranks); "
               "run \"{}\" with emff\n",
               emff::cli::executable_name(), emff::cli::process_group().size(), command);
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace emff::cli;
  std::unique_ptr<emff::ensemble::ProcessGroup> group;
  try {
    group = make_process_group(argc, argv);
  } catch (const std::exception& e) {
    fmt::print(stderr, "{}: cannot start the processes: {}\n", executable_name(), e.what());
    return kExitEnvironment;
  }
  g_process_group = group.get();
  set_command_arguments(argc, argv);  // after MPI_Init, which may remove its own arguments
  g_silent_rank = group->rank() != 0;
  if (refuse_outside_ensembles(argc, argv)) return kExitBadInput;
  CLI::App app{
      "emff: electromagnetic formation flight dynamics, linearization and control.\n"
      "Without --scenario every command runs the paper's parameters (scenarios/paper.toml).",
      "emff"};
  app.set_version_flag("--version", std::string(executable_name()) + " " + emff::kVersion);
  app.require_subcommand(1);
  app.footer(
      "Exit codes: 0 success; 1 internal error (please report it); 2 bad input (a scenario or option refused with "
      "its cause); 3 numerical failure (solver or Riccati); 4 I/O or environment (a folder that cannot be written, a "
      "full disk, a missing or failing renderer); 5 partial result (emff reproduce wrote a report with failed steps "
      "marked); 130 interrupted (SIGINT or SIGTERM; partial outputs removed, an ensemble's journal kept for "
      "--resume).");
  register_analyze(app);
  register_design(app);
  register_simulate(app);
  register_boundary(app);
  register_reproduce(app);
  register_ensembles(app);
  register_near_field(app);
  register_merge(app);
  install_signal_handlers();
  try {
    app.parse(argc, argv);
    // A signal that arrived after the command's last check (during its printing): the run still counts as stopped.
    emff::sim::throw_if_cancelled("after the command's work");
  } catch (const CLI::ParseError& e) {
    if (group->size() > 1 && !group->agreed()) group->agree(false);
    if (g_silent_rank) return e.get_exit_code() == 0 ? 0 : kExitBadInput;
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  } catch (const emff::sim::Cancelled& e) {
    return report("stopped", e, kExitInterrupted);
  } catch (const PartialResult& e) {
    return report("partial result", e, kExitPartial);
  } catch (const emff::io::ScenarioError& e) {
    return report("scenario refused", e, kExitBadInput);
  } catch (const emff::ensemble::JournalRefused& e) {
    return report("journal refused", e, kExitBadInput);
  } catch (const emff::ensemble::PeerFailure& e) {
    return report("stopped", e, kExitEnvironment);
  } catch (const std::invalid_argument& e) {
    return report("invalid input", e, kExitBadInput);
  } catch (const emff::io::OutputError& e) {
    return report("I/O or environment error", e, kExitEnvironment);
  } catch (const std::filesystem::filesystem_error& e) {
    return report("I/O or environment error", e, kExitEnvironment);
  } catch (const std::ios_base::failure& e) {
    return report("I/O or environment error", e, kExitEnvironment);
  } catch (const std::bad_alloc& e) {
    return report("out of memory", e, kExitEnvironment);
  } catch (const NumericalFailure& e) {
    return report("numerical failure", e, kExitNumericalFailure);
  } catch (const emff::sim::IntegrationError& e) {
    return report("numerical failure", e, kExitNumericalFailure);
  } catch (const emff::control::SlicotError& e) {
    return report("numerical failure", e, kExitNumericalFailure);
  } catch (const emff::control::CareSolutionError& e) {
    return report("numerical failure", e, kExitNumericalFailure);
  } catch (const emff::model::FormationTrimError& e) {  // the array as given has no steady spin: the input's fault
    return report("no steady spin", e, kExitBadInput);
  } catch (const std::domain_error& e) {  // not an equilibrium, a chart singularity: the numerics went somewhere bad
    return report("numerical failure", e, kExitNumericalFailure);
  } catch (const std::exception& e) {
    return report("internal error (please report it with the command line)", e, kExitInternalError);
  }
  return 0;
}
