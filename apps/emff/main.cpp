// emff: dynamics and control of electromagnetic formation flight. Thin front end over the library.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <csignal>
#include <filesystem>
#include <iostream>
#include <new>

#include "commands.hpp"
#include "emff/control/riccati.hpp"
#include "emff/io/output_error.hpp"
#include "emff/sim/cancellation.hpp"
#include "emff/sim/cvode_integrator.hpp"
#include "emff/version.hpp"

namespace emff::cli {

void add_scenario_option(CLI::App* cmd, ScenarioOption& scenario) {
  scenario.option = cmd->add_option("--scenario", scenario.path, "Scenario TOML file (default: the paper's, embedded)");
}

io::Scenario load_scenario_option(const ScenarioOption& scenario) {
  if (scenario.given() && scenario.path.empty()) {
    throw std::invalid_argument("--scenario '': an empty path names no file (omit --scenario for the paper's)");
  }
  return scenario.given() ? io::load_scenario(scenario.path) : io::paper_scenario();
}

}  // namespace emff::cli

namespace {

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
  fmt::print(stderr, "emff: {}: {}\n", what, e.what());
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace emff::cli;
  CLI::App app{"emff: electromagnetic formation flight dynamics, linearization and control.\n"
               "Without --scenario every command runs the paper's parameters (scenarios/paper.toml).",
               "emff"};
  app.set_version_flag("--version", std::string("emff ") + emff::kVersion);
  app.require_subcommand(1);
  app.footer(
      "Exit codes: 0 success; 1 internal error (please report it); 2 bad input (a scenario or option refused with "
      "its cause); 3 numerical failure (solver or Riccati); 4 I/O or environment (a folder that cannot be written, a "
      "full disk, a missing or failing renderer); 5 partial result (emff reproduce wrote a report with failed steps "
      "marked); 130 interrupted (SIGINT or SIGTERM; partial outputs removed).");
  register_analyze(app);
  register_design(app);
  register_simulate(app);
  register_boundary(app);
  register_reproduce(app);
  install_signal_handlers();
  try {
    app.parse(argc, argv);
    // A signal that arrived after the command's last check (during its printing): the run still counts as stopped.
    emff::sim::throw_if_cancelled("after the command's work");
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : kExitBadInput;
  } catch (const emff::sim::Cancelled& e) {
    return report("stopped", e, kExitInterrupted);
  } catch (const PartialResult& e) {
    return report("partial result", e, kExitPartial);
  } catch (const emff::io::ScenarioError& e) {
    return report("scenario refused", e, kExitBadInput);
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
  } catch (const std::domain_error& e) {  // not an equilibrium, a chart singularity: the numerics went somewhere bad
    return report("numerical failure", e, kExitNumericalFailure);
  } catch (const std::exception& e) {
    return report("internal error (please report it with the command line)", e, kExitInternalError);
  }
  return 0;
}
