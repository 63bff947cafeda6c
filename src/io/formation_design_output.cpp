#include "emff/io/formation_design_output.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>

#include "emff/io/csv_text.hpp"
#include "emff/io/digest.hpp"
#include "emff/io/json.hpp"

namespace emff::io {
namespace {

nlohmann::json complex_json(const Eigen::VectorXcd& v) {
  return eigenvalues_to_json(std::vector<std::complex<double>>(v.data(), v.data() + v.size()));
}

/// The weakest PBH margin over every eigenvalue, or null where the staircase decided (it tests none of the
/// controllable eigenvalues, so their margins are not known; the uncontrollable ones have theirs in `pbh`).
nlohmann::json smallest_pbh_margin_json(const linear::ControllabilityReport& c) {
  if (c.test != linear::ControllabilityTest::kEveryEigenvalue) return nullptr;
  double weakest = std::numeric_limits<double>::infinity();
  for (const auto& p : c.pbh) weakest = std::min(weakest, p.relative_margin);
  return weakest;
}

}  // namespace

std::string formation_coordinate_name(const FormationScenario& scenario, const model::RotatingFrameChart& chart,
                                      int index) {
  const std::string generic = chart.coordinate_name(index);  // "sc<k>.<coordinate>"
  const std::size_t dot = generic.find('.');
  const int craft = std::stoi(generic.substr(2, dot - 2)) - 1;
  return fmt::format("{}{}", scenario.craft[static_cast<std::size_t>(craft)].name,
                     std::string_view(generic).substr(dot));
}

nlohmann::json formation_trim_to_json(const FormationScenario& scenario, const model::FormationTrim& t,
                                      double equilibrium_residual) {
  nlohmann::json craft = nlohmann::json::array();
  for (std::size_t i = 0; i < scenario.craft.size(); ++i) {
    craft.push_back({{"name", scenario.craft[i].name},
                     {"position_m", vector_to_json(t.positions_m[i])},
                     {"required_force_N", vector_to_json(t.required_force_N[i])},
                     {"dipole_G_Am2", vector_to_json(t.dipole_G_Am2[i])},
                     {"dipole_B_Am2", vector_to_json(t.dipole_B_Am2[i])},
                     {"dipole_magnitude_Am2", t.dipole_G_Am2[i].norm()},
                     {"torque_G_Nm", vector_to_json(t.torque_G_Nm[i])},
                     {"wheel_rate_rad_s", vector_to_json(t.wheel_rate_rad_s[i])},
                     {"wheel_momentum_B_Nms", vector_to_json(t.wheel_momentum_B_Nms[i])},
                     {"motor_torque_Nm", vector_to_json(t.motor_torque_Nm[i])}});
  }
  return {
      {"spin_rate_rad_s", t.spin_rate_rad_s},
      {"wheel_momentum", scenario.control->wheel_momentum == model::WheelMomentumRule::kCancelOwnShare
                             ? "cancel_own_share"
                             : "rest_relative_to_body"},
      {"centre_of_mass_shift_m", vector_to_json(t.centre_of_mass_shift_m)},
      {"dipole_solution",
       t.dipole_choice == "least norm" ? std::string("least norm (sum of |mu_i|^2), local minimum") : t.dipole_choice},
      {"other_local_minima", t.other_minima_G_Am2.size()},
      {"family_dimension", t.family_dimension >= 0 ? nlohmann::json(t.family_dimension) : nlohmann::json()},
      {"dipole_norm_Am2", t.dipole_norm_Am2},
      {"starts", t.starts},
      {"starts_converged", t.starts_converged},
      {"starts_at_minimum", t.starts_at_minimum},
      {"force_residual", t.force_residual},
      {"torque_residual", t.torque_residual},
      {"relative_equilibrium_residual", equilibrium_residual},
      {"total_angular_momentum_Nms", vector_to_json(t.total_angular_momentum_Nms)},
      {"spacecraft", craft}};
}

nlohmann::json formation_weights_to_json(const FormationScenario& scenario, const control::FormationLqrWeights& w) {
  static const char* const families[] = {"position_per_m2",           "velocity_s2_per_m2", "attitude_per_rad2",
                                         "attitude_rate_s2_per_rad2", "dipole_per_A2m4",    "motor_torque_per_N2m2"};
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t i = 0; i < w.craft.size(); ++i) {
    const control::CraftLqrWeights& c = w.craft[i];
    const Eigen::Vector3d* values[] = {&c.position_per_m2,           &c.velocity_s2_per_m2, &c.attitude_per_rad2,
                                       &c.attitude_rate_s2_per_rad2, &c.dipole_per_A2m4,    &c.motor_torque_per_N2m2};
    nlohmann::json craft = {{"name", scenario.craft[i].name}};
    nlohmann::json from_array = nlohmann::json::array();
    for (std::size_t k = 0; k < std::size(families); ++k) {
      craft[families[k]] = {(*values[k])(0), (*values[k])(1), (*values[k])(2)};
      if (!w.given.empty() && !w.given[i][k]) from_array.push_back(families[k]);
    }
    // The families no table gave: Bryson's rule on the array (docs/n-craft-control.md, "Weights from the array").
    craft["from_array"] = from_array;
    out.push_back(craft);
  }
  return out;
}

