#include "emff/io/formation_output.hpp"

#include <fmt/format.h>

#include <cmath>

#include "emff/io/csv_text.hpp"
#include "emff/io/digest.hpp"
#include "emff/io/json.hpp"

namespace emff::io {
namespace {

nlohmann::json drift_json(const sim::ConservationDrift& d, bool expected_constant) {
  return {{"max_change", d.max_change},
          {"scale", d.scale},
          {"relative", finite_or_null(d.relative)},
          {"expected_constant", expected_constant}};
}

}  // namespace

const std::vector<std::string>& formation_state_column_suffixes() {
  static const std::vector<std::string> suffixes = {
      "r_x_m", "r_y_m", "r_z_m",     "v_x_m_s",   "v_y_m_s",   "v_z_m_s",       "q_w",           "q_x",
      "q_y",   "q_z",   "w_1_rad_s", "w_2_rad_s", "w_3_rad_s", "wheel_1_rad_s", "wheel_2_rad_s", "wheel_3_rad_s"};
  return suffixes;
}

std::string formation_states_csv(const FormationScenario& scenario, const sim::FormationSimulationResult& result) {
  std::string header = "time_s";
  for (const auto& c : scenario.craft) {
    for (const auto& suffix : formation_state_column_suffixes()) header += "," + c.name + "." + suffix;
  }
  CsvText csv(header, result.times_s.size(), static_cast<std::size_t>(result.states.rows() + 1));
  for (std::size_t j = 0; j < result.times_s.size(); ++j) {
    const auto column = static_cast<Eigen::Index>(j);
    csv.number(result.times_s[j]);
    csv.numbers({result.states.col(column).data(), static_cast<std::size_t>(result.states.rows())});
    csv.end_row();
  }
  return csv.take();
}

std::string formation_invariants_csv(const FormationScenario& scenario, const sim::FormationSimulationResult& result) {
  std::string header = "time_s,P_x_Ns,P_y_Ns,P_z_Ns,H_x_kg_m2_s,H_y_kg_m2_s,H_z_kg_m2_s,E_J";
  for (const auto& c : scenario.craft) header += "," + c.name + ".q_norm";
  CsvText csv(header, result.times_s.size(), static_cast<std::size_t>(8 + result.quaternion_norms.rows()));
  for (std::size_t j = 0; j < result.times_s.size(); ++j) {
    const auto column = static_cast<Eigen::Index>(j);
    csv.number(result.times_s[j]);
    for (int k = 0; k < 3; ++k) csv.number(result.linear_momentum_Ns(k, column));
    for (int k = 0; k < 3; ++k) csv.number(result.angular_momentum_kg_m2_s(k, column));
    csv.number(result.energy_J(column));
    for (Eigen::Index i = 0; i < result.quaternion_norms.rows(); ++i) csv.number(result.quaternion_norms(i, column));
    csv.end_row();
  }
  return csv.take();
}

nlohmann::json formation_summary_json(const FormationScenario& scenario, const sim::FormationSimulationResult& r) {
  nlohmann::json names = nlohmann::json::array();
  for (const auto& c : scenario.craft) names.push_back(c.name);
  const auto& a = r.absolute_tolerances;
  const auto& o = r.options;
  return {
      {"kind", "formation_open_loop"},
      {"scenario", scenario.source},
      {"scenario_sha256", sha256_hex(scenario.text)},
      {"formation", scenario.name},
      {"spacecraft_count", scenario.craft.size()},
      {"spacecraft", names},
      {"horizon_s", o.horizon_s},
      {"output_interval_s", o.output_interval_s},
      {"output_count", r.times_s.size()},
      {"final_time_s", r.final_time_s},
      {"integrator",
       {{"method", o.integrator.method == sim::Method::kBdf ? "bdf" : "adams"},
        {"jacobian", o.integrator.method == sim::Method::kBdf ? "exact (AutoDiff)" : "none (fixed-point iteration)"},
        {"relative_tolerance", o.integrator.relative_tolerance},
        {"absolute_tolerance",
         {{"position_m", a.position_m},
          {"velocity_m_s", a.velocity_m_s},
          {"quaternion", a.quaternion},
          {"body_rate_rad_s", a.body_rate_rad_s},
          {"wheel_rate_rad_s", a.wheel_rate_rad_s}}},
        {"max_steps_per_output", o.integrator.max_steps},
        {"close_approach_m", o.close_approach_m}}},
      {"close_approach", r.close_approach
                             ? nlohmann::json{{"time_s", r.close_approach->time_s},
                                              {"craft",
                                               {names[static_cast<std::size_t>(r.close_approach->craft_a)],
                                                names[static_cast<std::size_t>(r.close_approach->craft_b)]}},
                                              {"distance_m", o.close_approach_m}}
                             : nlohmann::json(nullptr)},
      {"solver_failed", r.solver_failed},
      {"solver_flag", r.solver_flag},
      {"solver_message", r.solver_message},
      {"statistics", integrator_statistics_to_json(r.statistics)},
      {"wall_time_s", r.wall_time_s},
      {"conservation",
       {{"linear_momentum_Ns", drift_json(r.linear_momentum_drift, r.expected.linear_momentum)},
        {"angular_momentum_kg_m2_s", drift_json(r.angular_momentum_drift, r.expected.angular_momentum)},
        {"energy_J", drift_json(r.energy_drift, r.expected.energy)},
        {"max_quaternion_norm_error", r.max_quaternion_norm_error}}},
  };
}

}  // namespace emff::io
