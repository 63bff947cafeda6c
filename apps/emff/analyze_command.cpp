// `emff analyze`: trim, open-loop spectrum with mode classes, controllability (paper Sec. III.B-IV.B).
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <numbers>

#include "commands.hpp"
#include "emff/io/actuators_json.hpp"
#include "emff/io/json.hpp"
#include "emff/linear/open_loop.hpp"
#include "emff/model/steady_spin.hpp"
#include "emff/model/two_craft_model.hpp"

namespace emff::cli {
namespace {

struct AnalyzeOptions {
  ScenarioOption scenario;
  bool json = false;
};

void print_actuators(const nlohmann::json& j) {
  fmt::print("Actuators as built (issue 16; docs/near-field.md)\n");
  const double trim_dipole = j["trim_dipole_Am2"].get<double>();
  if (j["dipole_limit_Am2"].is_null()) {
    fmt::print("  dipole limit                  none (the trim needs {:.4e} A·m² from coil 1)\n", trim_dipole);
  } else {
    const double limit = j["dipole_limit_Am2"].get<double>();
    fmt::print("  dipole limit                  {:.4e} A·m² from {}\n", limit,
               j["dipole_limit_origin"].get<std::string>());
    fmt::print("                                the trim needs {:.4e} A·m² ({:.1f} % of it)\n", trim_dipole,
               100.0 * trim_dipole / limit);
  }
  if (!j["torque_limit_Nm"].is_null()) {
    fmt::print("  wheel torque limit            {:.4g} N·m per motor (the trim needs none)\n",
               j["torque_limit_Nm"].get<double>());
  }
  if (!j["rw3_speed_limit_rpm"].is_null()) {
    fmt::print("  RW-3 speed limit              {:.6g} rpm; the trim runs it at {:.6g} rpm ({:.1f} %)\n",
               j["rw3_speed_limit_rpm"].get<double>(), j["trim_rw3_rate_rpm"].get<double>(),
               100.0 * std::abs(j["trim_rw3_rate_rpm"].get<double>()) / j["rw3_speed_limit_rpm"].get<double>());
  }
  fmt::print("  plant force model             {}\n", j["plant_force_model"].get<std::string>() == "near_field"
                                                         ? "near field: the coils' exact fields (controller: far field)"
                                                         : "far field: point dipoles");
  if (j.contains("near_over_far_attraction_at_trim")) {
    fmt::print(
        "  coils at the trim             R = {:g} m, d/R = {:.4g}: the coils attract {:+.3f} % against the "
        "dipoles\n",
        j["coil_radius_m"].get<double>(), j["separation_over_coil_radius"].get<double>(),
        100.0 * (j["near_over_far_attraction_at_trim"].get<double>() - 1.0));
  }
  fmt::print("\n");
}

void print_text(const io::Scenario& scenario, const linear::OpenLoopAnalysis& a) {
  const auto& trim = a.linearization.trim;
  const double spin = trim.spin_rate_rad_s;
  fmt::print("emff analyze: {}\n\n", scenario.source);
  fmt::print("Steady-spin trim (Sec. III.B)\n");
  fmt::print("  radius r0                     {:.6g} m (separation {:.6g} m)\n", trim.radius_m, 2 * trim.radius_m);
  fmt::print("  spin rate                     {:.6e} rad/s (period {:.6g} s)\n", spin,
             2 * std::numbers::pi / std::abs(spin));
  fmt::print("  nominal dipole muA1 = muB1    {:.6e} A·m²  (Eq. 49; other coils 0, Eq. 50)\n", trim.dipole_Am2);
  fmt::print("  RW-3 rate (relative to body)  {:.6g} rad/s = {:.6g} rpm  (Eqs. 56-57)\n", trim.wheel_rate_rad_s,
             trim.wheel_rate_rpm());
  fmt::print("  centripetal force per craft   {:.6e} N  (Eq. 48)\n\n", trim.centripetal_force_N);
  print_actuators(io::actuators_to_json(scenario, trim));

  fmt::print("Open-loop eigenvalues of A (18 states, Eq. 67), 1/s; class tolerance {:.0e} of the spectral radius\n",
             a.modes.relative_tolerance);
  fmt::print("  {:>3}  {:>14}  {:>14}  {:>10}  {:<16}  {}\n", "#", "real", "imag", "|λ|/φ̇0", "class", "dominant DOFs");
  int index = 1;
  for (const auto& m : a.modes.modes) {
    std::string dofs;
    for (const auto& p : m.dominant)
      dofs += fmt::format("{}{} {:.0f}%", dofs.empty() ? "" : ", ", p.dof, 100 * p.share);
    fmt::print("  {:>3}  {:>14.6e}  {:>14.6e}  {:>10.5g}  {:<16}  {}\n", index++, m.eigenvalue.real(),
               m.eigenvalue.imag(), std::abs(m.eigenvalue) / std::abs(spin), linear::to_string(m.classification), dofs);
  }
  using linear::ModeClass;
  fmt::print("  summary: {} at the origin, {} unstable real, {} stable real, {} on the imaginary axis, {} other\n\n",
             a.modes.count(ModeClass::kZero), a.modes.count(ModeClass::kUnstableReal),
             a.modes.count(ModeClass::kStableReal), a.modes.count(ModeClass::kOscillatory),
             static_cast<int>(a.modes.modes.size()) - a.modes.count(ModeClass::kZero) -
                 a.modes.count(ModeClass::kUnstableReal) - a.modes.count(ModeClass::kStableReal) -
                 a.modes.count(ModeClass::kOscillatory));

  const auto& c = a.controllability;
  fmt::print("Controllability (Sec. IV.B), states and inputs scaled by their physical magnitudes\n");
  fmt::print("  rank of the scaled controllability matrix: {} of {} (paper Eq. 76: 18); tolerance {:.0e}\n", c.rank,
             c.state_dimension, c.rank_relative_tolerance);
  std::string sv;
  for (Eigen::Index i = 0; i < c.singular_values.size(); ++i) sv += fmt::format(" {:.3e}", c.singular_values(i));
  fmt::print("  singular values:{}\n", sv);
  double smallest = INFINITY;
  std::complex<double> at;
  for (const auto& t : c.pbh) {
    if (t.relative_margin < smallest) {
      smallest = t.relative_margin;
      at = t.eigenvalue;
    }
  }
  fmt::print(
      "  PBH test: {} of {} eigenvalues controllable (smallest relative margin {:.3e} at λ = {:.4e}{:+.4e}i; "
      "tolerance {:.0e})\n",
      c.pbh.size() - c.uncontrollable_eigenvalues.size(), c.pbh.size(), smallest, at.real(), at.imag(),
      c.pbh_relative_tolerance);
  for (const auto& e : c.uncontrollable_eigenvalues)
    fmt::print("  uncontrollable: λ = {:.6e}{:+.6e}i\n", e.real(), e.imag());
  fmt::print("  controllable: {}; stabilizable: {}\n", c.controllable ? "yes" : "no", c.stabilizable ? "yes" : "no");
}

}  // namespace

void register_analyze(CLI::App& app) {
  auto options = std::make_shared<AnalyzeOptions>();
  CLI::App* cmd =
      app.add_subcommand("analyze", "Trim, open-loop eigenvalues and controllability (paper Sec. III-IV.B)");
  add_scenario_option(cmd, options->scenario);
  cmd->add_flag("--json", options->json, "Print one JSON object on stdout instead of the text report");
  cmd->callback([options] {
    const io::Scenario scenario = load_scenario_option(options->scenario);
    const model::TwoCraftModel model(scenario.parameters);
    const linear::OpenLoopAnalysis analysis = linear::analyze_open_loop(model);
    if (options->json) {
      nlohmann::json j = io::open_loop_to_json(analysis);
      j["scenario"] = scenario.source;
      j["actuators"] = io::actuators_to_json(scenario, analysis.linearization.trim);
      std::cout << j.dump(2) << "\n";
    } else {
      print_text(scenario, analysis);
    }
  });
}

}  // namespace emff::cli
