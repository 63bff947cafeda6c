#pragma once
// The pieces of the Python module emff._core (python/emff): each bind_*.cpp registers one package of the library.
// Shared here: the conversions every package needs (JSON to Python objects, scenario overrides and initial
// deviations from dicts, checked numeric arguments).
#include <pybind11/pybind11.h>

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "emff/io/scenario_overrides.hpp"
#include "emff/sim/closed_loop_simulation.hpp"
#include "emff/sim/initial_deviation.hpp"

namespace emff::python {

namespace py = pybind11;

void bind_errors(py::module_& m);
void bind_scenarios(py::module_& m);
void bind_analysis(py::module_& m);
void bind_simulation(py::module_& m);
void bind_ensembles(py::module_& m);
void bind_formations(py::module_& m);
void bind_formation_control(py::module_& m);

/// A JSON value as the Python object json.loads would give (dict, list, str, float, int, bool, None).
py::object to_python(const nlohmann::json& value);

/// `set={"array.radius_m": 10.0, "lqr.input_weights[8]": 30}` as overrides, in the dict's order: numbers to 17
/// digits, booleans as TOML's, strings as given (TOML value syntax, or a bare string), lists and tuples as TOML arrays.
std::vector<io::Override> overrides_from(const py::object& set);

/// `initial={"alpha1": 0.05, "r_dot": 1e-4}` on top of `base`; a ValueError names an unknown key and lists the known
/// ones. `offset_percent` (the paper's radial offsets) sets r; giving both is refused.
sim::InitialDeviation initial_from(const py::object& initial, const std::optional<double>& offset_percent, double r0,
                                   const sim::InitialDeviation& base);

/// The deviation as {name: value} over the names whose value is not zero (all names with `all`).
py::dict initial_to_dict(const sim::InitialDeviation& deviation, bool all = false);

/// A map's axis given as "NAME:LO:HI:N" or as a tuple or list (name, low, high, points), as the CLI's text.
std::string axis_spec(const py::object& axis, const char* argument);

/// Refuses (ValueError naming `argument`) a value that is not finite or lies outside [low, high].
double checked(double value, const char* argument, double low, double high);

/// What the closed-loop functions share: the simulation settings a call may change (None keeps the scenario's).
struct RunArguments {
  std::optional<double> horizon_s, rtol, perturbation;
  std::optional<long long> seed;
  std::optional<std::vector<double>> t_eval;
};
/// Applies them with the CLI's ranges (horizon [1e-3, 1e8] s, rtol [1e-14, 1e-2], perturbation [0, 1e-3], seed a
/// whole number in [0, 2^53]); t_eval sets the output times (and the horizon to its last entry unless given).
void apply_run_arguments(const RunArguments& arguments, sim::SimulationOptions& options);

}  // namespace emff::python

#include "emff/io/formation_scenario.hpp"

namespace emff::python {

/// A formation scenario and the overrides it was read with (io::FormationScenario keeps the text as read), so that
/// with_overrides can add to them.
struct Formation {
  io::FormationScenario scenario;
  std::vector<io::Override> overrides;
};

}  // namespace emff::python

#include <csignal>

namespace emff::python {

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
