#include "emff/io/simulation_output.hpp"

#include <fmt/format.h>

#include "emff/io/json.hpp"
#include "emff/linear/linearize.hpp"

namespace emff::io {

std::string simulation_csv(const sim::SimulationResult& r) {
  std::string out = "time_s";
  for (int i = 0; i < linear::kPaperStates; ++i) out += ",d_" + linear::paper_state_name(i);
  for (int i = 0; i < model::kNumInputs; ++i) out += fmt::format(",u_{}", model::input_name(i));
  const bool linear = r.linear_deviation.cols() == static_cast<Eigen::Index>(r.times_s.size());
  if (linear) {
    for (int i = 0; i < linear::kPaperStates; ++i) out += ",lin_d_" + linear::paper_state_name(i);
    for (int i = 0; i < model::kNumInputs; ++i) out += fmt::format(",lin_u_{}", model::input_name(i));
  }
  out += "\n";
  for (std::size_t j = 0; j < r.times_s.size(); ++j) {
    const auto c = static_cast<Eigen::Index>(j);
    out += fmt::format("{:.17g}", r.times_s[j]);
    for (int i = 0; i < linear::kPaperStates; ++i) out += fmt::format(",{:.17g}", r.nonlinear_deviation(i, c));
    for (int i = 0; i < model::kNumInputs; ++i) out += fmt::format(",{:.17g}", r.nonlinear_input(i, c));
    if (linear) {
      for (int i = 0; i < linear::kPaperStates; ++i) out += fmt::format(",{:.17g}", r.linear_deviation(i, c));
      for (int i = 0; i < model::kNumInputs; ++i) out += fmt::format(",{:.17g}", r.linear_input(i, c));
    }
    out += "\n";
  }
  return out;
}

nlohmann::json simulation_summary_json(const sim::SimulationResult& r, const std::string& cost_level) {
  nlohmann::json peaks_dipole = nlohmann::json::object(), peaks_torque = nlohmann::json::object();
  for (int i = 0; i < 6; ++i) peaks_dipole[model::input_name(i)] = r.peak_input(i);
  for (int i = 6; i < 12; ++i) peaks_torque[model::input_name(i)] = r.peak_input(i);
  nlohmann::json final_deviation = nlohmann::json::object();
  if (!r.times_s.empty()) {
    for (int i = 0; i < linear::kPaperStates; ++i) {
      final_deviation[linear::paper_state_name(i)] = r.nonlinear_deviation(i, r.nonlinear_deviation.cols() - 1);
    }
  }
  nlohmann::json j = {
      {"cost_level", cost_level},
      {"radial_offset_percent", 100.0 * r.options.radial_offset_fraction},
      {"horizon_s", r.options.horizon_s},
      {"converged", r.outcome.converged},
      {"diverged_at_s", r.outcome.diverged_at_s ? nlohmann::json(*r.outcome.diverged_at_s) : nlohmann::json(nullptr)},
      {"first_failing_dof", r.outcome.first_failing_dof.empty() ? nlohmann::json(nullptr)
                                                                : nlohmann::json(r.outcome.first_failing_dof)},
      {"solver_failed", r.outcome.solver_failed},
      {"solver_message", r.outcome.solver_message},
      {"final_scaled_deviation", r.outcome.final_scaled_deviation},
      {"initial_scaled_deviation", r.outcome.initial_scaled_deviation},
      {"peak_dipole_Am2", r.peak_input.head(6).maxCoeff()},
      {"peak_torque_Nm", r.peak_input.tail(6).maxCoeff()},
      {"peak_dipole_per_coil_Am2", peaks_dipole},
      {"peak_torque_per_wheel_Nm", peaks_torque},
      {"final_deviation", final_deviation},
      {"wall_time_s", r.wall_time_s},
      {"relative_tolerance", r.options.relative_tolerance},
      {"method", r.options.method == sim::Method::kBdf ? "bdf" : "adams"},
      {"jacobian", r.options.jacobian == sim::JacobianSource::kExact ? "exact" : "difference-quotient"},
      {"stats", integrator_statistics_to_json(r.stats)}};
  return j;
}

nlohmann::json boundary_json(const sim::BoundaryResult& b, const std::string& cost_level) {
  nlohmann::json trials = nlohmann::json::array();
  for (const auto& t : b.trials) {
    trials.push_back({{"offset_percent", t.offset_percent},
                      {"converged", t.converged},
                      {"first_failing_dof", t.first_failing_dof.empty() ? nlohmann::json(nullptr) : nlohmann::json(t.first_failing_dof)},
                      {"diverged_at_s", t.diverged_at_s ? nlohmann::json(*t.diverged_at_s) : nlohmann::json(nullptr)}});
  }
  return {{"cost_level", cost_level},
          {"critical_offset_percent", b.critical_offset_percent},
          {"converged_offset_percent", b.converged_offset_percent},
          {"diverged_offset_percent", b.bracketed ? nlohmann::json(b.diverged_offset_percent) : nlohmann::json(nullptr)},
          {"precision_percent", b.precision_percent},
          {"bracketed", b.bracketed},
          {"first_failing_dof", b.first_failing_dof.empty() ? nlohmann::json(nullptr) : nlohmann::json(b.first_failing_dof)},
          {"diverged_at_s", b.diverged_at_s ? nlohmann::json(*b.diverged_at_s) : nlohmann::json(nullptr)},
          {"trials", trials},
          {"wall_time_s", b.wall_time_s}};
}

}  // namespace emff::io
