// Scenarios of either kind, read and checked by the same code as the CLI's, so an error names the file, line, key and
// allowed range (emff.ScenarioError): emff.Scenario (the paper's kind) and emff.FormationScenario.
#include <fmt/format.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <numbers>

#include "bindings.hpp"
#include "emff/io/json.hpp"
#include "emff/sim/initial_deviation.hpp"

namespace emff::python {
namespace {

py::dict craft_dict(const model::CraftParameters& c) {
  py::dict d;
  d["body_mass_kg"] = c.body_mass_kg;
  d["body_inertia_kg_m2"] = c.body_inertia_kg_m2;
  d["wheel_mass_kg"] = c.wheel_mass_kg;
  d["wheel_inertia_kg_m2"] = c.wheel_inertia_kg_m2;
  d["total_mass_kg"] = c.total_mass_kg();
  return d;
}

py::dict montecarlo_dict(const io::MonteCarloSpec& spec) {
  py::dict out;
  out["samples"] = spec.samples;
  out["seed"] = spec.seed;
  out["dispersions"] = to_python(io::dispersions_to_json(spec));
  return out;
}

py::list overrides_list(const std::vector<io::Override>& overrides) {
  py::list out;
  for (const auto& o : overrides) out.append(py::make_tuple(o.key, o.value));
  return out;
}

py::object start_dict(const io::ScenarioCommon& s) {
  if (!s.start) return py::none();
  py::dict out;
  for (const auto& [name, value] : *s.start) out[py::str(name)] = value;
  return out;
}

/// What both kinds have, on each handle's class.
template <class Handle>
void bind_common(py::class_<Handle>& c) {
  auto common = [](const Handle& h) -> const io::ScenarioCommon& { return h.scenario.common(); };
  c.def_property_readonly(
       "kind", [](const Handle& h) { return h.scenario.kind(); }, "\"paper\" or \"formation\"")
      .def_property_readonly(
          "source", [common](const Handle& h) { return common(h).source; },
          "The file path, or \"<embedded paper scenario>\"")
      .def_property_readonly(
          "text", [common](const Handle& h) { return common(h).text; },
          "The scenario as run (with overrides: the document they produced)")
      .def_property_readonly(
          "overrides", [common](const Handle& h) { return overrides_list(common(h).overrides); },
          "The overrides applied, as (key, value) pairs in order")
      .def_property_readonly(
          "closed_loop", [](const Handle& h) { return h.scenario.closed_loop(); },
          "True when it has a closed loop to design and run (every paper-kind scenario; a formation with [spin])")
      .def_property_readonly(
          "cost_levels", [](const Handle& h) { return h.scenario.cost_levels(); }, "Level name → factor on R")
      .def_property_readonly("default_cost_level", [](const Handle& h) { return h.scenario.default_cost_level(); })
      .def_property_readonly(
          "craft_names", [](const Handle& h) { return h.scenario.craft_names(); }, "The craft's names")
      .def_property_readonly(
          "initial", [common](const Handle& h) { return start_dict(common(h)); },
          "The scenario's start by start-coordinate name ([simulation.initial], a formation's initial_* keys), or None")
      .def_property_readonly(
          "offsets_percent", [common](const Handle& h) { return common(h).offsets_percent; },
          "The report's and near-field runs' expansions (for the pair its radial offsets, % of r0)")
      .def_property_readonly("horizon_s", [common](const Handle& h) { return common(h).simulation.horizon_s; })
      .def_property_readonly("output_interval_s",
                             [common](const Handle& h) { return common(h).simulation.output_interval_s; })
      .def_property_readonly("dipole_limit_Am2", [common](const Handle& h) { return common(h).limits.dipole_Am2; })
      .def_property_readonly("torque_limit_Nm", [common](const Handle& h) { return common(h).limits.torque_Nm; })
      .def_property_readonly(
          "montecarlo", [common](const Handle& h) { return montecarlo_dict(common(h).montecarlo); },
          "[montecarlo]: samples, seed and the dispersions")
      .def(
          "with_overrides",
          [](const Handle& h, const py::object& set) {
            return scenario_object(io::reparse_scenario(h.scenario, overrides_from(set)));
          },
          py::arg("set"), "The same scenario with more overrides ({\"dotted.key\": value}), checked like the file");
}

/// A scenario of either kind from text, by its [formation] table (as emff tells them apart).
py::object parse_any(const std::string& text, const std::string& source, const std::vector<io::Override>& overrides) {
  return scenario_object(io::parse_scenario(text, source, overrides));
}

}  // namespace

void bind_scenarios(py::module_& m) {
  py::class_<PaperScenarioHandle> paper(
      m, "Scenario",
      "A validated paper-kind scenario (the two-craft array of the paper): parameters, LQR weights and cost levels, "
      "run settings, Monte Carlo dispersions (docs/scenarios.md)");
  bind_common(paper);
  auto pair = [](const PaperScenarioHandle& h) -> const io::PairScenario& { return *h.scenario.pair(); };
  paper
      .def_property_readonly(
          "radius_m", [pair](const PaperScenarioHandle& h) { return pair(h).parameters.radius_m; }, "r0 (m)")
      .def_property_readonly(
          "spin_rate_rad_s", [pair](const PaperScenarioHandle& h) { return pair(h).parameters.spin_rate_rad_s; },
          "φ̇0 (rad/s)")
      .def_property_readonly("wheel_stores_momentum",
                             [pair](const PaperScenarioHandle& h) { return pair(h).parameters.wheel_stores_momentum; })
      .def_property_readonly(
          "spacecraft", [pair](const PaperScenarioHandle& h) { return craft_dict(pair(h).parameters.craft_a); },
          "One craft's parameters (both craft are identical, Sec. II.B)")
      .def_property_readonly(
          "state_weight", [pair](const PaperScenarioHandle& h) { return pair(h).lqr.state_weight; }, "Q (18×18)")
      .def_property_readonly(
          "input_weight", [pair](const PaperScenarioHandle& h) { return pair(h).lqr.input_weight; },
          "R (12×12) at the \"reasonable\" level")
      .def("__repr__", [pair](const PaperScenarioHandle& h) {
        const io::PairScenario& s = pair(h);
        return fmt::format("<emff.Scenario {} (r0 {:g} m, spin period {:g} s{})>", s.source, s.parameters.radius_m,
                           2.0 * std::numbers::pi / s.parameters.spin_rate_rad_s,
                           s.overrides.empty() ? std::string() : fmt::format(", {} overrides", s.overrides.size()));
      });

  py::class_<FormationScenarioHandle> formation(
      m, "FormationScenario",
      "A validated formation scenario: N ≥ 2 free craft for the inertial N-craft model; open loop (their initial "
      "states and constant inputs) or closed loop (a [spin] table: the array, its spin and its design)");
  bind_common(formation);
  auto scenario = [](const FormationScenarioHandle& h) -> const io::FormationScenario& {
    return *h.scenario.formation();
  };
  formation.def_property_readonly("name", [scenario](const FormationScenarioHandle& h) { return scenario(h).name; })
      .def_property_readonly(
          "craft",
          [scenario](const FormationScenarioHandle& h) {
            py::list out;
            for (const auto& c : scenario(h).craft) {
              py::dict d;
              d["name"] = c.name;
              d["mass_kg"] = c.parameters.mass_kg;
              d["inertia_kg_m2"] = c.parameters.inertia_kg_m2;
              d["wheel_axial_inertia_kg_m2"] = c.parameters.wheel_axial_inertia_kg_m2;
              d["position_m"] = Eigen::Vector3d(c.position_m);
              d["velocity_m_s"] = Eigen::Vector3d(c.velocity_m_s);
              d["attitude_quaternion_wxyz"] = Eigen::Vector4d(c.attitude_quaternion_wxyz);
              d["body_rate_rad_s"] = Eigen::Vector3d(c.body_rate_rad_s);
              d["wheel_rate_rad_s"] = Eigen::Vector3d(c.wheel_rate_rad_s);
              d["dipole_Am2"] = Eigen::Vector3d(c.dipole_Am2);
              d["wheel_motor_torque_Nm"] = Eigen::Vector3d(c.wheel_motor_torque_Nm);
              out.append(d);
            }
            return out;
          },
          "Each craft's parameters, its (nominal) place and attitude, and an open-loop file's initial state and "
          "constant inputs")
      .def_property_readonly(
          "initial_state", [scenario](const FormationScenarioHandle& h) { return scenario(h).initial_state(); },
          "Open loop: x0 (16N), the model's order")
      .def_property_readonly(
          "inputs", [scenario](const FormationScenarioHandle& h) { return scenario(h).inputs(); },
          "Open loop: u (6N): per craft the body-fixed dipole (A·m²) and the wheel motor torques (N·m)")
      .def("__repr__", [scenario](const FormationScenarioHandle& h) {
        const io::FormationScenario& s = scenario(h);
        return fmt::format("<emff.FormationScenario {} ({} craft, {}{})>", s.name, s.craft.size(),
                           s.control ? "closed loop, " : "open loop, ", s.source);
      });

  m.def(
      "paper_scenario", [](const py::object& set) { return scenario_object(io::paper_scenario(overrides_from(set))); },
      py::arg("set") = py::none(),
      "The paper's scenario (scenarios/paper.toml, built in), with optional overrides {\"dotted.key\": value}");
  m.def(
      "load_scenario",
      [](const py::object& source, const py::object& set) {
        const std::vector<io::Override> overrides = overrides_from(set);
        const bool is_text =
            py::isinstance<py::str>(source) && source.cast<std::string>().find('\n') != std::string::npos;
        if (is_text) return parse_any(source.cast<std::string>(), "<string>", overrides);
        const std::filesystem::path path = source.cast<std::filesystem::path>();
        return parse_any(io::read_scenario_text(path), path.string(), overrides);
      },
      py::arg("source"), py::arg("set") = py::none(),
      "A scenario file (a path: str or os.PathLike), or TOML text (a str with a newline). Gives a Scenario, or a "
      "FormationScenario when the text has a [formation] table. Raises ScenarioError naming file, line, key and range");
  m.def(
      "parse_scenario",
      [](const std::string& text, const std::string& source, const py::object& set) {
        return parse_any(text, source, overrides_from(set));
      },
      py::arg("text"), py::arg("source") = "<string>", py::arg("set") = py::none(),
      "A scenario from TOML text; `source` names it in error messages");
  m.attr("PAPER_SCENARIO_TEXT") = std::string(io::paper_scenario_text());
  std::vector<std::string> names;
  for (const auto& n : sim::initial_deviation_names()) names.emplace_back(n);
  m.attr("INITIAL_NAMES") = py::tuple(py::cast(names));
}

}  // namespace emff::python
