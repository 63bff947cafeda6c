// Conversions shared by the module's packages, and the exceptions emff raises in Python.
#include <fmt/format.h>
#include <pybind11/stl.h>

#include <cmath>
#include <numeric>

#include "bindings.hpp"
#include "emff/control/riccati.hpp"
#include "emff/ensemble/parallel_for.hpp"
#include "emff/io/output_error.hpp"
#include "emff/io/scenario.hpp"
#include "emff/sim/cancellation.hpp"

namespace emff::python {

namespace {
// Leaked on purpose: a static Python object would be released after the interpreter has finalized.
py::exception<io::ScenarioError>* g_scenario_error = nullptr;
py::exception<control::SlicotError>* g_design_error = nullptr;
}  // namespace

void bind_errors(py::module_& m) {
  // ValueError: a refused scenario is bad input, as a wrong argument is.
  g_scenario_error = new py::exception<io::ScenarioError>(m, "ScenarioError", PyExc_ValueError);
  g_design_error = new py::exception<control::SlicotError>(m, "DesignError", PyExc_RuntimeError);
  g_scenario_error->doc() =
      "A scenario refused: .source (= .file: the file or the override's origin), .line (0 when "
      "unknown), .key and .allowed; str() is the whole message";
  // RuntimeError: the Riccati solve failed numerically (SLICOT, or a solution above the residual bar).
  g_design_error->doc() =
      "The LQR design failed numerically (SLICOT SB02OD, or a Riccati solution that fails its "
      "residual or stability check); an unstabilizable system or bad weights raise ValueError";
  py::register_exception_translator([](std::exception_ptr p) {
    const py::handle scenario_error(g_scenario_error->ptr()), design_error(g_design_error->ptr());
    try {
      if (p) std::rethrow_exception(p);
    } catch (const io::ScenarioError& e) {
      py::object error = scenario_error(e.what());
      error.attr("source") = e.source();
      error.attr("file") = e.source();
      error.attr("line") = e.line();
      error.attr("key") = e.key();
      error.attr("allowed") = e.allowed();
      PyErr_SetObject(scenario_error.ptr(), error.ptr());
    } catch (const control::SlicotError& e) {
      py::object error = design_error(e.what());
      error.attr("routine") = e.routine();
      error.attr("info") = e.info();
      PyErr_SetObject(design_error.ptr(), error.ptr());
    } catch (const control::CareSolutionError& e) {
      py::object error = design_error(e.what());
      error.attr("relative_residual") = e.relative_residual();
      PyErr_SetObject(design_error.ptr(), error.ptr());
    } catch (const sim::Cancelled& e) {
      PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
    } catch (const io::OutputError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    }
  });
}

py::object to_python(const nlohmann::json& value) {
  static py::object& loads = *new py::object(py::module_::import("json").attr("loads"));  // leaked, as above
  return loads(value.dump());
}

namespace {

std::string toml_value(const py::handle& value, const std::string& key) {
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(value)) return py::str(value).cast<std::string>();
  if (py::isinstance<py::float_>(value)) {
    const double v = value.cast<double>();
    if (!std::isfinite(v)) throw py::value_error(fmt::format("set[\"{}\"]: {} is not finite", key, v));
    return fmt::format("{:.17g}", v);
  }
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    std::string out = "[";
    for (const py::handle item : value) out += (out.size() > 1 ? ", " : "") + toml_value(item, key);
    return out + "]";
  }
  // NumPy scalars and anything else that is a real number.
  if (py::hasattr(value, "__float__")) return toml_value(py::float_(value.attr("__float__")()), key);
  throw py::type_error(fmt::format("set[\"{}\"]: expected a number, bool, str or list, got {}", key,
                                   py::str(py::type::of(value)).cast<std::string>()));
}

}  // namespace

