// The nonlinear closed loop of either kind as an ODE (for SciPy), closed-loop runs with the linear response beside
// them, and the stability boundary scan: the same functions and the same JSON as `emff simulate` and `emff boundary`.
#include <fmt/format.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "emff/ensemble/parallel_for.hpp"
#include "emff/io/boundary_output.hpp"
#include "emff/io/run_output.hpp"
#include "emff/sim/boundary_scan.hpp"
#include "emff/sim/closed_loop_run.hpp"
#include "emff/sim/pair_plant.hpp"

namespace emff::python {
namespace {

using PlantPointer = std::shared_ptr<const sim::ClosedLoopPlant>;

Eigen::VectorXd state_argument(const sim::ClosedLoopPlant& plant, const Eigen::VectorXd& x) {
  if (x.size() != plant.state_size()) {
    throw py::value_error(fmt::format("x: expected the {} model states, got {}", plant.state_size(), x.size()));
  }
  return x;
}

/// A finished closed-loop run, with what names it.
struct Run {
  PlantPointer plant;
  io::Scenario scenario;
  std::string cost;
  sim::RunResult result;
};

py::object optional_matrix(const Eigen::MatrixXd& m) { return m.size() == 0 ? py::none() : py::cast(m); }

py::dict peaks_dict(const sim::ClosedLoopPlant& plant, const sim::Peaks& p) {
  auto entry = [](const sim::Peak& peak) { return py::make_tuple(peak.value, peak.time_s); };
  py::dict inputs, deviations;
  const auto& channels = plant.input_channels();
  for (std::size_t i = 0; i < channels.size(); ++i) inputs[py::str(channels[i].name)] = entry(p.inputs[i]);
  const auto& names = plant.deviation_names();
  for (std::size_t i = 0; i < names.size(); ++i) deviations[py::str(names[i])] = entry(p.deviations[i]);
  py::list wheels;
  for (const auto& w : p.wheel_momenta) wheels.append(entry(w));
  py::dict out;
  out["input"] = inputs;
  out["deviation"] = deviations;
  out["wheel_momentum"] = py::tuple(wheels);
  out["max_dipole_Am2"] = p.max_dipole_Am2;
  out["max_torque_Nm"] = p.max_torque_Nm;
  out["samples"] = p.samples;
  return out;
}

nlohmann::json summary_of(const Run& r) { return io::run_summary_json(r.scenario, r.cost, *r.plant, r.result); }

std::vector<std::string> names_of_inputs(const sim::ClosedLoopPlant& plant) {
  std::vector<std::string> names;
  for (const auto& c : plant.input_channels()) names.push_back(c.name);
  return names;
}

}  // namespace

void bind_simulation(py::module_& m) {
  // pybind11 holds no pointers to const: the plant is immutable through this class all the same.
  py::class_<sim::ClosedLoopPlant, std::shared_ptr<sim::ClosedLoopPlant>>(
      m, "ClosedLoop",
      "A nonlinear closed loop (the law u = u0 - K Δx, saturation included) on its plant, for any ODE solver: the "
      "paper's pair (22 states: q then q̇, the model's order) or a formation (16 per craft)")
      .def(
          "rhs",
          [](const sim::ClosedLoopPlant& p, double t, const Eigen::VectorXd& x) {
            Eigen::VectorXd xdot(p.state_size());
            p.system().rhs(t, state_argument(p, x), xdot);
            return xdot;
          },
          py::arg("t"), py::arg("x"), "ẋ = f(t, x)")
      .def(
          "jacobian",
          [](const sim::ClosedLoopPlant& p, double t, const Eigen::VectorXd& x) {
            Eigen::MatrixXd J = Eigen::MatrixXd::Zero(p.state_size(), p.state_size());
            p.system().jacobian(t, state_argument(p, x), J);
            return J;
          },
          py::arg("t"), py::arg("x"), "∂f/∂x, exact (AutoDiff)")
      .def(
          "input",
          [](const sim::ClosedLoopPlant& p, double t, const Eigen::VectorXd& x) {
            Eigen::VectorXd u(static_cast<Eigen::Index>(p.input_channels().size()));
            p.input(t, state_argument(p, x), u);
            return u;
          },
          py::arg("t"), py::arg("x"), "The applied u (after any saturation), input_names order")
      .def(
          "deviation",
          [](const sim::ClosedLoopPlant& p, double t, const Eigen::VectorXd& x) {
            Eigen::VectorXd z(p.deviation_size());
            p.deviation(t, state_argument(p, x), z);
            return z;
          },
          py::arg("t"), py::arg("x"), "Δx (the pair's 18 paper states in STATE_NAMES order; a formation's chart)")
      .def(
          "initial_state",
          [](const sim::ClosedLoopPlant& p, const py::object& initial, const std::optional<double>& offset_percent) {
            const auto named = named_start_from(initial, offset_percent);
            return p.initial_state(named ? p.start(*named) : Eigen::VectorXd::Zero(p.start_size()));
          },
          py::arg("initial") = py::none(), py::arg("offset_percent") = py::none(),
          "The nominal state at t = 0 plus a start {name: value} (start_names), no perturbation")
      .def_property_readonly(
          "trim",
          [](const sim::ClosedLoopPlant& p) {
            const auto* pair = dynamic_cast<const sim::PairPlant*>(&p);
            if (!pair) throw py::attribute_error("ClosedLoop.trim: the pair's (a formation's is Design.trim)");
            return pair->trim();
          })
      .def_property_readonly(
          "K", [](const sim::ClosedLoopPlant& p) { return p.deviation_gain(); }, "K on Δx: u = u0 - K Δx")
      .def_property_readonly(
          "state_scale", [](const sim::ClosedLoopPlant& p) { return p.state_scales(); },
          "The natural size of each state: emff's absolute tolerances are rtol times these")
      .def_property_readonly("deviation_names", &sim::ClosedLoopPlant::deviation_names)
      .def_property_readonly("start_names", &sim::ClosedLoopPlant::start_names)
      .def_property_readonly("input_names", [](const sim::ClosedLoopPlant& p) { return names_of_inputs(p); })
      .def_property_readonly("craft_names", &sim::ClosedLoopPlant::craft_names);

  py::class_<Run>(m, "Simulation",
                  "A closed-loop run from one start (Sec. V): nonlinear beside linear, on the pair or a formation")
      .def_property_readonly(
          "t", [](const Run& r) { return r.result.times_s; }, "Output times (s)")
      .def_property_readonly(
          "x", [](const Run& r) { return r.result.deviation; },
          "Deviations × k (the pair: 18 in STATE_NAMES order; a formation: its chart, deviation_names order)")
      .def_property_readonly(
          "z", [](const Run& r) { return r.result.deviation; }, "The same as x (a formation's chart deviation)")
      .def_property_readonly(
          "u", [](const Run& r) { return r.result.inputs; }, "Applied inputs × k (A·m², N·m), input_names order")
      .def_property_readonly(
          "wheel_momenta_Nms", [](const Run& r) { return r.result.wheel_momenta_Nms; },
          "The momentum-storing wheels' momenta × k (N·m·s; the pair's h_A, h_B)")
      .def_property_readonly(
          "state", [](const Run& r) { return r.result.states; }, "The full model state × k")
      .def_property_readonly(
          "states", [](const Run& r) { return r.result.states; }, "The same as state")
      .def_property_readonly(
          "x_linear", [](const Run& r) { return optional_matrix(r.result.linear_deviation); },
          "Deviations × k of the linear closed loop (matrix exponential), or None")
      .def_property_readonly(
          "z_linear", [](const Run& r) { return optional_matrix(r.result.linear_deviation); }, "The same as x_linear")
      .def_property_readonly(
          "u_linear", [](const Run& r) { return optional_matrix(r.result.linear_inputs); },
          "u0 - K Δx_linear × k, or None")
      .def_property_readonly("converged", [](const Run& r) { return r.result.outcome.converged(); })
      .def_property_readonly(
          "outcome", [](const Run& r) { return sim::to_string(r.result.outcome.verdict); },
          "converged, diverged, limit_exceeded, unstable_equilibrium, not_settled, step_limit, time_limit or "
          "solver_failure")
      .def_property_readonly(
          "cause", [](const Run& r) { return to_python(io::cause_json(r.result.outcome.cause)); },
          "Why the run failed ({kind, detail, bound, ...}; docs/simulation.md, 'Causes'), or None")
      .def_property_readonly(
          "limits_exceeded", [](const Run& r) { return to_python(io::limits_exceeded_json(r.result.limits_exceeded)); },
          "Each deviation limit the run exceeded: {bound, kind, limit, unit, peak, at_s, first_s, duration_s, "
          "beyond_at_end}")
      .def_property_readonly(
          "verdict_class", [](const Run& r) { return sim::to_string(sim::classify(r.result.outcome.verdict)); },
          "pass, fail or unresolved")
      .def_property_readonly("diverged_at_s", [](const Run& r) { return r.result.outcome.diverged_at_s; })
      .def_property_readonly(
          "first_failing_bound",
          [](const Run& r) -> py::object {
            if (r.result.outcome.first_failing_bound.empty()) return py::none();
            return py::str(r.result.outcome.first_failing_bound);
          },
          "The divergence bound crossed first, or None")
      .def_property_readonly(
          "first_failing_dof",
          [](const Run& r) -> py::object {
            if (r.result.outcome.first_failing_bound.empty()) return py::none();
            return py::str(r.result.outcome.first_failing_bound);
          },
          "The older name of first_failing_bound (for one release)")
      .def_property_readonly(
          "settling_time_s", [](const Run& r) { return r.result.outcome.settling_time_s; },
          "2 % settling time over the dense output, or None")
      .def_property_readonly("final_time_s", [](const Run& r) { return r.result.final_time_s; })
      .def_property_readonly("final_deviation", [](const Run& r) { return r.result.final_deviation; })
      .def_property_readonly("final_wheel_momenta_Nms", [](const Run& r) { return r.result.final_wheel_momenta_Nms; })
      .def_property_readonly(
          "initial", [](const Run& r) { return start_to_dict(*r.plant, r.result.start); },
          "The start used (with the seeded perturbation), its non-zero entries by name")
      .def_property_readonly(
          "initial_deviation", [](const Run& r) { return r.result.start; },
          "The start used (with the seeded perturbation), start_names order")
      .def_property_readonly(
          "peaks", [](const Run& r) { return peaks_dict(*r.plant, r.result.peaks); },
          "Peaks over the dense output of every step: {name: (value, time_s)}")
      .def_property_readonly("deviation_names", [](const Run& r) { return r.plant->deviation_names(); })
      .def_property_readonly("start_names", [](const Run& r) { return r.plant->start_names(); })
      .def_property_readonly("input_names", [](const Run& r) { return names_of_inputs(*r.plant); })
      .def_property_readonly("wall_time_s", [](const Run& r) { return r.result.wall_time_s; })
      .def_property_readonly("cost", [](const Run& r) { return r.cost; })
      .def_property_readonly(
          "summary", [](const Run& r) { return to_python(summary_of(r)); },
          "`emff simulate --json` as a dict (without the files it wrote)")
      .def(
          "csv", [](const Run& r) { return io::run_csv(*r.plant, r.result); },
          "The time series as `emff simulate` writes them (CSV text)")
      .def("__repr__", [](const Run& r) {
        return fmt::format("<emff.Simulation {} after {:g} s, {} outputs, cost \"{}\">",
                           sim::to_string(r.result.outcome.verdict), r.result.final_time_s, r.result.times_s.size(),
                           r.cost);
      });

  m.def(
      "_simulate_closed_loop",
      [](const py::object& target, const std::optional<std::string>& cost, const py::object& initial,
         const std::optional<double>& offset_percent, const std::optional<Eigen::VectorXd>& start,
         const std::optional<double>& horizon_s, const std::optional<std::vector<double>>& t_eval,
         const std::optional<double>& rtol, const std::optional<double>& perturbation,
         const std::optional<long long>& seed, bool linear) {
        const ensemble::ClosedLoopCase c = case_of(target, cost);
        sim::RunOptions options = c.run_options();
        apply_run_arguments({horizon_s, rtol, perturbation, seed, t_eval}, options);
        const std::optional<sim::NamedValues> named = named_start_from(initial, offset_percent);
        if (start && named) throw py::value_error("start and initial (or offset_percent) both give the start");
        if (start && start->size() != c.plant->start_size()) {
          throw py::value_error(fmt::format("start: expected {} start coordinates (start_names), got {}",
                                            c.plant->start_size(), start->size()));
        }
        options.start = start ? *start : named ? c.plant->start(*named) : c.default_start();
        options.linear = linear;
        Run run{c.plant, c.scenario, c.level, {}};
        {
          LongComputation computing;
          run.result = sim::run_closed_loop(*c.plant, options);
        }
        return run;
      },
      py::arg("target"), py::arg("cost"), py::arg("initial"), py::arg("offset_percent"), py::arg("start"),
      py::arg("horizon_s"), py::arg("t_eval"), py::arg("rtol"), py::arg("perturbation"), py::arg("seed"),
      py::arg("linear"));

  m.def(
      "_boundary",
      [](const py::object& target, const std::optional<std::string>& cost, const std::string& along,
         const py::object& initial, const std::optional<double>& low_percent, const std::optional<double>& high_percent,
         double step_percent, double precision_percent, const std::optional<double>& horizon_s,
         const std::optional<double>& rtol, const std::optional<double>& perturbation,
         const std::optional<long long>& seed, int threads) {
        const ensemble::ClosedLoopCase c = case_of(target, cost);
        sim::RunOptions options = c.run_options();
        apply_run_arguments({horizon_s, rtol, perturbation, seed, std::nullopt}, options);
        if (threads < 0) throw py::value_error("threads: a whole number >= 0 (0: all cores)");
        sim::BoundaryScanOptions scan;
        const std::optional<sim::NamedValues> named = named_start_from(initial, std::nullopt);
        if (along == "start") {
          scan.direction = sim::ScanDirection::kScaledStart;
          scan.start = named ? c.plant->start(*named) : c.scenario_start();
        } else if (along == "expansion") {
          if (named) scan.start = c.plant->start(*named);
        } else {
          throw py::value_error(fmt::format("along: \"{}\"; use \"expansion\" or \"start\"", along));
        }
        if (low_percent) scan.low_percent = checked(*low_percent, "low_percent", -1e3, 1e3);
        if (high_percent) scan.high_percent = checked(*high_percent, "high_percent", -1e3, 1e3);
        scan.grid_step_percent = checked(step_percent, "step_percent", 1e-3, 100.0);
        scan.precision_percent = checked(precision_percent, "precision_percent", 1e-6, 50.0);
        scan.run_tasks = ensemble::task_runner(threads);
        sim::BoundaryScan b;
        {
          LongComputation computing;
          b = sim::scan_boundary(*c.plant, options, scan);
        }
        nlohmann::json j = io::boundary_json(c.scenario, c.level, *c.plant, options, b);
        j.erase("wall_time_s");
        return to_python(j);
      },
      py::arg("target"), py::arg("cost"), py::arg("along"), py::arg("initial"), py::arg("low_percent"),
      py::arg("high_percent"), py::arg("step_percent"), py::arg("precision_percent"), py::arg("horizon_s"),
      py::arg("rtol"), py::arg("perturbation"), py::arg("seed"), py::arg("threads"));
}

}  // namespace emff::python