nlohmann::json formation_design_to_json(const FormationScenario& scenario, const sim::DesignedFormation& f) {
  const linear::FormationLinearization& lin = f.linearization;
  const control::FormationLqr& d = f.design;
  nlohmann::json dropped = nlohmann::json::array(), reduced = nlohmann::json::array();
  for (int j : lin.dropped) dropped.push_back(formation_coordinate_name(scenario, f.chart, j));
  const int last = f.chart.craft_offset(f.chart.model().craft_count() - 1);
  for (int j : lin.kept) {
    if (j < last || j >= last + 6) reduced.push_back(formation_coordinate_name(scenario, f.chart, j));
  }
  const auto& c = lin.controllability;
  const nlohmann::json weakest = smallest_pbh_margin_json(c);
  const Eigen::VectorXcd open = Eigen::EigenSolver<Eigen::MatrixXd>(lin.A, false).eigenvalues();
  return {
      {"kind", "formation_design"},
      {"scenario", scenario.source},
      {"scenario_sha256", sha256_hex(scenario.text)},
      {"formation", scenario.name},
      {"cost_level", d.cost_level},
      {"trim", formation_trim_to_json(scenario, f.trim, f.linearization.full.equilibrium_residual)},
      {"linearization",
       {{"chart_coordinates", f.chart.size()},
        {"dropped_coordinates", dropped},
        {"reduced_states", reduced},
        {"reduced_state_count", lin.A.rows()},
        {"centre_of_mass_residual", lin.centre_of_mass_residual},
        {"invariance_residual", lin.invariance_residual},
        {"open_loop_eigenvalues", complex_json(open)}}},
      {"controllability",
       {{"controllable", c.controllable},
        {"stabilizable", c.stabilizable},
        {"test", linear::to_string(c.test)},
        {"kalman_rank", c.rank},
        {"state_dimension", c.state_dimension},
        {"smallest_pbh_margin", weakest},
        {"uncontrollable_eigenvalues", eigenvalues_to_json(c.uncontrollable_eigenvalues)}}},
      {"weights", formation_weights_to_json(scenario, f.weights)},
      {"riccati_relative_residual", d.lqr.relative_residual},
      {"riccati_symmetry_error", d.lqr.symmetry_error},
      {"riccati_reciprocal_condition", d.lqr.reciprocal_condition},
      {"gain_shape", {d.lqr.K.rows(), d.lqr.K.cols()}},
      {"gain", matrix_to_json(d.lqr.K)},
      {"closed_loop_eigenvalues", complex_json(d.closed_loop_eigenvalues)},
      {"eigenvalue_origins",
       {{"designed", d.lqr.closed_loop_eigenvalues.size()},
        {"centre_of_mass", d.centre_of_mass_eigenvalues.size()},
        {"dropped_coordinates", d.dropped_zero_eigenvalues}}},
      {"designed_eigenvalues", complex_json(d.lqr.closed_loop_eigenvalues)},
      {"centre_of_mass_eigenvalues", complex_json(d.centre_of_mass_eigenvalues)},
      {"accounting_error", d.accounting_error},
  };
}