std::vector<io::Override> overrides_from(const py::object& set) {
  std::vector<io::Override> out;
  if (set.is_none()) return out;
  if (!py::isinstance<py::dict>(set)) throw py::type_error("set: expected a dict {\"dotted.key\": value}");
  for (const auto& [k, v] : set.cast<py::dict>()) {
    if (!py::isinstance<py::str>(k)) throw py::type_error("set: every key must be a str (a dotted scenario key)");
    const std::string key = k.cast<std::string>();
    const std::string value = toml_value(v, key);
    out.push_back(io::parse_override(key + "=" + value));
    out.back().origin = fmt::format("set {}={}", key, value);
  }
  return out;
}

std::optional<sim::NamedValues> named_start_from(const py::object& initial,
                                                 const std::optional<double>& offset_percent) {
  if (initial.is_none() && !offset_percent) return std::nullopt;
  sim::NamedValues start;
  if (!initial.is_none()) {
    if (!py::isinstance<py::dict>(initial)) {
      throw py::type_error(
          "initial: expected a dict {name: value} of start coordinates (the pair's emff.INITIAL_NAMES, a formation's "
          "<craft>.offset_x_m, ...; expansion_percent for both)");
    }
    for (const auto& [k, v] : initial.cast<py::dict>()) {
      if (!py::isinstance<py::str>(k)) throw py::type_error("initial: every key must be a str (a start coordinate)");
      const std::string name = k.cast<std::string>();
      if (py::isinstance<py::bool_>(v) ||
          (!py::isinstance<py::float_>(v) && !py::isinstance<py::int_>(v) && !py::hasattr(v, "__float__"))) {
        throw py::type_error(fmt::format("initial[\"{}\"]: expected a number, got {}", name,
                                         py::str(py::type::of(v)).cast<std::string>()));
      }
      const double value = py::reinterpret_borrow<py::object>(v).cast<double>();
      if (!std::isfinite(value)) throw py::value_error(fmt::format("initial[\"{}\"]: {} is not finite", name, value));
      start.emplace_back(name, value);
    }
  }
  if (offset_percent) {
    for (const auto& [name, value] : start) {
      if (name == "r" || name == sim::kExpansionAxis) {
        throw py::value_error(fmt::format("offset_percent and initial[\"{}\"] both set the offset; give one", name));
      }
    }
    start.emplace_back(sim::kExpansionAxis, checked(*offset_percent, "offset_percent", -1e6, 1e6));
  }
  return start;
}

py::dict start_to_dict(const sim::ClosedLoopPlant& plant, const Eigen::VectorXd& start, bool all) {
  py::dict out;
  for (int i = 0; i < plant.start_size(); ++i) {
    if (all || start(i) != 0.0) out[py::str(plant.start_names()[static_cast<std::size_t>(i)])] = start(i);
  }
  return out;
}

std::string axis_spec(const py::object& axis, const char* argument) {
  if (py::isinstance<py::str>(axis)) return axis.cast<std::string>();
  if (py::isinstance<py::tuple>(axis) || py::isinstance<py::list>(axis)) {
    const py::sequence s = axis.cast<py::sequence>();
    if (s.size() == 4) {
      return fmt::format("{}:{:.17g}:{:.17g}:{}", s[0].cast<std::string>(), s[1].cast<double>(), s[2].cast<double>(),
                         s[3].cast<long>());
    }
  }
  throw py::type_error(fmt::format("{}: expected (name, low, high, points) or \"NAME:LO:HI:N\"", argument));
}

double checked(double value, const char* argument, double low, double high) {
  if (!(std::isfinite(value) && value >= low && value <= high)) {
    throw py::value_error(fmt::format("{}: {} is outside [{:g}, {:g}]", argument, value, low, high));
  }
  return value;
}

