#include "emff/io/formation_control_output.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <span>

#include "emff/io/csv_text.hpp"
#include "emff/io/digest.hpp"
#include "emff/io/json.hpp"
#include "emff/io/simulation_output.hpp"

namespace emff::io {
namespace {

nlohmann::json vector_json(const Eigen::VectorXd& v) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v(i));
  return out;
}

nlohmann::json complex_json(const Eigen::VectorXcd& v) {
  return eigenvalues_to_json(std::vector<std::complex<double>>(v.data(), v.data() + v.size()));
}

std::string input_name(const FormationScenario& s, int index) {
  const int craft = index / model::CraftInputLayout::kSize, local = index % model::CraftInputLayout::kSize;
  return local < model::CraftInputLayout::kMotorTorque
             ? fmt::format("{}.mu_{}_Am2", s.craft[static_cast<std::size_t>(craft)].name, local + 1)
             : fmt::format("{}.motor_{}_Nm", s.craft[static_cast<std::size_t>(craft)].name, local - 2);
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

std::string formation_bound_label(const FormationScenario& scenario, const std::string& bound) {
  const std::size_t dot = bound.find('.');
  if (bound.rfind("sc", 0) != 0 || dot == std::string::npos) return bound;
  int craft = 0;
  try {
    craft = std::stoi(bound.substr(2, dot - 2)) - 1;
  } catch (const std::exception&) {
    return bound;
  }
  if (craft < 0 || craft >= static_cast<int>(scenario.craft.size())) return bound;
  return scenario.craft[static_cast<std::size_t>(craft)].name + bound.substr(dot);
}

nlohmann::json formation_trim_to_json(const FormationScenario& scenario, const sim::DesignedFormation& f) {
  const model::FormationTrim& t = f.trim;
  nlohmann::json craft = nlohmann::json::array();
  for (std::size_t i = 0; i < scenario.craft.size(); ++i) {
    craft.push_back({{"name", scenario.craft[i].name},
                     {"position_m", vector_json(t.positions_m[i])},
                     {"required_force_N", vector_json(t.required_force_N[i])},
                     {"dipole_G_Am2", vector_json(t.dipole_G_Am2[i])},
                     {"dipole_B_Am2", vector_json(t.dipole_B_Am2[i])},
                     {"dipole_magnitude_Am2", t.dipole_G_Am2[i].norm()},
                     {"torque_G_Nm", vector_json(t.torque_G_Nm[i])},
                     {"wheel_rate_rad_s", vector_json(t.wheel_rate_rad_s[i])},
                     {"wheel_momentum_B_Nms", vector_json(t.wheel_momentum_B_Nms[i])},
                     {"motor_torque_Nm", vector_json(t.motor_torque_Nm[i])}});
  }
  return {{"spin_rate_rad_s", t.spin_rate_rad_s},
          {"wheel_momentum", scenario.control->wheel_momentum == model::WheelMomentumRule::kCancelOwnShare
                                 ? "cancel_own_share"
                                 : "rest_relative_to_body"},
          {"centre_of_mass_shift_m", vector_json(t.centre_of_mass_shift_m)},
          {"dipole_solution", "least norm (sum of |mu_i|^2), local minimum"},
          {"dipole_norm_Am2", t.dipole_norm_Am2},
          {"starts", t.starts},
          {"starts_converged", t.starts_converged},
          {"starts_at_minimum", t.starts_at_minimum},
          {"force_residual", t.force_residual},
          {"torque_residual", t.torque_residual},
          {"relative_equilibrium_residual", f.linearization.full.equilibrium_residual},
          {"total_angular_momentum_Nms", vector_json(t.total_angular_momentum_Nms)},
          {"spacecraft", craft}};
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
  double weakest = std::numeric_limits<double>::infinity();
  for (const auto& p : c.pbh) weakest = std::min(weakest, p.relative_margin);
  const Eigen::VectorXcd open = Eigen::EigenSolver<Eigen::MatrixXd>(lin.A, false).eigenvalues();
  return {
      {"kind", "formation_design"},
      {"scenario", scenario.source},
      {"scenario_sha256", sha256_hex(scenario.text)},
      {"formation", scenario.name},
      {"cost_level", d.cost_level},
      {"trim", formation_trim_to_json(scenario, f)},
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
        {"kalman_rank", c.rank},
        {"state_dimension", c.state_dimension},
        {"smallest_pbh_margin", weakest},
        {"uncontrollable_eigenvalues", eigenvalues_to_json(c.uncontrollable_eigenvalues)}}},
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

nlohmann::json formation_closed_loop_summary_json(const FormationScenario& scenario, const sim::DesignedFormation& f,
                                                  const sim::FormationClosedLoopResult& r) {
  const sim::Outcome& o = r.outcome;
  const sim::FormationMomentumBudget& m = r.momentum;
  nlohmann::json peaks = nlohmann::json::object();
  for (Eigen::Index i = 0; i < r.inputs.rows(); ++i) {
    peaks[input_name(scenario, static_cast<int>(i))] = r.inputs.row(i).cwiseAbs().maxCoeff();
  }
  return {
      {"kind", "formation_closed_loop"},
      {"scenario", scenario.source},
      {"scenario_sha256", sha256_hex(scenario.text)},
      {"formation", scenario.name},
      {"cost_level", f.design.cost_level},
      {"spacecraft_count", scenario.craft.size()},
      {"converged", o.converged()},
      {"outcome",
       {{"verdict", to_string(o.verdict)},
        {"class", to_string(classify(o.verdict))},
        {"diverged_at_s", o.diverged_at_s ? nlohmann::json(*o.diverged_at_s) : nlohmann::json(nullptr)},
        {"first_failing_bound", formation_bound_label(scenario, o.first_failing_dof)},
        {"solver_flag", o.solver_flag},
        {"solver_message", o.solver_message},
        {"initial_scaled_deviation", o.initial_scaled_deviation},
        {"final_scaled_deviation", finite_or_null(o.final_scaled_deviation)},
        {"convergence_fraction", r.options.convergence_fraction}}},
      {"final_equilibrium", {{"spectral_abscissa", r.final_spectral_abscissa}, {"stable", r.final_equilibrium_stable}}},
      {"horizon_s", r.options.horizon_s},
      {"final_time_s", r.final_time_s},
      {"max_nonlinear_minus_linear", r.max_nonlinear_minus_linear},
      {"peak_inputs_output_samples", peaks},
      {"momentum",
       {{"initial_Nms", vector_json(m.initial_Nms)},
        {"final_Nms", vector_json(m.final_Nms)},
        {"external_impulse_Nms", vector_json(m.external_impulse_Nms)},
        {"residual_Nms", m.residual_Nms},
        {"scale_Nms", m.scale_Nms},
        {"linear_momentum_change_Ns", m.linear_momentum_change_Ns},
        {"linear_momentum_scale_Ns", m.linear_momentum_scale_Ns}}},
      {"integrator",
       {{"method", r.options.integrator.method == sim::Method::kBdf ? "bdf" : "adams"},
        {"jacobian", "exact (AutoDiff)"},
        {"relative_tolerance", r.options.integrator.relative_tolerance}}},
      {"statistics", integrator_statistics_to_json(r.statistics)},
      {"wall_time_s", r.wall_time_s},
  };
}

nlohmann::json formation_boundary_json(const FormationScenario& scenario, const sim::DesignedFormation& f,
                                       const sim::FormationClosedLoopOptions& options,
                                       const sim::FormationBoundaryScan& b) {
  auto optional_number = [](const std::optional<double>& v) {
    return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
  };
  auto optional_text = [](const std::string& v) { return v.empty() ? nlohmann::json(nullptr) : nlohmann::json(v); };
  auto trial_json = [&](const sim::FormationBoundaryTrial& t) {
    return nlohmann::json{{"offset_percent", t.offset_percent},
                          {"outcome", sim::to_string(t.verdict)},
                          {"verdict_class", sim::to_string(t.verdict_class())},
                          {"converged", t.verdict == sim::Verdict::kConverged},
                          {"first_failing_bound", optional_text(formation_bound_label(scenario, t.first_failing_dof))},
                          {"diverged_at_s", optional_number(t.diverged_at_s)},
                          {"final_spectral_abscissa", optional_number(t.final_spectral_abscissa)},
                          {"final_scaled_deviation", finite_or_null(t.final_scaled_deviation)},
                          {"final_time_s", t.final_time_s},
                          {"solver_message", optional_text(t.solver_message)},
                          {"steps", t.steps}};
  };
  nlohmann::json trials = nlohmann::json::array();
  for (const auto& t : b.trials) trials.push_back(trial_json(t));
  const nlohmann::json transitions = boundary_transitions_json(b.transitions);
  return {{"kind", "formation_boundary"},
          {"scenario", scenario.source},
          {"scenario_sha256", sha256_hex(scenario.text)},
          {"formation", scenario.name},
          {"cost_level", f.design.cost_level},
          {"spacecraft_count", scenario.craft.size()},
          {"direction", sim::to_string(b.direction)},
          {"low_percent", b.low_percent},
          {"high_percent", b.high_percent},
          {"grid_step_percent", b.grid_step_percent},
          {"precision_percent", b.precision_percent},
          {"reach_percent", b.reach_percent},
          {"reach_bound", formation_bound_label(scenario, b.reach_bound)},
          {"critical_offset_percent", optional_number(b.critical_offset_percent)},
          {"critical_bracket_percent",
           b.critical_bracket ? nlohmann::json({b.critical_bracket->below_percent, b.critical_bracket->above_percent})
                              : nlohmann::json(nullptr)},
          {"critical_bracket_below",
           b.critical_bracket ? nlohmann::json(sim::to_string(b.critical_bracket->below)) : nlohmann::json(nullptr)},
          {"critical_failure", b.critical_failure ? trial_json(*b.critical_failure) : nlohmann::json(nullptr)},
          {"fails_at_low_end", b.fails_at_low_end},
          {"nothing_fails", b.nothing_fails},
          {"unresolved_trials", b.unresolved},
          {"transitions", transitions},
          {"perturbation", {{"size", options.perturbation_size}, {"seed", options.perturbation_seed}}},
          {"horizon_s", options.horizon_s},
          {"relative_tolerance", options.integrator.relative_tolerance},
          {"trials", trials},
          {"wall_time_s", b.wall_time_s}};
}

std::string formation_closed_loop_csv(const FormationScenario& scenario, const sim::DesignedFormation& f,
                                      const sim::FormationClosedLoopResult& r) {
  std::string out = "time_s";
  const int n = f.chart.size();
  for (int i = 0; i < n; ++i) out += fmt::format(",{}", formation_coordinate_name(scenario, f.chart, i));
  const bool linear = r.linear_deviation.cols() == static_cast<Eigen::Index>(r.times_s.size());
  if (linear) {
    for (int i = 0; i < n; ++i) out += fmt::format(",linear.{}", formation_coordinate_name(scenario, f.chart, i));
  }
  for (Eigen::Index i = 0; i < r.inputs.rows(); ++i)
    out += fmt::format(",{}", input_name(scenario, static_cast<int>(i)));
  CsvText csv(out, r.times_s.size(), static_cast<std::size_t>((linear ? 2 : 1) * n + r.inputs.rows() + 1));
  auto column = [](const Eigen::MatrixXd& m, Eigen::Index c) {
    return std::span<const double>(m.col(c).data(), static_cast<std::size_t>(m.rows()));
  };
  for (std::size_t j = 0; j < r.times_s.size(); ++j) {
    const auto c = static_cast<Eigen::Index>(j);
    csv.number(r.times_s[j]);
    csv.numbers(column(r.deviation, c));
    if (linear) csv.numbers(column(r.linear_deviation, c));
    csv.numbers(column(r.inputs, c));
    csv.end_row();
  }
  return csv.take();
}

}  // namespace emff::io
