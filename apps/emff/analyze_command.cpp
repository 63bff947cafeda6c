// `emff analyze`: trim, open-loop spectrum with mode classes, controllability (paper Sec. III.B-IV.B).
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <numbers>

#include "commands.hpp"
#include "emff/io/actuators_json.hpp"
#include "emff/io/formation_design_output.hpp"
#include "emff/io/json.hpp"
#include "emff/linear/formation_linearization.hpp"
#include "emff/linear/open_loop.hpp"
#include "emff/model/formation_trim.hpp"
#include "emff/model/steady_spin.hpp"
#include "emff/model/two_craft_model.hpp"

namespace emff::cli {
namespace {

struct AnalyzeOptions {
  ScenarioOption scenario;
  bool json = false;
};

void print_actuators(const nlohmann::json& j) {
  fmt::print("Actuators as built (docs/near-field.md)\n");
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

void print_text(const io::PairScenario& scenario, const linear::OpenLoopAnalysis& a) {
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

/// A closed-loop formation's trim, reduced open loop and controllability, and its actuators against the trim.
void analyze_formation(const io::FormationScenario& scenario, bool json) {
  if (!scenario.control) {
    throw std::invalid_argument(fmt::format(
        "{}: an open-loop formation has no steady spin to analyze; give it a [spin] table (docs/n-craft-control.md), "
        "or run it with emff simulate",
        scenario.source));
  }
  const model::NCraftModel model = scenario.model();
  model::FormationTrim trim;
  try {
    trim = model::trim_formation(scenario.trim_request());
  } catch (const model::FormationTrimError& e) {
    throw model::FormationTrimError(fmt::format("{}: {}", scenario.source, e.what()));
  }
  const model::RotatingFrameChart chart = linear::formation_chart(model, trim);
  const linear::FormationLinearization lin =
      linear::linearize_formation(chart, trim.input, linear::formation_input_scale(model, trim));
  const nlohmann::json j = io::formation_analysis_to_json(scenario, trim, chart, lin);
  if (json) {
    std::cout << j.dump(2) << "\n";
    return;
  }
  fmt::print("emff analyze: {} — formation \"{}\", {} spacecraft\n\n", scenario.source, scenario.name,
             scenario.craft.size());
  fmt::print("Steady spin at {:.6g} rad/s (period {:.6g} s): least-norm dipoles, {} of {} starts at the minimum\n",
             trim.spin_rate_rad_s, 2 * std::numbers::pi / std::abs(trim.spin_rate_rad_s), trim.starts_at_minimum,
             trim.starts);
  for (std::size_t i = 0; i < scenario.craft.size(); ++i) {
    fmt::print("  {:<10} |μ| {:10.4e} A·m²  wheel rates ({:.4g}, {:.4g}, {:.4g}) rad/s\n", scenario.craft[i].name,
               trim.dipole_G_Am2[i].norm(), trim.wheel_rate_rad_s[i].x(), trim.wheel_rate_rad_s[i].y(),
               trim.wheel_rate_rad_s[i].z());
  }
  fmt::print("  force residual {:.2e}, relative-equilibrium residual {:.2e}\n\n", trim.force_residual,
             lin.full.equilibrium_residual);
  fmt::print(
      "Open-loop eigenvalues of the reduced A ({} states; the centre of mass and {} wheel rates set apart), "
      "1/s\n",
      lin.A.rows(), lin.dropped.size());
  int index = 1;
  for (const auto& m : j["open_loop"]["modes"]) {
    std::string dofs;
    for (const auto& p : m["dofs"]) {
      dofs += fmt::format("{}{} {:.0f}%", dofs.empty() ? "" : ", ", p["dof"].get<std::string>(),
                          100 * p["share"].get<double>());
    }
    fmt::print("  {:>3}  {:>14.6e}  {:>14.6e}  {:<16}  {}\n", index++, m["eigenvalue"][0].get<double>(),
               m["eigenvalue"][1].get<double>(), m["class"].get<std::string>(), dofs);
  }
  const auto& c = lin.controllability;
  fmt::print("\nControllability of the reduced system, scaled: {} (Kalman rank {} of {}); stabilizable: {}\n",
             c.controllable ? "controllable" : "NOT controllable", c.rank, c.state_dimension,
             c.stabilizable ? "yes" : "no");
  for (const auto& e : c.uncontrollable_eigenvalues) {
    fmt::print("  uncontrollable: λ = {:.6e}{:+.6e}i\n", e.real(), e.imag());
  }
  fmt::print("\nActuators as built against the trim\n");
  for (const auto& craft : j["actuators"]) {
    for (const auto& axis : craft["axes"]) {
      std::string limits;
      if (!axis["dipole_limit_Am2"].is_null()) {
        limits += fmt::format(", coil limit {:.4e} A·m²", axis["dipole_limit_Am2"].get<double>());
      }
      if (!axis["wheel_speed_limit_rpm"].is_null()) {
        limits += fmt::format(", wheel limit {:.6g} rpm", axis["wheel_speed_limit_rpm"].get<double>());
      }
      fmt::print("  {:<10} axis {}: coil {:.4e} A·m²{}{}\n", craft["name"].get<std::string>(), axis["axis"].get<int>(),
                 axis["trim_dipole_Am2"].get<double>(),
                 axis["wheel_stores_momentum"].get<bool>()
                     ? fmt::format(", wheel {:.6g} rpm", axis["trim_wheel_rate_rpm"].get<double>())
                     : fmt::format(", motor {:.4g} N·m", axis["trim_motor_torque_Nm"].get<double>()),
                 limits);
    }
  }
}

}  // namespace

void register_analyze(CLI::App& app) {
  auto options = std::make_shared<AnalyzeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "analyze",
      "Trim, open-loop eigenvalues and controllability (paper Sec. III-IV.B), of the paper's pair or "
      "of a closed-loop formation (its reduced system)");
  add_scenario_option(cmd, options->scenario);
  cmd->add_flag("--json", options->json, "Print one JSON object on stdout instead of the text report");
  cmd->callback([options] {
    const io::Scenario scenario = load_scenario_option(options->scenario);
    if (const io::FormationScenario* formation = scenario.formation()) {
      analyze_formation(*formation, options->json);
      return;
    }
    const io::PairScenario& pair = *scenario.pair();
    const model::TwoCraftModel model(pair.parameters);
    const linear::OpenLoopAnalysis analysis = linear::analyze_open_loop(model);
    if (options->json) {
      nlohmann::json j = io::open_loop_to_json(analysis);
      j["scenario"] = pair.source;
      j["actuators"] = io::actuators_to_json(pair, analysis.linearization.trim);
      std::cout << j.dump(2) << "\n";
    } else {
      print_text(pair, analysis);
    }
  });
}

}  // namespace emff::cli
