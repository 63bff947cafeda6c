#pragma once
// The pieces of the Python module emff._core (python/emff): each bind_*.cpp registers one package of the library.
// Shared here: the scenario handles, and the conversions every package needs (JSON to Python objects, scenario
// overrides and named starts from dicts, checked numeric arguments).
#include <pybind11/pybind11.h>

#include <csignal>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/io/scenario.hpp"
#include "emff/io/scenario_overrides.hpp"
#include "emff/sim/closed_loop_plant.hpp"
#include "emff/sim/run_options.hpp"

namespace emff::python {

namespace py = pybind11;

void bind_errors(py::module_& m);
void bind_scenarios(py::module_& m);
void bind_analysis(py::module_& m);
void bind_simulation(py::module_& m);
void bind_ensembles(py::module_& m);
void bind_formations(py::module_& m);

/// emff.Scenario: a scenario of the paper's kind. emff.FormationScenario: a formation's. Both hold the library's one
/// io::Scenario, so every closed-loop function takes either (scenario_of).
struct PaperScenarioHandle {
  io::Scenario scenario;
};
struct FormationScenarioHandle {
  io::Scenario scenario;
};
/// The scenario behind either handle; TypeError naming `argument` for anything else.
const io::Scenario& scenario_of(const py::handle& object, const char* argument = "scenario");
/// The handle of a scenario's kind.
py::object scenario_object(io::Scenario scenario);

/// The design given (checked against `cost`), or a scenario of either kind designed at `cost` (GIL released). TypeError
/// for anything else, ValueError for an open-loop formation.
ensemble::ClosedLoopCase case_of(const py::object& target, const std::optional<std::string>& cost);

/// A JSON value as the Python object json.loads would give (dict, list, str, float, int, bool, None).
py::object to_python(const nlohmann::json& value);

/// `set={"array.radius_m": 10.0, "lqr.input_weights[8]": 30}` as overrides, in the dict's order: numbers to 17
/// digits, booleans as TOML's, strings as given (TOML value syntax, or a bare string), lists and tuples as TOML arrays.
std::vector<io::Override> overrides_from(const py::object& set);

/// `initial={"alpha1": 0.05, "r_dot": 1e-4}` (the plant's start-axis names) as named start values, with
/// `offset_percent` as expansion_percent; nullopt when neither is given. TypeError or ValueError naming the entry.
std::optional<sim::NamedValues> named_start_from(const py::object& initial,
                                                 const std::optional<double>& offset_percent);

/// A start vector as {name: value} over its non-zero entries (all entries with `all`).
py::dict start_to_dict(const sim::ClosedLoopPlant& plant, const Eigen::VectorXd& start, bool all = false);

/// A map's axis given as "NAME:LO:HI:N" or as a tuple or list (name, low, high, points), as the CLI's text.
std::string axis_spec(const py::object& axis, const char* argument);

/// Refuses (ValueError naming `argument`) a value that is not finite or lies outside [low, high].
double checked(double value, const char* argument, double low, double high);

/// What the closed-loop functions share: the run settings a call may change (None keeps the scenario's).
struct RunArguments {
  std::optional<double> horizon_s, rtol, perturbation;
  std::optional<long long> seed;
  std::optional<std::vector<double>> t_eval;
};
/// Applies them with the CLI's ranges (horizon [1e-3, 1e8] s, rtol [1e-14, 1e-2], perturbation [0, 1e-2], seed a
/// whole number in [0, 2^53]); t_eval sets the output times (and the horizon to its last entry unless given).
void apply_run_arguments(const RunArguments& arguments, sim::RunOptions& options);

/// Runs `task(i)` for i < total on `threads` threads (0: all cores) with the GIL released; the records come back by
/// index, each with it.
std::vector<nlohmann::json> run_all(long total, int threads, const std::function<nlohmann::json(long)>& task);

/// Releases the GIL for a long computation and, on Python's main thread, lets Ctrl-C stop it: SIGINT then requests
/// the library's cooperative cancellation (the integrator checks it after every step), which ends the call with
/// KeyboardInterrupt; Python's own handler is restored afterwards.
class LongComputation {
 public:
  LongComputation();
  ~LongComputation();
  LongComputation(const LongComputation&) = delete;
  LongComputation& operator=(const LongComputation&) = delete;

 private:
  bool handler_installed_ = false;
  struct sigaction previous_ {};
  py::gil_scoped_release release_;  // last: the GIL is re-acquired after Python's handler is back
};

}  // namespace emff::python
