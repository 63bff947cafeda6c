// Trim, linearization, open-loop analysis, LQR (python-control's lqr and ctrb) and the paper's design, and the coil
// sizing law of Sec. VI.
#include <fmt/format.h>
#include <pybind11/complex.h>
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "emff/control/lqr.hpp"
#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/io/actuators_json.hpp"
#include "emff/io/formation_design_output.hpp"
#include "emff/io/json.hpp"
#include "emff/io/scenario.hpp"
#include "emff/linear/controllability.hpp"
#include "emff/linear/formation_linearization.hpp"
#include "emff/linear/linearize.hpp"
#include "emff/linear/open_loop.hpp"
#include "emff/linear/physical_scales.hpp"
#include "emff/model/formation_trim.hpp"
#include "emff/model/steady_spin.hpp"
#include "emff/sim/formation_plant.hpp"
#include "emff/sizing/coil_sizing.hpp"

namespace emff::python {
namespace {

std::vector<std::string> state_names() {
  std::vector<std::string> names;
  for (int i = 0; i < linear::kPaperStates; ++i) names.push_back(linear::paper_state_name(i));
  return names;
}

std::vector<std::string> input_names() {
  std::vector<std::string> names;
  for (int i = 0; i < model::kNumInputs; ++i) names.emplace_back(model::input_name(i));
  return names;
}

/// The paper-kind scenario behind `object`; TypeError for a formation (the pair's own analyses).
const io::PairScenario& pair_scenario_of(const py::handle& object, const char* function) {
  const io::Scenario& s = scenario_of(object);
  if (!s.is_pair()) {
    throw py::type_error(fmt::format(
        "{}: the paper's pair in the paper's coordinates; for a formation use emff.analyze or emff.design", function));
  }
  return *s.pair();
}

const ensemble::PairDesign& pair_design(const ensemble::ClosedLoopCase& c, const char* property) {
  if (!c.pair)
    throw py::attribute_error(
        fmt::format("Design.{}: the paper's pair only (a formation's design has "
                    "its reduced A, B, K)",
                    property));
  return *c.pair;
}

const sim::DesignedFormation& formation_design(const ensemble::ClosedLoopCase& c, const char* property) {
  if (!c.formation) throw py::attribute_error(fmt::format("Design.{}: a formation's only", property));
  return *c.formation;
}

std::vector<std::string> formation_chart_names(const ensemble::ClosedLoopCase& c) {
  std::vector<std::string> names;
  for (int i = 0; i < c.formation->chart.size(); ++i) {
    names.push_back(io::formation_coordinate_name(*c.scenario.formation(), c.formation->chart, i));
  }
  return names;
}

nlohmann::json design_json(const ensemble::ClosedLoopCase& c) {
  if (c.formation) return io::formation_design_to_json(*c.scenario.formation(), *c.formation);
  nlohmann::json j = io::lqr_design_to_json(c.pair->design);
  j["scenario"] = c.scenario.common().source;
  return j;
}

}  // namespace

void bind_analysis(py::module_& m) {
  m.attr("STATE_NAMES") = py::tuple(py::cast(state_names()));
  m.attr("INPUT_NAMES") = py::tuple(py::cast(input_names()));

  py::class_<model::SteadySpin>(m, "SteadySpin", "The steady-spin trim (Sec. III.B.1-3), SI units")
      .def_readonly("radius_m", &model::SteadySpin::radius_m, "r0")
      .def_readonly("spin_rate_rad_s", &model::SteadySpin::spin_rate_rad_s, "φ̇0")
      .def_readonly("dipole_Am2", &model::SteadySpin::dipole_Am2, "μA1,0 = μB1,0 (Eq. 49)")
      .def_readonly("wheel_rate_rad_s", &model::SteadySpin::wheel_rate_rad_s,
                    "δ̇3,0 = ε̇3,0, RW-3 relative to its body (Eqs. 56-57)")
      .def_property_readonly("wheel_rate_rpm", &model::SteadySpin::wheel_rate_rpm)
      .def_readonly("centripetal_force_N", &model::SteadySpin::centripetal_force_N, "m r0 φ̇0² (Eq. 48)")
      .def_readonly("em_torque_stiffness_Nm", &model::SteadySpin::em_torque_stiffness_Nm, "|c0| (Eq. 63)")
      .def(
          "state", [](const model::SteadySpin& s, double t) { return s.state(t); }, py::arg("time_s") = 0.0,
          "The nominal model state x0(t) (22: q then q̇, Eqs. 39-40)")
      .def(
          "input", [](const model::SteadySpin& s) { return s.input(); }, "The nominal input u0 (12, Eq. 54)")
      .def("__repr__", [](const model::SteadySpin& s) {
        return fmt::format("<emff.SteadySpin r0 {:g} m, φ̇0 {:.6g} rad/s, μ0 {:.6g} A·m², RW-3 {:.6g} rpm>", s.radius_m,
                           s.spin_rate_rad_s, s.dipole_Am2, s.wheel_rate_rpm());
      });
  m.def(
      "trim", [](const py::object& s) { return model::steady_spin(pair_scenario_of(s, "trim").parameters); },
      py::arg("scenario"), "The steady spin of a scenario: r0, φ̇0, the nominal dipole and RW-3 rate");

  py::class_<linear::Linearization>(m, "Linearization",
                                    "The exact (AutoDiff) linearization about the steady spin (Sec. III.B.4)")
      .def_readonly("time_s", &linear::Linearization::time_s)
      .def_readonly("trim", &linear::Linearization::trim)
      .def_property_readonly(
          "A", [](const linear::Linearization& l) { return Eigen::MatrixXd(l.A); },
          "18×18 (Eq. 67), rows and columns in STATE_NAMES order")
      .def_property_readonly(
          "B", [](const linear::Linearization& l) { return Eigen::MatrixXd(l.B); },
          "18×12 (Eq. 68), columns in INPUT_NAMES order")
      .def_property_readonly(
          "M", [](const linear::Linearization& l) { return Eigen::MatrixXd(l.second_order.M); },
          "9×9 of M Δq̈ + C Δq̇ + K Δq = F Δu (Eq. 58)")
      .def_property_readonly("C", [](const linear::Linearization& l) { return Eigen::MatrixXd(l.second_order.C); })
      .def_property_readonly("K", [](const linear::Linearization& l) { return Eigen::MatrixXd(l.second_order.K); })
      .def_property_readonly(
          "F", [](const linear::Linearization& l) { return Eigen::MatrixXd(l.second_order.F); }, "9×12")
      .def_property_readonly(
          "full_A", [](const linear::Linearization& l) { return Eigen::MatrixXd(l.full.A); },
          "22×22 in the model's own order (with the wheel angles and rates)")
      .def_property_readonly("full_B", [](const linear::Linearization& l) { return Eigen::MatrixXd(l.full.B); })
      .def_property_readonly(
          "wheel_inertia", [](const linear::Linearization& l) { return Eigen::MatrixXd(l.wheels.inertia); },
          "The RW-3 subsystem of Eq. 70: diag(I3D, I3D)")
      .def_property_readonly(
          "wheel_stiffness", [](const linear::Linearization& l) { return Eigen::MatrixXd(l.wheels.stiffness); },
          "K_w (2×3)")
      .def_property_readonly(
          "wheel_input", [](const linear::Linearization& l) { return Eigen::MatrixXd(l.wheels.input); }, "F_w (2×4)")
      .def_readonly("wheel_to_spacecraft_coupling", &linear::Linearization::wheel_to_spacecraft_coupling,
                    "Largest |∂(spacecraft rows)/∂(wheel states)|; the paper's claim is 0")
      .def_property_readonly("state_names", [](const linear::Linearization&) { return state_names(); })
      .def_property_readonly("input_names", [](const linear::Linearization&) { return input_names(); })
      .def_property_readonly(
          "state_scale", [](const linear::Linearization& l) { return linear::physical_scales(l.trim).state; },
          "The natural size of each state (r0, 1 rad, r0|φ̇0|, |φ̇0|): scale before comparing")
      .def_property_readonly(
          "input_scale", [](const linear::Linearization& l) { return linear::physical_scales(l.trim).input; },
          "The natural size of each input (μ0 for dipoles, |c0| for torques)");
  m.def(
      "linearize",
      [](const py::object& s, double time_s) {
        return linear::linearize_about_steady_spin(model::TwoCraftModel(pair_scenario_of(s, "linearize").parameters),
                                                   time_s);
      },
      py::arg("scenario"), py::arg("time_s") = 0.0, "A, B (and M, C, K, F) about the steady spin at time t");
  m.def(
      "analyze",
      [](const py::object& object) {
        const io::Scenario& scenario = scenario_of(object);
        if (const io::FormationScenario* f = scenario.formation()) {
          if (!f->control)
            throw py::value_error(fmt::format("{}: an open-loop formation has no steady spin", f->source));
          nlohmann::json j;
          {
            py::gil_scoped_release release;
            const model::NCraftModel model = f->model();
            const model::FormationTrim trim = model::trim_formation(f->trim_request());
            const model::RotatingFrameChart chart = linear::formation_chart(model, trim);
            const linear::FormationLinearization lin =
                linear::linearize_formation(chart, trim.input, linear::formation_input_scale(model, trim));
            j = io::formation_analysis_to_json(*f, trim, chart, lin);
          }
          return to_python(j);
        }
        const io::PairScenario& s = *scenario.pair();
        const linear::OpenLoopAnalysis analysis = linear::analyze_open_loop(model::TwoCraftModel(s.parameters));
        nlohmann::json j = io::open_loop_to_json(analysis);
        j["scenario"] = s.source;
        j["actuators"] = io::actuators_to_json(s, analysis.linearization.trim);
        return to_python(j);
      },
      py::arg("scenario"),
      "`emff analyze --json` as a dict: the trim, the open-loop spectrum with its modes, controllability (PBH); for "
      "the "
      "pair A and B, for a formation its reduced system's");
  m.def("ctrb", &linear::ctrb, py::arg("A"), py::arg("B"), "[B AB … A^(n-1)B] (python-control's ctrb)");
  m.def(
      "lqr",
      [](const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
         const std::optional<Eigen::VectorXd>& state_scale, const std::optional<Eigen::VectorXd>& input_scale,
         bool balance) {
        control::CareOptions options;
        if (state_scale) options.state_scale = *state_scale;
        if (input_scale) options.input_scale = *input_scale;
        options.balance = balance;
        control::LqrResult r;
        {
          py::gil_scoped_release release;
          r = control::lqr(A, B, Q, R, options);
        }
        return py::make_tuple(r.K, r.P, Eigen::VectorXcd(r.closed_loop_eigenvalues));
      },
      py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"), py::arg("state_scale") = py::none(),
      py::arg("input_scale") = py::none(), py::arg("balance") = true,
      "(K, S, E) as python-control gives them: u = -K x minimises ∫ xᵀQx + uᵀRu, S solves the Riccati equation, E "
      "are the eigenvalues of A - BK. Solved with SLICOT SB02OD in scaled coordinates (state_scale, input_scale: "
      "each variable's typical size) and checked: a residual above 1e-10 raises DesignError");

  py::class_<ensemble::ClosedLoopCase>(m, "Design",
                                       "A scenario of either kind designed at one cost level: the paper's LQR (Sec. "
                                       "IV.C-D) with its linearization, or a formation's trim, reduced linearization "
                                       "(the centre of mass and the wheel rates nothing depends on set apart) and "
                                       "LQR (docs/n-craft-control.md), and its closed loop")
      .def_property_readonly("scenario", [](const ensemble::ClosedLoopCase& c) { return scenario_object(c.scenario); })
      .def_readonly("cost", &ensemble::ClosedLoopCase::level)
      .def_property_readonly(
          "kind", [](const ensemble::ClosedLoopCase& c) { return c.scenario.kind(); }, "\"paper\" or \"formation\"")
      .def_property_readonly(
          "linearization",
          [](const ensemble::ClosedLoopCase& c) { return pair_design(c, "linearization").linearization; })
      .def_property_readonly(
          "trim",
          [](const ensemble::ClosedLoopCase& c) -> py::object {
            if (c.pair) return py::cast(c.pair->linearization.trim);
            return to_python(io::formation_trim_to_json(*c.scenario.formation(), c.formation->trim,
                                                        c.formation->linearization.full.equilibrium_residual));
          },
          "The steady spin: the pair's SteadySpin, or a formation's (per craft its place, dipoles, torques, wheel "
          "rates and motor torques) as a dict")
      .def_property_readonly(
          "K",
          [](const ensemble::ClosedLoopCase& c) { return c.pair ? c.pair->design.lqr.K : c.formation->design.lqr.K; },
          "Δu = -K Δx: the pair's 12×18 (STATE_NAMES, INPUT_NAMES order), a formation's on its reduced state y")
      .def_property_readonly(
          "S",
          [](const ensemble::ClosedLoopCase& c) { return c.pair ? c.pair->design.lqr.P : c.formation->design.lqr.P; },
          "The stabilizing Riccati solution")
      .def_property_readonly(
          "E",
          [](const ensemble::ClosedLoopCase& c) {
            return Eigen::VectorXcd(c.pair ? c.pair->design.lqr.closed_loop_eigenvalues
                                           : c.formation->design.lqr.closed_loop_eigenvalues);
          },
          "The designed closed-loop eigenvalues (1/s)")
      .def_property_readonly(
          "Q", [](const ensemble::ClosedLoopCase& c) { return c.pair ? c.pair->design.Q : c.formation->design.Q; })
      .def_property_readonly(
          "R", [](const ensemble::ClosedLoopCase& c) { return c.pair ? c.pair->design.R : c.formation->design.R; },
          "The input weight at this level (the factor applied)")
      .def_property_readonly(
          "relative_residual",
          [](const ensemble::ClosedLoopCase& c) {
            return c.pair ? c.pair->design.lqr.relative_residual : c.formation->design.lqr.relative_residual;
          },
          "Riccati residual in the original units, relative")
      .def_property_readonly("symmetry_error",
                             [](const ensemble::ClosedLoopCase& c) {
                               return c.pair ? c.pair->design.lqr.symmetry_error
                                             : c.formation->design.lqr.symmetry_error;
                             })
      .def_property_readonly("reciprocal_condition",
                             [](const ensemble::ClosedLoopCase& c) {
                               return c.pair ? c.pair->design.lqr.reciprocal_condition
                                             : c.formation->design.lqr.reciprocal_condition;
                             })
      .def_property_readonly(
          "closed_loop",
          [](const ensemble::ClosedLoopCase& c) { return std::const_pointer_cast<sim::ClosedLoopPlant>(c.plant); },
          "The nonlinear closed loop as an ODE (rhs, jacobian)")
      .def_property_readonly(
          "summary", [](const ensemble::ClosedLoopCase& c) { return to_python(design_json(c)); },
          "`emff design --json` on the scenario as a dict")
      .def(
          "to_dict", [](const ensemble::ClosedLoopCase& c) { return to_python(design_json(c)); },
          "`emff design --json` as a dict (the same as .summary)")
      // A formation's reduced system and its chart.
      .def_property_readonly(
          "A", [](const ensemble::ClosedLoopCase& c) { return formation_design(c, "A").linearization.A; },
          "A formation's reduced ẏ = A y + B Δu (y relative to the centre of mass, SI units)")
      .def_property_readonly("B",
                             [](const ensemble::ClosedLoopCase& c) { return formation_design(c, "B").linearization.B; })
      .def_property_readonly(
          "state_names",
          [](const ensemble::ClosedLoopCase& c) {
            const auto& plant = dynamic_cast<const sim::FormationPlant&>(*c.plant);
            (void)formation_design(c, "state_names");
            return plant.reduced_names();
          },
          "A formation's reduced state names")
      .def_property_readonly(
          "state_scale",
          [](const ensemble::ClosedLoopCase& c) {
            return formation_design(c, "state_scale").linearization.reduced_scale;
          },
          "Natural size of each reduced coordinate")
      .def_property_readonly("input_scale",
                             [](const ensemble::ClosedLoopCase& c) {
                               return formation_design(c, "input_scale").linearization.input_scale;
                             })
      .def_property_readonly(
          "readout",
          [](const ensemble::ClosedLoopCase& c) { return formation_design(c, "readout").linearization.readout; },
          "W: y = W z")
      .def_property_readonly(
          "A_chart",
          [](const ensemble::ClosedLoopCase& c) { return formation_design(c, "A_chart").linearization.full.A; },
          "ż = A z + B Δu on every chart coordinate")
      .def_property_readonly(
          "B_chart",
          [](const ensemble::ClosedLoopCase& c) { return formation_design(c, "B_chart").linearization.full.B; })
      .def_property_readonly(
          "chart_gain",
          [](const ensemble::ClosedLoopCase& c) { return formation_design(c, "chart_gain").design.chart_gain; },
          "Δu = −K W z")
      .def_property_readonly("chart_names",
                             [](const ensemble::ClosedLoopCase& c) {
                               (void)formation_design(c, "chart_names");
                               return formation_chart_names(c);
                             })
      .def_property_readonly(
          "closed_loop_eigenvalues",
          [](const ensemble::ClosedLoopCase& c) {
            return formation_design(c, "closed_loop_eigenvalues").design.closed_loop_eigenvalues;
          },
          "A formation's every chart coordinate's: the designed ones, the centre of mass's six, a 0 per dropped one")
      .def_property_readonly("designed_eigenvalues",
                             [](const ensemble::ClosedLoopCase& c) {
                               return formation_design(c, "designed_eigenvalues").design.lqr.closed_loop_eigenvalues;
                             })
      .def_property_readonly(
          "initial_deviation", [](const ensemble::ClosedLoopCase& c) { return c.scenario_start(); },
          "The scenario's start in the plant's start coordinates (a formation's chart_names order)")
      .def("__repr__", [](const ensemble::ClosedLoopCase& c) {
        const Eigen::VectorXcd& e =
            c.pair ? c.pair->design.lqr.closed_loop_eigenvalues : c.formation->design.lqr.closed_loop_eigenvalues;
        double slowest = -INFINITY;
        for (Eigen::Index i = 0; i < e.size(); ++i) slowest = std::max(slowest, e(i).real());
        return fmt::format("<emff.Design cost \"{}\" of {}: slowest Re λ {:.4e} 1/s>", c.level,
                           c.scenario.common().source, slowest);
      });
  m.def(
      "design",
      [](const py::object& scenario, const std::optional<std::string>& cost) { return case_of(scenario, cost); },
      py::arg("scenario"), py::arg("cost") = py::none(),
      "The design at a cost level (default: the scenario's default_cost_level), of either kind: .K, .S, .E, .Q, .R, "
      "the Riccati diagnostics and the closed loop");

  m.attr("PAPER_WIRE_TECHNOLOGY_A_m_per_kg") = sizing::kPaperWireTechnology_A_m_per_kg;
  m.def("coil_dipole_Am2", py::vectorize(&sizing::coil_dipole_Am2), py::arg("technology_A_m_per_kg"),
        py::arg("mass_radius_kg_m"), "μ = (Ic/ρc) Mc Rc / 2 (Eq. 82); NumPy arrays broadcast");
  m.def("axial_force_N", py::vectorize(&sizing::axial_force_N), py::arg("technology_A_m_per_kg"),
        py::arg("mass_radius_A_kg_m"), py::arg("mass_radius_B_kg_m"), py::arg("separation_m"),
        "F = 3μ0/(8π) (Ic/ρc)² (McRc)_A (McRc)_B / d⁴ (Eq. 83)");
  m.def("separation_for_force_m", py::vectorize(&sizing::separation_for_force_m), py::arg("technology_A_m_per_kg"),
        py::arg("mass_radius_kg_m"), py::arg("force_N"), "Eq. 83 solved for d (two identical coils)");
}

}  // namespace emff::python
