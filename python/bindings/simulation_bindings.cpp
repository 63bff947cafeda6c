// The nonlinear closed loop as an ODE (for SciPy), closed-loop runs with the linear response beside them, and the
// stability boundary scan: the same functions and the same JSON as `emff simulate` and `emff boundary`.
#include <fmt/format.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/io/simulation_output.hpp"
#include "emff/sim/closed_loop.hpp"
#include "emff/sim/stability_boundary.hpp"

namespace emff::python {
namespace {

using StateVector = model::StateVector<double>;

StateVector state_argument(const Eigen::VectorXd& x) {
  if (x.size() != model::kNumStates) {
    throw py::value_error(fmt::format("x: expected the {} model states, got {}", model::kNumStates, x.size()));
  }
  return StateVector(x);
}

/// A finished closed-loop run, with what names it.
struct Run {
  sim::SimulationResult result;
  std::string cost;
  std::string source;
  double r0 = 0.0;
};

py::dict peaks_dict(const sim::Peaks& p) {
  auto entry = [](const sim::Peak& peak) { return py::make_tuple(peak.value, peak.time_s); };
  py::dict inputs, deviations;
  for (int i = 0; i < model::kNumInputs; ++i)
    inputs[model::input_name(i)] = entry(p.input[static_cast<std::size_t>(i)]);
  for (int i = 0; i < linear::kPaperStates; ++i) {
    deviations[py::str(linear::paper_state_name(i))] = entry(p.deviation[static_cast<std::size_t>(i)]);
  }
  py::dict out;
  out["input"] = inputs;
  out["deviation"] = deviations;
  out["wheel_momentum"] = py::make_tuple(entry(p.wheel_momentum[0]), entry(p.wheel_momentum[1]));
  out["max_dipole_Am2"] = p.max_dipole_Am2();
  out["max_torque_Nm"] = p.max_torque_Nm();
  out["samples"] = p.samples;
  return out;
}

/// The scenario's design at `cost`, or the design given (whose level `cost` must then name, if given).
ensemble::ClosedLoopCase case_of(const py::object& target, const std::optional<std::string>& cost) {
  if (py::isinstance<ensemble::ClosedLoopCase>(target)) {
    const auto& c = target.cast<const ensemble::ClosedLoopCase&>();
    if (cost && *cost != c.level) {
      throw py::value_error(fmt::format("cost \"{}\" given with a design at \"{}\"", *cost, c.level));
    }
    return c;
  }
  if (!py::isinstance<io::Scenario>(target)) {
    throw py::type_error("expected an emff.Scenario (paper kind) or an emff.Design");
  }
  const auto& scenario = target.cast<const io::Scenario&>();
  LongComputation computing;
  return ensemble::prepare_case(scenario, cost.value_or(""));
}

}  // namespace

void bind_simulation(py::module_& m) {
  py::class_<sim::ClosedLoop>(m, "ClosedLoop",
                              "The nonlinear closed loop u = u0 - K (x - x0(t)) on the two-craft model (22 states: q "
                              "then q̇, the model's order), for any ODE solver")
      .def(
          "rhs",
          [](const sim::ClosedLoop& l, double t, const Eigen::VectorXd& x) {
            return Eigen::VectorXd(l.state_derivative<double>(t, state_argument(x)));
          },
          py::arg("t"), py::arg("x"), "ẋ = f(t, x)")
      .def(
          "jacobian",
          [](const sim::ClosedLoop& l, double t, const Eigen::VectorXd& x) {
            return Eigen::MatrixXd(l.jacobian(t, state_argument(x)));
          },
          py::arg("t"), py::arg("x"), "∂f/∂x (22×22), exact (AutoDiff)")
      .def(
          "input",
          [](const sim::ClosedLoop& l, double t, const Eigen::VectorXd& x) {
            return Eigen::VectorXd(l.input<double>(t, state_argument(x)));
          },
          py::arg("t"), py::arg("x"), "The applied u (12, after any saturation)")
      .def(
          "deviation",
          [](const sim::ClosedLoop& l, double t, const Eigen::VectorXd& x) {
            return Eigen::VectorXd(l.deviation<double>(t, state_argument(x)));
          },
          py::arg("t"), py::arg("x"), "Δx on the 18 paper states (STATE_NAMES order)")
      .def(
          "initial_state",
          [](const sim::ClosedLoop& l, const py::object& initial, const std::optional<double>& offset_percent) {
            const sim::InitialDeviation d = initial_from(initial, offset_percent, l.trim().radius_m, {});
            return Eigen::VectorXd(sim::initial_state(l.trim(), d));
          },
          py::arg("initial") = py::none(), py::arg("offset_percent") = py::none(),
          "x0(0) plus a deviation {name: value} (INITIAL_NAMES), no perturbation")
      .def_property_readonly("trim", &sim::ClosedLoop::trim)
      .def_property_readonly("K", [](const sim::ClosedLoop& l) { return Eigen::MatrixXd(l.gain()); })
      .def_property_readonly(
          "state_scale", [](const sim::ClosedLoop& l) { return sim::closed_loop_state_scales(l.trim()); },
          "The natural size of each of the 22 states: emff's absolute tolerances are rtol times these");

  py::class_<Run>(m, "Simulation", "A closed-loop run from one start (Sec. V): nonlinear beside linear")
      .def_property_readonly(
          "t", [](const Run& r) { return r.result.times_s; }, "Output times (s)")
      .def_property_readonly(
          "x", [](const Run& r) { return r.result.nonlinear_deviation; },
          "18 × k nonlinear deviations, STATE_NAMES order (m, rad, m/s, rad/s)")
      .def_property_readonly(
          "u", [](const Run& r) { return r.result.nonlinear_input; },
          "12 × k applied inputs (A·m², N·m), INPUT_NAMES order")
      .def_property_readonly(
          "wheel_momenta_Nms", [](const Run& r) { return r.result.wheel_momenta_Nms; },
          "2 × k RW-3 momenta h_A, h_B (N·m·s)")
      .def_property_readonly(
          "state", [](const Run& r) { return r.result.nonlinear_state; }, "22 × k full model state")
      .def_property_readonly(
          "x_linear",
          [](const Run& r) -> py::object {
            if (r.result.linear_deviation.size() == 0) return py::none();
            return py::cast(r.result.linear_deviation);
          },
          "18 × k deviations of the linear closed loop (matrix exponential), or None")
      .def_property_readonly(
          "u_linear",
          [](const Run& r) -> py::object {
            if (r.result.linear_input.size() == 0) return py::none();
            return py::cast(r.result.linear_input);
          },
          "12 × k, u0 - K Δx_linear, or None")
      .def_property_readonly("converged", [](const Run& r) { return r.result.outcome.converged(); })
      .def_property_readonly(
          "outcome", [](const Run& r) { return sim::to_string(r.result.outcome.verdict); },
          "converged, diverged, unstable_equilibrium, not_settled, step_limit, time_limit or "
          "solver_failure")
      .def_property_readonly(
          "verdict_class", [](const Run& r) { return sim::to_string(sim::classify(r.result.outcome.verdict)); },
          "pass, fail or unresolved")
      .def_property_readonly("diverged_at_s", [](const Run& r) { return r.result.outcome.diverged_at_s; })
      .def_property_readonly("first_failing_dof",
                             [](const Run& r) -> py::object {
                               if (r.result.outcome.first_failing_dof.empty()) return py::none();
                               return py::str(r.result.outcome.first_failing_dof);
                             })
      .def_property_readonly(
          "settling_time_s", [](const Run& r) { return r.result.outcome.settling_time_s; },
          "2 % settling time over the dense output, or None")
      .def_property_readonly("final_time_s", [](const Run& r) { return r.result.final_time_s; })
      .def_property_readonly("final_deviation", [](const Run& r) { return Eigen::VectorXd(r.result.final_deviation); })
      .def_property_readonly("final_wheel_momenta_Nms",
                             [](const Run& r) { return Eigen::VectorXd(r.result.final_wheel_momenta_Nms); })
      .def_property_readonly(
          "initial", [](const Run& r) { return initial_to_dict(r.result.initial); },
          "The start used (with the seeded perturbation), non-zero entries")
      .def_property_readonly(
          "peaks", [](const Run& r) { return peaks_dict(r.result.peaks); },
          "Peaks over the dense output of every step: {name: (value, time_s)}")
      .def_property_readonly("wall_time_s", [](const Run& r) { return r.result.wall_time_s; })
      .def_property_readonly("cost", [](const Run& r) { return r.cost; })
      .def_property_readonly(
          "summary",
          [](const Run& r) {
            nlohmann::json j = io::simulation_summary_json(r.result, r.cost);
            j["scenario"] = r.source;
            j["radial_offset_percent"] = 100.0 * r.result.options.initial.values(model::kR) / r.r0;
            return to_python(j);
          },
          "`emff simulate --json` as a dict (without the files it wrote)")
      .def(
          "csv", [](const Run& r) { return io::simulation_csv(r.result); },
          "The time series as `emff simulate` writes them (CSV text)")
      .def("__repr__", [](const Run& r) {
        return fmt::format("<emff.Simulation {} after {:g} s, {} outputs, cost \"{}\">",
                           sim::to_string(r.result.outcome.verdict), r.result.final_time_s, r.result.times_s.size(),
                           r.cost);
      });

  m.def(
      "_simulate_closed_loop",
      [](const py::object& target, const std::optional<std::string>& cost, const py::object& initial,
         const std::optional<double>& offset_percent, const std::optional<double>& horizon_s,
         const std::optional<std::vector<double>>& t_eval, const std::optional<double>& rtol,
         const std::optional<double>& perturbation, const std::optional<long long>& seed, bool linear) {
        const ensemble::ClosedLoopCase c = case_of(target, cost);
        sim::SimulationOptions options = c.scenario.simulation;
        apply_run_arguments({horizon_s, rtol, perturbation, seed, t_eval}, options);
        const double r0 = c.scenario.parameters.radius_m;
        const bool start_given = !initial.is_none() || offset_percent;
        options.initial = start_given ? initial_from(initial, offset_percent, r0, {})
                                      : c.scenario.initial_deviation.value_or(sim::InitialDeviation::radial(0.10 * r0));
        options.linear = linear;
        Run run{{}, c.level, c.scenario.source, r0};
        {
          LongComputation computing;
          run.result = sim::simulate_closed_loop(c.loop, c.linearization, options);
        }
        return run;
      },
      py::arg("target"), py::arg("cost"), py::arg("initial"), py::arg("offset_percent"), py::arg("horizon_s"),
      py::arg("t_eval"), py::arg("rtol"), py::arg("perturbation"), py::arg("seed"), py::arg("linear"));

  m.def(
      "boundary",
      [](const py::object& target, const std::optional<std::string>& cost, const py::object& initial,
         const std::optional<double>& low_percent, const std::optional<double>& high_percent, double step_percent,
         double precision_percent, const std::optional<double>& horizon_s, const std::optional<double>& rtol,
         const std::optional<double>& perturbation, const std::optional<long long>& seed) {
        const ensemble::ClosedLoopCase c = case_of(target, cost);
        sim::SimulationOptions options = c.scenario.simulation;
        apply_run_arguments({horizon_s, rtol, perturbation, seed, std::nullopt}, options);
        if (!initial.is_none()) {
          options.initial = initial_from(initial, std::nullopt, c.scenario.parameters.radius_m, {});
          if (options.initial.values(model::kR) != 0.0) {
            throw py::value_error("boundary scans the radial offset itself: initial may set the other deviations");
          }
        }
        sim::BoundaryScanOptions scan;
        if (low_percent) scan.low_percent = checked(*low_percent, "low_percent", -1e3, 1e3);
        if (high_percent) scan.high_percent = checked(*high_percent, "high_percent", -1e3, 1e3);
        scan.grid_step_percent = checked(step_percent, "step_percent", 1e-3, 100.0);
        scan.precision_percent = checked(precision_percent, "precision_percent", 1e-6, 50.0);
        sim::BoundaryScan b;
        {
          LongComputation computing;
          b = sim::scan_stability_boundary(c.loop, c.linearization, options, scan);
        }
        nlohmann::json j = io::boundary_json(b, c.level, options.perturbation);
        j["scenario"] = c.scenario.source;
        return to_python(j);
      },
      py::arg("scenario"), py::arg("cost") = py::none(), py::arg("initial") = py::none(),
      py::arg("low_percent") = py::none(), py::arg("high_percent") = py::none(), py::arg("step_percent") = 2.5,
      py::arg("precision_percent") = 0.5, py::arg("horizon_s") = py::none(), py::arg("rtol") = py::none(),
      py::arg("perturbation") = py::none(), py::arg("seed") = py::none(),
      "The stability boundary in the initial radial offset (`emff boundary --json` as a dict): a scan over the whole "
      "range, every change of verdict bisected, beside the final-equilibrium prediction");
}

}  // namespace emff::python
