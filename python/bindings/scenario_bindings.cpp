// Scenarios: the paper kind (io::Scenario) and the formation kind (io::FormationScenario), read and checked by the
// same code as the CLI's, so an error names the file, line, key and allowed range (emff.ScenarioError).
#include <fmt/format.h>
#include <pybind11/eigen.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include "bindings.hpp"
#include "emff/io/formation_scenario.hpp"
#include "emff/io/json.hpp"
#include "emff/io/scenario.hpp"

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

py::dict montecarlo_dict(const ensemble::MonteCarloSpec& spec) {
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

/// A paper or a formation scenario from text, by its [formation] table (as `emff simulate` tells them apart).
py::object parse_any(const std::string& text, const std::string& source, const std::vector<io::Override>& overrides) {
  if (io::is_formation_scenario_text(text)) {
    return py::cast(Formation{io::parse_formation_scenario(text, source, overrides), overrides});
  }
  return py::cast(io::parse_scenario(text, source, overrides));
}

}  // namespace

void bind_scenarios(py::module_& m) {
  py::class_<io::Scenario>(
      m, "Scenario",
      "A validated paper-kind scenario (the two-craft array of the paper): parameters, LQR weights "
      "and cost levels, run settings, Monte Carlo dispersions (docs/scenarios.md)")
      .def_property_readonly("kind", [](const io::Scenario&) { return "paper"; })
      .def_readonly("source", &io::Scenario::source, "The file path, or \"<embedded paper scenario>\"")
      .def_readonly("text", &io::Scenario::text, "The scenario as run (with overrides: the document they produced)")
      .def_property_readonly(
          "overrides", [](const io::Scenario& s) { return overrides_list(s.overrides); },
          "The overrides applied, as (key, value) pairs in order")
      .def_property_readonly(
          "radius_m", [](const io::Scenario& s) { return s.parameters.radius_m; }, "r0 (m)")
      .def_property_readonly(
          "spin_rate_rad_s", [](const io::Scenario& s) { return s.parameters.spin_rate_rad_s; }, "φ̇0 (rad/s)")
      .def_property_readonly("wheel_stores_momentum",
                             [](const io::Scenario& s) { return s.parameters.wheel_stores_momentum; })
      .def_property_readonly(
          "spacecraft", [](const io::Scenario& s) { return craft_dict(s.parameters.craft_a); },
          "One craft's parameters (both craft are identical, Sec. II.B)")
      .def_property_readonly(
          "cost_levels", [](const io::Scenario& s) { return s.lqr.cost_levels; }, "Level name → factor on R")
      .def_readonly("default_cost_level", &io::Scenario::default_cost_level)
      .def_property_readonly(
          "state_weight", [](const io::Scenario& s) { return s.lqr.state_weight; }, "Q (18×18)")
      .def_property_readonly(
          "input_weight", [](const io::Scenario& s) { return s.lqr.input_weight; },
          "R (12×12) at the \"reasonable\" level")
      .def_property_readonly(
          "initial",
          [](const io::Scenario& s) -> py::object {
            if (!s.initial_deviation) return py::none();
            return initial_to_dict(*s.initial_deviation);
          },
          "[simulation.initial] as {name: value}, or None")
      .def_readonly("offsets_percent", &io::Scenario::offsets_percent, "The report's radial offsets (% of r0)")
      .def_property_readonly("horizon_s", [](const io::Scenario& s) { return s.simulation.horizon_s; })
      .def_property_readonly("dipole_limit_Am2", [](const io::Scenario& s) { return s.simulation.limits.dipole_Am2; })
      .def_property_readonly("torque_limit_Nm", [](const io::Scenario& s) { return s.simulation.limits.torque_Nm; })
      .def_property_readonly(
          "montecarlo", [](const io::Scenario& s) { return montecarlo_dict(s.montecarlo); },
          "[montecarlo]: samples, seed and the dispersions")
      .def(
          "with_overrides",
          [](const io::Scenario& s, const py::object& set) { return io::reparse_scenario(s, overrides_from(set)); },
          py::arg("set"), "The same scenario with more overrides ({\"dotted.key\": value}), checked like the file")
      .def("__repr__", [](const io::Scenario& s) {
        return fmt::format("<emff.Scenario {} (r0 {:g} m, spin period {:g} s{})>", s.source, s.parameters.radius_m,
                           2.0 * 3.14159265358979323846 / s.parameters.spin_rate_rad_s,
                           s.overrides.empty() ? std::string() : fmt::format(", {} overrides", s.overrides.size()));
      });

  py::class_<Formation>(m, "FormationScenario",
                        "A validated formation scenario: N ≥ 2 free craft for the inertial N-craft model, their "
                        "initial states and constant inputs, and the open-loop run's settings")
      .def_property_readonly("kind", [](const Formation&) { return "formation"; })
      .def_property_readonly(
          "closed_loop", [](const Formation& f) { return f.scenario.control.has_value(); },
          "True for a closed-loop formation (a [spin] table): design_formation designs it")
      .def_property_readonly("source", [](const Formation& f) { return f.scenario.source; })
      .def_property_readonly(
          "text", [](const Formation& f) { return f.scenario.text; }, "The TOML text as read")
      .def_property_readonly("name", [](const Formation& f) { return f.scenario.name; })
      .def_property_readonly("overrides", [](const Formation& f) { return overrides_list(f.overrides); })
      .def_property_readonly("craft_names",
                             [](const Formation& f) {
                               std::vector<std::string> names;
                               for (const auto& c : f.scenario.craft) names.push_back(c.name);
                               return names;
                             })
      .def_property_readonly(
          "craft",
          [](const Formation& f) {
            py::list out;
            for (const auto& c : f.scenario.craft) {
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
          "Each craft's parameters, initial state and constant inputs")
      .def_property_readonly(
          "initial_state", [](const Formation& f) { return f.scenario.initial_state(); }, "x0 (16N), the model's order")
      .def_property_readonly(
          "inputs", [](const Formation& f) { return f.scenario.inputs(); },
          "u (6N): per craft the body-fixed dipole (A·m²) and the wheel motor torques (N·m)")
      .def_property_readonly("horizon_s", [](const Formation& f) { return f.scenario.simulation.horizon_s; })
      .def_property_readonly("output_interval_s",
                             [](const Formation& f) { return f.scenario.simulation.output_interval_s; })
      .def(
          "with_overrides",
          [](const Formation& f, const py::object& set) {
            std::vector<io::Override> all = f.overrides;
            for (auto& o : overrides_from(set)) all.push_back(std::move(o));
            return Formation{io::parse_formation_scenario(f.scenario.text, f.scenario.source, all), all};
          },
          py::arg("set"), "The same scenario with more overrides, checked like the file")
      .def("__repr__", [](const Formation& f) {
        return fmt::format("<emff.FormationScenario {} ({} craft, {})>", f.scenario.name, f.scenario.craft.size(),
                           f.scenario.source);
      });

  m.def(
      "paper_scenario", [](const py::object& set) { return io::paper_scenario(overrides_from(set)); },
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
