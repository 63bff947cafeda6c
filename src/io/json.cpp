#include "emff/io/json.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace emff::io {

nlohmann::json matrix_to_json(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json eigenvalues_to_json(const std::vector<std::complex<double>>& values) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& v : values) out.push_back({v.real(), v.imag()});
  return out;
}

nlohmann::json open_loop_to_json(const linear::OpenLoopAnalysis& a) {
  const auto& trim = a.linearization.trim;
  nlohmann::json j;
  j["nominal"] = {{"radius_m", trim.radius_m},
                  {"spin_rate_rad_s", trim.spin_rate_rad_s},
                  {"dipole_Am2", trim.dipole_Am2},
                  {"wheel_rate_rad_s", trim.wheel_rate_rad_s},
                  {"wheel_rate_rpm", trim.wheel_rate_rpm()},
                  {"centripetal_force_N", trim.centripetal_force_N},
                  {"em_torque_stiffness_Nm", trim.em_torque_stiffness_Nm}};
  nlohmann::json names = nlohmann::json::array();
  for (int i = 0; i < linear::kPaperStates; ++i) names.push_back(linear::paper_state_name(i));
  j["state_names"] = names;
  nlohmann::json inputs = nlohmann::json::array();
  for (int i = 0; i < model::kNumInputs; ++i) inputs.push_back(model::input_name(i));
  j["input_names"] = inputs;
  j["A"] = matrix_to_json(a.linearization.A);
  j["B"] = matrix_to_json(a.linearization.B);
  std::vector<std::complex<double>> eigenvalues;
  nlohmann::json modes = nlohmann::json::array();
  for (const auto& m : a.modes.modes) {
    eigenvalues.push_back(m.eigenvalue);
    nlohmann::json dominant = nlohmann::json::array();
    for (const auto& p : m.dominant) dominant.push_back({{"dof", p.dof}, {"share", p.share}});
    modes.push_back({{"eigenvalue", {m.eigenvalue.real(), m.eigenvalue.imag()}},
                     {"class", linear::to_string(m.classification)},
                     {"dominant_dofs", dominant}});
  }
  j["eigenvalues"] = eigenvalues_to_json(eigenvalues);
  j["modes"] = modes;
  j["mode_tolerance_relative"] = a.modes.relative_tolerance;
  const auto& c = a.controllability;
  nlohmann::json sv = nlohmann::json::array();
  for (Eigen::Index i = 0; i < c.singular_values.size(); ++i) sv.push_back(c.singular_values(i));
  nlohmann::json pbh = nlohmann::json::array();
  for (const auto& t : c.pbh) {
    pbh.push_back({{"eigenvalue", {t.eigenvalue.real(), t.eigenvalue.imag()}},
                   {"relative_margin", t.relative_margin},
                   {"controllable", t.controllable}});
  }
  j["controllability"] = {{"test", linear::to_string(c.test)},
                          {"rank", c.rank},
                          {"state_dimension", c.state_dimension},
                          {"singular_values", sv},
                          {"rank_relative_tolerance", c.rank_relative_tolerance},
                          {"pbh_relative_tolerance", c.pbh_relative_tolerance},
                          {"pbh", pbh},
                          {"uncontrollable_eigenvalues", eigenvalues_to_json(c.uncontrollable_eigenvalues)},
                          {"controllable", c.controllable},
                          {"stabilizable", c.stabilizable}};
  return j;
}

namespace {

std::vector<double> diagonal_to_json(const Eigen::MatrixXd& m) {
  const Eigen::VectorXd diagonal = m.diagonal();
  return {diagonal.data(), diagonal.data() + diagonal.size()};
}

}  // namespace

nlohmann::json lqr_design_to_json(const control::SteadySpinLqr& d) {
  std::vector<std::complex<double>> closed_loop(
      d.lqr.closed_loop_eigenvalues.data(),
      d.lqr.closed_loop_eigenvalues.data() + d.lqr.closed_loop_eigenvalues.size());
  double slowest = -INFINITY;
  for (const auto& e : closed_loop) slowest = std::max(slowest, e.real());
  return {{"cost_level", d.cost_level},
          {"K", matrix_to_json(d.lqr.K)},
          {"P", matrix_to_json(d.lqr.P)},
          // A matrix's diagonal is strided in memory: copy it into a vector before reading it as contiguous.
          {"Q_diagonal", diagonal_to_json(d.Q)},
          {"R_diagonal", diagonal_to_json(d.R)},
          {"closed_loop_eigenvalues", eigenvalues_to_json(closed_loop)},
          {"slowest_closed_loop_real_part", slowest},
          {"closed_loop_stable", slowest < 0},
          {"riccati_relative_residual", d.lqr.relative_residual},
          {"riccati_symmetry_error", d.lqr.symmetry_error},
          {"riccati_reciprocal_condition", d.lqr.reciprocal_condition}};
}

nlohmann::json integrator_statistics_to_json(const sim::IntegratorStatistics& s) {
  return {{"steps", s.steps},
          {"rhs_evaluations", s.rhs_evaluations},
          {"rhs_evaluations_for_jacobian", s.rhs_evaluations_for_jacobian},
          {"jacobian_evaluations", s.jacobian_evaluations},
          {"error_test_failures", s.error_test_failures},
          {"nonlinear_iterations", s.nonlinear_iterations},
          {"nonlinear_convergence_failures", s.nonlinear_convergence_failures},
          {"linear_solver_setups", s.linear_solver_setups},
          {"root_evaluations", s.root_evaluations},
          {"initial_step_s", s.initial_step},
          {"last_step_s", s.last_step},
          {"last_order", s.last_order}};
}

nlohmann::json dispersions_to_json(const MonteCarloSpec& spec) {
  nlohmann::json dispersions = nlohmann::json::array();
  for (const auto& d : spec.dispersions) {
    nlohmann::json j = {{"key", d.key}, {"distribution", to_string(d.distribution)}};
    if (d.distribution == Distribution::kNormal) {
      j["mean"] = d.mean;
      j["sigma"] = d.sigma;
      j["truncate_sigma"] = d.truncate_sigma;
    } else {
      j["low"] = d.low;
      j["high"] = d.high;
    }
    dispersions.push_back(j);
  }
  return dispersions;
}

nlohmann::json optional_number_json(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

nlohmann::json optional_text_json(const std::string& s) {
  return s.empty() ? nlohmann::json(nullptr) : nlohmann::json(s);
}

nlohmann::json vector_to_json(const Eigen::VectorXd& v) {
  return nlohmann::json(std::vector<double>(v.data(), v.data() + v.size()));
}

std::string csv_cell(const nlohmann::json& value) {
  if (value.is_null()) return "";
  if (value.is_boolean()) return value.get<bool>() ? "true" : "false";
  if (value.is_number_float()) return fmt::format("{:.17g}", value.get<double>());
  if (value.is_number()) return value.dump();
  if (value.is_string()) return value.get<std::string>();
  return value.dump();
}

}  // namespace emff::io