void apply_run_arguments(const RunArguments& a, sim::RunOptions& options) {
  if (a.horizon_s) options.horizon_s = checked(*a.horizon_s, "horizon_s", 1e-3, 1e8);
  if (a.rtol) options.integrator.relative_tolerance = checked(*a.rtol, "rtol", 1e-14, 1e-2);
  if (a.perturbation) {
    options.perturbation.size = checked(*a.perturbation, "perturbation", 0.0, sim::kMaxPerturbationSize);
  }
  if (a.seed) {
    if (*a.seed < 0 || *a.seed > (1LL << 53)) throw py::value_error("seed: a whole number in [0, 2^53]");
    options.perturbation.seed = static_cast<std::uint64_t>(*a.seed);
  }
  if (a.t_eval) {
    const std::vector<double>& t = *a.t_eval;
    if (t.empty()) throw py::value_error("t_eval: no output times");
    if (!a.horizon_s) options.horizon_s = checked(t.back(), "t_eval[-1] (the horizon)", 1e-3, 1e8);
    if (t.back() != options.horizon_s) {
      throw py::value_error(
          fmt::format("t_eval ends at {:g} s but horizon_s is {:g} s; end it on the horizon (or "
                      "leave horizon_s out)",
                      t.back(), options.horizon_s));
    }
    if (t.front() != 0.0) throw py::value_error("t_eval must start at 0: every run starts there");
    options.output_times_s = t;
  }
}

const io::Scenario& scenario_of(const py::handle& object, const char* argument) {
  if (py::isinstance<PaperScenarioHandle>(object)) return object.cast<const PaperScenarioHandle&>().scenario;
  if (py::isinstance<FormationScenarioHandle>(object)) return object.cast<const FormationScenarioHandle&>().scenario;
  throw py::type_error(fmt::format("{}: expected an emff.Scenario or an emff.FormationScenario, got {}", argument,
                                   py::str(py::type::of(object)).cast<std::string>()));
}

py::object scenario_object(io::Scenario scenario) {
  if (scenario.is_pair()) return py::cast(PaperScenarioHandle{std::move(scenario)});
  return py::cast(FormationScenarioHandle{std::move(scenario)});
}

ensemble::ClosedLoopCase case_of(const py::object& target, const std::optional<std::string>& cost) {
  if (py::isinstance<ensemble::ClosedLoopCase>(target)) {
    const auto& c = target.cast<const ensemble::ClosedLoopCase&>();
    if (cost && *cost != c.level) {
      throw py::value_error(fmt::format("cost \"{}\" given with a design at \"{}\"", *cost, c.level));
    }
    return c;
  }
  if (!py::isinstance<PaperScenarioHandle>(target) && !py::isinstance<FormationScenarioHandle>(target)) {
    throw py::type_error("expected an emff.Scenario, an emff.FormationScenario or an emff.Design");
  }
  const io::Scenario& scenario = scenario_of(target);
  if (!scenario.closed_loop()) {
    throw py::value_error(
        fmt::format("{}: an open-loop formation has nothing to design; give it a [spin] and a [control] table "
                    "(docs/n-craft-control.md), or run it with simulate_formation",
                    scenario.common().source));
  }
  LongComputation computing;
  return ensemble::prepare_case(scenario, cost.value_or(""));
}

std::vector<nlohmann::json> run_all(long total, int threads, const std::function<nlohmann::json(long)>& task) {
  if (threads < 0) throw py::value_error("threads: a whole number >= 0 (0: all cores)");
  std::vector<long> indices(static_cast<std::size_t>(total));
  std::iota(indices.begin(), indices.end(), 0L);
  std::vector<nlohmann::json> records(static_cast<std::size_t>(total));
  {
    LongComputation computing;
    ensemble::parallel_for(indices, threads, [&](long i) {
      nlohmann::json record = task(i);
      record["index"] = i;
      records[static_cast<std::size_t>(i)] = std::move(record);
    });
  }
  return records;
}

}  // namespace emff::python

namespace emff::python {
namespace {

void request_cancellation_on_signal(int) { sim::request_cancellation(); }

bool on_main_thread() {
  const py::module_ threading = py::module_::import("threading");
  return threading.attr("current_thread")().is(threading.attr("main_thread")());
}

}  // namespace

LongComputation::LongComputation() : handler_installed_(on_main_thread()), release_() {
  if (!handler_installed_) return;
  sim::reset_cancellation();
  struct sigaction action {};
  action.sa_handler = request_cancellation_on_signal;
  sigemptyset(&action.sa_mask);
  if (sigaction(SIGINT, &action, &previous_) != 0) handler_installed_ = false;
}

LongComputation::~LongComputation() {
  if (handler_installed_) sigaction(SIGINT, &previous_, nullptr);
}

}  // namespace emff::python