nlohmann::json formation_analysis_to_json(const FormationScenario& scenario, const model::FormationTrim& trim,
                                          const model::RotatingFrameChart& chart,
                                          const linear::FormationLinearization& lin) {
  std::vector<std::string> names;
  for (const std::string& generic : lin.reduced_names) {
    const std::size_t dot = generic.find('.');
    names.push_back(scenario.craft[static_cast<std::size_t>(std::stoi(generic.substr(2, dot - 2)) - 1)].name +
                    generic.substr(dot));
  }
  const linear::ModalAnalysis modes = linear::analyze_state_modes(lin.A, names, lin.reduced_scale);
  nlohmann::json eigenvalues = nlohmann::json::array(), mode_list = nlohmann::json::array();
  for (const auto& m : modes.modes) {
    eigenvalues.push_back({m.eigenvalue.real(), m.eigenvalue.imag()});
    nlohmann::json dofs = nlohmann::json::array();
    for (const auto& p : m.dominant) dofs.push_back({{"dof", p.dof}, {"share", p.share}});
    mode_list.push_back({{"eigenvalue", {m.eigenvalue.real(), m.eigenvalue.imag()}},
                         {"class", linear::to_string(m.classification)},
                         {"dofs", dofs}});
  }
  const auto& c = lin.controllability;
  const nlohmann::json weakest = smallest_pbh_margin_json(c);
  // The actuators as built against what the trim needs of them.
  nlohmann::json actuators = nlohmann::json::array();
  const double rpm = 60.0 / (2.0 * std::numbers::pi);
  for (std::size_t i = 0; i < scenario.craft.size(); ++i) {
    const int craft = static_cast<int>(i);
    nlohmann::json axes = nlohmann::json::array();
    for (int a = 0; a < 3; ++a) {
      const bool stores = scenario.craft[i].parameters.wheel_stores_momentum(a);
      axes.push_back(
          {{"axis", a + 1},
           {"trim_dipole_Am2", std::abs(trim.dipole_B_Am2[i](a))},
           {"dipole_limit_Am2", optional_number_json(scenario.limits.dipole(craft, a))},
           {"trim_motor_torque_Nm", std::abs(trim.motor_torque_Nm[i](a))},
           {"torque_limit_Nm", optional_number_json(scenario.limits.torque(craft, a))},
           {"wheel_stores_momentum", stores},
           {"trim_wheel_rate_rpm", stores ? nlohmann::json(trim.wheel_rate_rad_s[i](a) * rpm) : nlohmann::json()},
           {"wheel_speed_limit_rpm", stores && scenario.limits.wheel_speed(craft, a)
                                         ? nlohmann::json(*scenario.limits.wheel_speed(craft, a) * rpm)
                                         : nlohmann::json()}});
    }
    actuators.push_back({{"name", scenario.craft[i].name}, {"axes", axes}});
  }
  return {{"kind", "formation_analysis"},
          {"scenario", scenario.source},
          {"scenario_sha256", sha256_hex(scenario.text)},
          {"formation", scenario.name},
          {"trim", formation_trim_to_json(scenario, trim, lin.full.equilibrium_residual)},
          {"chart_coordinates", chart.size()},
          {"reduced_states", names},
          {"open_loop",
           {{"eigenvalues", eigenvalues},
            {"modes", mode_list},
            {"spectral_radius", modes.spectral_radius},
            {"relative_tolerance", modes.relative_tolerance}}},
          {"controllability",
           {{"controllable", c.controllable},
            {"stabilizable", c.stabilizable},
            {"test", linear::to_string(c.test)},
            {"rank", c.rank},
            {"state_dimension", c.state_dimension},
            {"smallest_pbh_margin", weakest},
            {"uncontrollable_eigenvalues", eigenvalues_to_json(c.uncontrollable_eigenvalues)}}},
          {"plant_force_model", scenario.force_model == model::ForceModel::kNearField ? "near_field" : "far_field"},
          {"actuators", actuators}};
}

}  // namespace emff::io
