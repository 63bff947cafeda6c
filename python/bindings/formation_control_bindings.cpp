// Closed-loop formations (issue 14): the trim and design of a closed-loop formation scenario, its nonlinear closed
// loop beside the linear one, the stability boundary and region-of-attraction maps, with the same JSON as
// `emff design`, `emff simulate`, `emff boundary` and `emff roa` give on the scenario.
#include <fmt/format.h>
#include <pybind11/complex.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <memory>
#include <numeric>

#include "bindings.hpp"
#include "emff/ensemble/formation_roa.hpp"
#include "emff/ensemble/parallel_for.hpp"
#include "emff/io/digest.hpp"
#include "emff/io/formation_control_output.hpp"
#include "emff/sim/designed_formation.hpp"
#include "emff/sim/formation_boundary.hpp"

namespace emff::python {
namespace {

/// A closed-loop formation scenario designed at one cost level (DesignedFormation is not copyable: shared).
struct FormationDesign {
  io::FormationScenario scenario;
  std::shared_ptr<const sim::DesignedFormation> formation;
};

struct FormationClosedLoopRun {
  FormationDesign design;
  sim::FormationClosedLoopResult result;
};

FormationDesign formation_design_of(const Formation& f, const std::optional<std::string>& cost) {
  if (!f.scenario.control) {
    throw py::value_error(
        fmt::format("{}: an open-loop formation has nothing to design; give it a [spin] and a "
                    "[control] table (docs/n-craft-control.md)",
                    f.scenario.source));
  }
  const std::string level = cost.value_or(f.scenario.control->default_cost_level);
  std::unique_ptr<sim::DesignedFormation> designed;
  {
    LongComputation computing;
    designed = sim::design_formation(f.scenario.trim_request(), f.scenario.control->weights, level);
  }
  return {f.scenario, std::shared_ptr<const sim::DesignedFormation>(std::move(designed))};
}

/// The design given, or the scenario's at `cost`.
FormationDesign formation_target(const py::object& target, const std::optional<std::string>& cost) {
  if (py::isinstance<FormationDesign>(target)) {
    const auto& d = target.cast<const FormationDesign&>();
    if (cost && *cost != d.formation->design.cost_level) {
      throw py::value_error(
          fmt::format("cost \"{}\" given with a design at \"{}\"", *cost, d.formation->design.cost_level));
    }
    return d;
  }
  if (!py::isinstance<Formation>(target)) {
    throw py::type_error("expected a closed-loop FormationScenario or a FormationDesign");
  }
  return formation_design_of(target.cast<const Formation&>(), cost);
}

sim::FormationClosedLoopOptions formation_run_options(const FormationDesign& d, const std::optional<double>& horizon_s,
                                                      const std::optional<double>& rtol,
                                                      const std::optional<double>& perturbation,
                                                      const std::optional<long long>& seed) {
  sim::FormationClosedLoopOptions o = d.scenario.control->closed_loop;
  if (horizon_s) o.horizon_s = checked(*horizon_s, "horizon_s", 1e-3, 1e8);
  if (rtol) o.integrator.relative_tolerance = checked(*rtol, "rtol", 1e-14, 1e-2);
  if (perturbation) o.perturbation_size = checked(*perturbation, "perturbation", 0.0, 1e-2);
  if (seed)
    o.perturbation_seed =
        static_cast<std::uint64_t>(checked(static_cast<double>(*seed), "seed", 0.0, 9007199254740992.0));
  if (o.output_interval_s > o.horizon_s) o.output_interval_s = o.horizon_s;
  return o;
}

std::vector<std::string> formation_chart_names(const FormationDesign& d) {
  std::vector<std::string> names;
  for (int i = 0; i < d.formation->chart.size(); ++i)
    names.push_back(io::formation_coordinate_name(d.scenario, d.formation->chart, i));
  return names;
}

}  // namespace

void bind_formation_control(py::module_& m) {
  py::class_<FormationDesign>(m, "FormationDesign",
                              "A closed-loop formation trimmed, linearized (the centre of mass and the wheel rates "
                              "nothing depends on set apart) and designed at one cost level (docs/n-craft-control.md)")
      .def_property_readonly("cost", [](const FormationDesign& d) { return d.formation->design.cost_level; })
      .def_property_readonly(
          "summary",
          [](const FormationDesign& d) { return to_python(io::formation_design_to_json(d.scenario, *d.formation)); },
          "`emff design --json` on the scenario as a dict")
      .def_property_readonly(
          "trim",
          [](const FormationDesign& d) { return to_python(io::formation_trim_to_json(d.scenario, *d.formation)); },
          "The steady spin: per craft its place, dipoles, torques, wheel rates and motor torques")
      .def_property_readonly(
          "A", [](const FormationDesign& d) { return d.formation->linearization.A; },
          "Reduced ẏ = A y + B Δu (y relative to the centre of mass, SI units)")
      .def_property_readonly("B", [](const FormationDesign& d) { return d.formation->linearization.B; })
      .def_property_readonly(
          "Q", [](const FormationDesign& d) { return d.formation->design.Q; }, "On y")
      .def_property_readonly(
          "R", [](const FormationDesign& d) { return d.formation->design.R; }, "On Δu, with the level's factor")
      .def_property_readonly(
          "K", [](const FormationDesign& d) { return d.formation->design.lqr.K; }, "Δu = −K y")
      .def_property_readonly(
          "S", [](const FormationDesign& d) { return d.formation->design.lqr.P; }, "The stabilizing Riccati solution")
      .def_property_readonly(
          "state_names", [](const FormationDesign& d) { return d.formation->linearization.reduced_names; }, "y's names")
      .def_property_readonly(
          "state_scale", [](const FormationDesign& d) { return d.formation->linearization.reduced_scale; },
          "Natural size of each y")
      .def_property_readonly("input_scale",
                             [](const FormationDesign& d) { return d.formation->linearization.input_scale; })
      .def_property_readonly(
          "readout", [](const FormationDesign& d) { return d.formation->linearization.readout; }, "W: y = W z")
      .def_property_readonly(
          "A_chart", [](const FormationDesign& d) { return d.formation->linearization.full.A; },
          "ż = A z + B Δu on every chart coordinate")
      .def_property_readonly("B_chart", [](const FormationDesign& d) { return d.formation->linearization.full.B; })
      .def_property_readonly(
          "chart_gain", [](const FormationDesign& d) { return d.formation->design.chart_gain; }, "Δu = −K W z")
      .def_property_readonly("chart_names", &formation_chart_names)
      .def_property_readonly(
          "closed_loop_eigenvalues",
          [](const FormationDesign& d) { return d.formation->design.closed_loop_eigenvalues; },
          "Every chart coordinate's: the designed ones, the centre of mass's six, a 0 per dropped one")
      .def_property_readonly("designed_eigenvalues",
                             [](const FormationDesign& d) { return d.formation->design.lqr.closed_loop_eigenvalues; })
      .def_property_readonly(
          "initial_deviation",
          [](const FormationDesign& d) { return d.scenario.initial_deviation(d.formation->chart); },
          "The scenario's start in chart coordinates (chart_names order)")
      .def("__repr__", [](const FormationDesign& d) {
        return fmt::format("<emff.FormationDesign {} ({} craft) at \"{}\">", d.scenario.name, d.scenario.craft.size(),
                           d.formation->design.cost_level);
      });

  py::class_<FormationClosedLoopRun>(m, "FormationClosedLoopRun",
                                     "A formation's nonlinear closed loop beside the linear one, with the verdict")
      .def_property_readonly("t", [](const FormationClosedLoopRun& r) { return r.result.times_s; })
      .def_property_readonly(
          "z", [](const FormationClosedLoopRun& r) { return r.result.deviation; },
          "chart deviation, n × k (FormationDesign.chart_names order)")
      .def_property_readonly("z_linear", [](const FormationClosedLoopRun& r) { return r.result.linear_deviation; })
      .def_property_readonly(
          "u", [](const FormationClosedLoopRun& r) { return r.result.inputs; }, "6N × k, applied")
      .def_property_readonly("u_linear", [](const FormationClosedLoopRun& r) { return r.result.linear_inputs; })
      .def_property_readonly(
          "states", [](const FormationClosedLoopRun& r) { return r.result.states; },
          "16N × k, the N-craft model's order")
      .def_property_readonly(
          "initial_deviation", [](const FormationClosedLoopRun& r) { return r.result.initial_deviation; },
          "The start used: the one asked for plus the seeded perturbation")
      .def_property_readonly("converged", [](const FormationClosedLoopRun& r) { return r.result.outcome.converged(); })
      .def_property_readonly("outcome",
                             [](const FormationClosedLoopRun& r) { return sim::to_string(r.result.outcome.verdict); })
      .def_property_readonly(
          "summary",
          [](const FormationClosedLoopRun& r) {
            nlohmann::json s = io::formation_closed_loop_summary_json(r.design.scenario, *r.design.formation, r.result);
            return to_python(s);
          },
          "`emff simulate --json` on the scenario as a dict (without the files it wrote)")
      .def("csv", [](const FormationClosedLoopRun& r) {
        return io::formation_closed_loop_csv(r.design.scenario, *r.design.formation, r.result);
      });

  m.def("design_formation", &formation_design_of, py::arg("scenario"), py::arg("cost") = py::none(),
        "Trims, linearizes and designs a closed-loop formation scenario at `cost` (default its default level)");
  m.def(
      "_simulate_formation_closed_loop",
      [](const py::object& target, const std::optional<std::string>& cost, const std::optional<Eigen::VectorXd>& start,
         const std::optional<double>& horizon_s, const std::optional<double>& rtol,
         const std::optional<double>& perturbation, const std::optional<long long>& seed, bool linear) {
        FormationClosedLoopRun run{formation_target(target, cost), {}};
        sim::FormationClosedLoopOptions o = formation_run_options(run.design, horizon_s, rtol, perturbation, seed);
        o.initial_deviation = start ? *start : run.design.scenario.initial_deviation(run.design.formation->chart);
        o.linear = linear;
        {
          LongComputation computing;
          run.result = sim::simulate_formation_closed_loop(run.design.formation->loop(), o);
        }
        return run;
      },
      py::arg("target"), py::arg("cost"), py::arg("start"), py::arg("horizon_s"), py::arg("rtol"),
      py::arg("perturbation"), py::arg("seed"), py::arg("linear"));
  m.def(
      "_formation_boundary",
      [](const py::object& target, const std::optional<std::string>& cost, const std::string& along,
         const std::optional<double>& low, const std::optional<double>& high, double step, double precision,
         const std::optional<double>& horizon_s, const std::optional<double>& rtol,
         const std::optional<double>& perturbation, const std::optional<long long>& seed, int threads) {
        const FormationDesign d = formation_target(target, cost);
        const sim::FormationClosedLoopOptions o = formation_run_options(d, horizon_s, rtol, perturbation, seed);
        sim::FormationBoundaryOptions scan;
        scan.run_tasks = ensemble::task_runner(threads);
        if (along == "start") {
          scan.direction = sim::FormationScanDirection::kScaledStart;
          scan.start = d.scenario.initial_deviation(d.formation->chart);
        } else if (along != "expansion") {
          throw py::value_error(fmt::format("along: \"{}\"; use \"expansion\" or \"start\"", along));
        }
        scan.low_percent = low;
        scan.high_percent = high;
        scan.grid_step_percent = step;
        scan.precision_percent = precision;
        sim::FormationBoundaryScan b;
        {
          LongComputation computing;
          b = sim::scan_formation_boundary(d.formation->loop(), o, scan);
        }
        nlohmann::json j = io::formation_boundary_json(d.scenario, *d.formation, o, b);
        j.erase("wall_time_s");
        return to_python(j);
      },
      py::arg("target"), py::arg("cost"), py::arg("along"), py::arg("low"), py::arg("high"), py::arg("step"),
      py::arg("precision"), py::arg("horizon_s"), py::arg("rtol"), py::arg("perturbation"), py::arg("seed"),
      py::arg("threads"));
  m.def(
      "_formation_roa",
      [](const py::object& target, const py::object& x, const py::object& y, const std::optional<std::string>& cost,
         int threads, const std::optional<double>& horizon_s, const std::optional<double>& rtol,
         const std::optional<double>& perturbation, const std::optional<long long>& seed) {
        const FormationDesign d = formation_target(target, cost);
        ensemble::FormationCase c;
        c.scenario = d.scenario;
        c.formation = d.formation;
        c.options = formation_run_options(d, horizon_s, rtol, perturbation, seed);
        const ensemble::FormationRoaGrid grid =
            ensemble::formation_roa_grid(c, axis_spec(x, "x"), y.is_none() ? std::string() : axis_spec(y, "y"));
        std::vector<long> indices(static_cast<std::size_t>(grid.size()));
        std::iota(indices.begin(), indices.end(), 0L);
        std::vector<nlohmann::json> records(indices.size());
        {
          LongComputation computing;
          ensemble::parallel_for(indices, threads, [&](long i) {
            nlohmann::json record = ensemble::formation_roa_point_record(c, grid, i);
            record["index"] = i;
            records[static_cast<std::size_t>(i)] = std::move(record);
          });
        }
        auto axis_json = [](const ensemble::GridAxis& a, const char* unit) {
          return nlohmann::json{{"name", a.name},     {"low", a.low}, {"high", a.high},
                                {"points", a.points}, {"unit", unit}, {"values", a.values()}};
        };
        std::map<std::string, long> counts;
        long converged = 0;
        for (const auto& r : records) {
          ++counts[r["outcome"].get<std::string>()];
          converged += r["converged"].get<bool>() ? 1 : 0;
        }
        nlohmann::json summary = {{"kind", "roa"},
                                  {"scenario", c.scenario.source},
                                  {"scenario_sha256", io::sha256_hex(c.scenario.text)},
                                  {"formation", c.scenario.name},
                                  {"cost", c.formation->design.cost_level},
                                  {"x", axis_json(grid.x, grid.x_coordinate.unit())},
                                  {"y", grid.y ? axis_json(*grid.y, grid.y_coordinate.unit()) : nlohmann::json()},
                                  {"outcome_counts", counts},
                                  {"points", records},
                                  {"points_count", grid.size()},
                                  {"converged_count", converged}};
        return to_python(summary);
      },
      py::arg("target"), py::arg("x"), py::arg("y"), py::arg("cost"), py::arg("threads"), py::arg("horizon_s"),
      py::arg("rtol"), py::arg("perturbation"), py::arg("seed"));
}

}  // namespace emff::python
