// The N-craft inertial model and its open-loop formation runs, as `emff simulate` runs an open-loop formation scenario.
#include <fmt/format.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "emff/io/formation_output.hpp"
#include "emff/model/n_craft_model.hpp"
#include "emff/sim/formation_simulation.hpp"

namespace emff::python {
namespace {

struct FormationRun {
  io::FormationScenario scenario;
  sim::FormationSimulationResult result;
};

void check_sizes(const model::NCraftModel& model, const Eigen::VectorXd& x, const Eigen::VectorXd* u) {
  if (x.size() != model.state_size()) {
    throw py::value_error(fmt::format("x: expected {} states (16 per craft), got {}", model.state_size(), x.size()));
  }
  if (u && u->size() != model.input_size()) {
    throw py::value_error(fmt::format("u: expected {} inputs (6 per craft), got {}", model.input_size(), u->size()));
  }
}

}  // namespace

void bind_formations(py::module_& m) {
  py::class_<model::NCraftModel>(m, "NCraftModel",
                                 "N free spacecraft in inertial coordinates: per craft r (3), v (3), q_BN (4, scalar "
                                 "first), ω_B (3), wheel rates (3); inputs per craft: body dipole (3), wheel motor "
                                 "torques (3)")
      .def_property_readonly("craft_count", &model::NCraftModel::craft_count)
      .def_property_readonly("state_size", &model::NCraftModel::state_size)
      .def_property_readonly("input_size", &model::NCraftModel::input_size)
      .def(
          "rhs",
          [](const model::NCraftModel& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
            check_sizes(model, x, &u);
            Eigen::VectorXd xdot(model.state_size());
            model.state_derivative<double>(x, u, xdot);
            return xdot;
          },
          py::arg("x"), py::arg("u"), "ẋ = f(x, u)")
      .def(
          "linear_momentum",
          [](const model::NCraftModel& model, const Eigen::VectorXd& x) {
            check_sizes(model, x, nullptr);
            return Eigen::Vector3d(model.linear_momentum<double>(x));
          },
          py::arg("x"), "Σ m v (N·s)")
      .def(
          "angular_momentum",
          [](const model::NCraftModel& model, const Eigen::VectorXd& x) {
            check_sizes(model, x, nullptr);
            return Eigen::Vector3d(model.angular_momentum<double>(x));
          },
          py::arg("x"), "About the inertial origin, bodies and wheels included (kg·m²/s)")
      .def(
          "energy",
          [](const model::NCraftModel& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
            check_sizes(model, x, &u);
            return model.energy<double>(x, u);
          },
          py::arg("x"), py::arg("u"), "Kinetic plus the dipoles' interaction energy (J)");

  py::class_<FormationRun>(m, "FormationRun", "An open-loop run of a formation scenario, with its conservation checks")
      .def_property_readonly("t", [](const FormationRun& r) { return r.result.times_s; })
      .def_property_readonly(
          "states", [](const FormationRun& r) { return r.result.states; }, "16N × k, the model's order")
      .def_property_readonly("linear_momentum_Ns", [](const FormationRun& r) { return r.result.linear_momentum_Ns; })
      .def_property_readonly("angular_momentum_kg_m2_s",
                             [](const FormationRun& r) { return r.result.angular_momentum_kg_m2_s; })
      .def_property_readonly("energy_J", [](const FormationRun& r) { return r.result.energy_J; })
      .def_property_readonly("quaternion_norms", [](const FormationRun& r) { return r.result.quaternion_norms; })
      .def_property_readonly("solver_failed", [](const FormationRun& r) { return r.result.solver_failed; })
      .def_property_readonly(
          "close_approach",
          [](const FormationRun& r) -> py::object {
            if (!r.result.close_approach) return py::none();
            const auto& c = *r.result.close_approach;
            return py::make_tuple(c.time_s, r.scenario.craft[static_cast<std::size_t>(c.craft_a)].name,
                                  r.scenario.craft[static_cast<std::size_t>(c.craft_b)].name);
          },
          "(time_s, craft, craft) when two craft came closer than close_approach_m, else None")
      .def_property_readonly(
          "summary", [](const FormationRun& r) { return to_python(io::formation_summary_json(r.scenario, r.result)); },
          "`emff simulate --json` on the formation as a dict (without the files it wrote)")
      .def("states_csv", [](const FormationRun& r) { return io::formation_states_csv(r.scenario, r.result); })
      .def("invariants_csv", [](const FormationRun& r) { return io::formation_invariants_csv(r.scenario, r.result); });

  m.def(
      "formation_model", [](const FormationScenarioHandle& f) { return f.scenario.formation()->model(); },
      py::arg("scenario"), "The N-craft model of a formation scenario");
  m.def(
      "simulate_formation",
      [](const FormationScenarioHandle& f, const std::optional<double>& horizon_s, const std::optional<double>& rtol) {
        FormationRun run{*f.scenario.formation(), {}};
        if (run.scenario.control) {
          throw py::value_error(fmt::format(
              "{}: a closed-loop formation ([spin] given) runs closed loop: use emff.simulate", run.scenario.source));
        }
        if (horizon_s) run.scenario.open_loop.horizon_s = checked(*horizon_s, "horizon_s", 1e-3, 1e8);
        if (rtol) run.scenario.open_loop.integrator.relative_tolerance = checked(*rtol, "rtol", 1e-14, 1e-2);
        {
          LongComputation computing;
          run.result = sim::simulate_formation(run.scenario.model(), run.scenario.initial_state(),
                                               run.scenario.inputs(), run.scenario.open_loop);
        }
        return run;
      },
      py::arg("scenario"), py::arg("horizon_s") = py::none(), py::arg("rtol") = py::none(),
      "Integrates a formation scenario open loop (constant dipoles and wheel torques), as `emff simulate` does");
}

}  // namespace emff::python
