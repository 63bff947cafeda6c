#include "emff/io/simulation_output.hpp"

#include <fmt/format.h>

#include <span>

#include "emff/io/csv_text.hpp"
#include "emff/io/json.hpp"
#include "emff/linear/linearize.hpp"

namespace emff::io {

using nlohmann::json;

namespace {

json optional_number(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }
json optional_text(const std::string& s) { return s.empty() ? json(nullptr) : json(s); }
json vector_json(const Eigen::VectorXd& v) { return json(std::vector<double>(v.data(), v.data() + v.size())); }

json peak_json(const sim::Peak& p) { return {{"value", p.value}, {"time_s", p.time_s}}; }

json method_name(const sim::IntegratorOptions& o) { return o.method == sim::Method::kBdf ? "bdf" : "adams"; }
json jacobian_name(const sim::IntegratorOptions& o) {
  return o.jacobian == sim::JacobianSource::kDifferenceQuotient ? "difference-quotient" : "exact";
}

}  // namespace

std::string simulation_csv(const sim::SimulationResult& r) {
  std::string out = "time_s";
  for (int i = 0; i < linear::kPaperStates; ++i) out += ",d_" + linear::paper_state_name(i);
  for (int i = 0; i < model::kNumInputs; ++i) out += fmt::format(",u_{}", model::input_name(i));
  out += ",h_A,h_B";
  const bool linear = r.linear_deviation.cols() == static_cast<Eigen::Index>(r.times_s.size());
  if (linear) {
    for (int i = 0; i < linear::kPaperStates; ++i) out += ",lin_d_" + linear::paper_state_name(i);
    for (int i = 0; i < model::kNumInputs; ++i) out += fmt::format(",lin_u_{}", model::input_name(i));
  }
  io::CsvText csv(out, r.times_s.size(), linear ? 70 : 34);
  auto column = [](const Eigen::MatrixXd& m, Eigen::Index c) {
    return std::span<const double>(m.col(c).data(), static_cast<std::size_t>(m.rows()));
  };
  for (std::size_t j = 0; j < r.times_s.size(); ++j) {
    const auto c = static_cast<Eigen::Index>(j);
    csv.number(r.times_s[j]);
    csv.numbers(column(r.nonlinear_deviation, c));
    csv.numbers(column(r.nonlinear_input, c));
    csv.numbers(column(r.wheel_momenta_Nms, c));
    if (linear) {
      csv.numbers(column(r.linear_deviation, c));
      csv.numbers(column(r.linear_input, c));
    }
    csv.end_row();
  }
  return csv.take();
}

json initial_deviation_to_json(const sim::InitialDeviation& deviation) {
  json j = json::object();
  const auto& names = sim::initial_deviation_names();
  for (int i = 0; i < sim::kInitialDeviations; ++i)
    j[std::string(names[static_cast<std::size_t>(i)])] = deviation.values(i);
  return j;
}

json equilibrium_to_json(const sim::EquilibriumStability& e) {
  json eigenvalues = json::array();
  for (Eigen::Index i = 0; i < e.closed_loop_eigenvalues.size(); ++i) {
    eigenvalues.push_back({e.closed_loop_eigenvalues(i).real(), e.closed_loop_eigenvalues(i).imag()});
  }
  json unstable = json::array();
  for (const auto& mode : e.unstable_modes) {
    json dofs = json::array();
    for (const auto& p : mode.dominant) dofs.push_back({{"dof", p.dof}, {"share", p.share}});
    unstable.push_back({{"eigenvalue", {mode.eigenvalue.real(), mode.eigenvalue.imag()}},
                        {"class", linear::to_string(mode.classification)},
                        {"dofs", dofs}});
  }
  return {{"rw3_momentum_Nms", vector_json(e.wheel_momenta_Nms)},
          {"stable", e.stable},
          {"max_real_part", e.max_real_part},
          {"eigenvalues", eigenvalues},
          {"unstable_modes", unstable}};
}

json limit_use_json(const std::vector<sim::LimitUse>& uses) {
  json out = json::array();
  for (const sim::LimitUse& u : uses) {
    out.push_back({{"actuator", u.actuator},
                   {"unit", u.unit},
                   {"limit", u.limit},
                   {"peak_demand", peak_json(u.peak_demand)},
                   {"peak_demand_over_limit", u.peak_demand.value / u.limit},
                   {"time_beyond_s", u.time_beyond_s},
                   {"first_beyond_s", optional_number(u.first_beyond_s)}});
  }
  return out;
}

/// The plant's force model and the actuators' limits, as the run used them (issue 16).
json plant_json(const sim::SimulationOptions& o) {
  json plant = {{"force_model", o.near_field_coils ? "near_field" : "far_field"},
                {"controller_design_model", "far_field"}};
  if (o.near_field_coils) {
    plant["coil_radius_m"] = o.near_field_coils->radius_m;
    plant["quadrature_nodes"] = o.near_field_coils->quadrature_nodes;
    plant["quadrature"] =
        o.near_field_coils->rule == model::CoilQuadratureRule::kTrapezoid ? "trapezoid" : "gauss-legendre";
  }
  const sim::ActuatorLimits& l = o.limits;
  plant["limits"] = {{"dipole_Am2", optional_number(l.dipole_Am2)},
                     {"dipole_limit_origin", optional_text(l.dipole_limit_origin)},
                     {"torque_Nm", optional_number(l.torque_Nm)},
                     {"wheel_speed_rad_s", optional_number(l.wheel_speed_rad_s)}};
  return plant;
}

json simulation_summary_json(const sim::SimulationResult& r, const std::string& cost_level) {
  json peaks_dipole = json::object(), peaks_torque = json::object(), inputs = json::object(),
       deviations = json::object();
  for (int i = 0; i < model::kNumInputs; ++i) {
    const sim::Peak& p = r.peaks.input[static_cast<std::size_t>(i)];
    (i < 6 ? peaks_dipole : peaks_torque)[model::input_name(i)] = p.value;
    inputs[model::input_name(i)] = peak_json(p);
  }
  for (int i = 0; i < linear::kPaperStates; ++i) {
    deviations[linear::paper_state_name(i)] = peak_json(r.peaks.deviation[static_cast<std::size_t>(i)]);
  }
  json final_deviation = json::object();
  for (int i = 0; i < linear::kPaperStates; ++i) final_deviation[linear::paper_state_name(i)] = r.final_deviation(i);
  const bool any = !r.times_s.empty();
  const sim::AngularMomentumBudget& H = r.angular_momentum;
  const sim::IntegratorOptions& integrator = r.options.integrator;
  return {{"cost_level", cost_level},
          {"outcome", sim::to_string(r.outcome.verdict)},
          {"verdict_class", sim::to_string(sim::classify(r.outcome.verdict))},
          {"converged", r.outcome.converged()},
          {"diverged_at_s", optional_number(r.outcome.diverged_at_s)},
          {"first_failing_dof", optional_text(r.outcome.first_failing_dof)},
          {"solver_failed", r.outcome.solver_failed()},
          {"solver_flag", optional_text(r.outcome.solver_flag)},
          {"solver_message", r.outcome.solver_message},
          {"horizon_s", r.options.horizon_s},
          {"radial_offset_m", r.options.initial.values(model::kR)},
          {"initial_deviation", initial_deviation_to_json(r.options.initial)},
          {"perturbation",
           {{"size", r.options.perturbation.size},
            {"seed", r.options.perturbation.seed},
            {"values", initial_deviation_to_json(r.perturbation)}}},
          {"initial_scaled_deviation", r.outcome.initial_scaled_deviation},
          {"final_scaled_deviation", r.outcome.final_scaled_deviation},
          {"settling_time_s", optional_number(r.outcome.settling_time_s)},
          {"settling_fraction", r.options.settling_fraction},
          {"final_time_s", r.final_time_s},
          {"final_deviation", final_deviation},
          {"plant", plant_json(r.options)},
          {"saturation",
           {{"nonlinear", limit_use_json(r.limit_use)},
            {"nonlinear_taken_over",
             "the dense output of every internal step; coils and motors are clamped at their "
             "limits, RW-3 speeds are only checked (the plant does not cut the motor)"},
            {"linear_is_saturated", false},
            {"linear", limit_use_json(r.linear_limit_use)},
            {"linear_taken_over",
             "the output samples; the linear loop is u0 - K dx unclamped, so these are the times "
             "its demand exceeds a limit"}}},
          {"peak_dipole_Am2", r.peaks.max_dipole_Am2()},
          {"peak_torque_Nm", r.peaks.max_torque_Nm()},
          {"peak_dipole_per_coil_Am2", peaks_dipole},
          {"peak_torque_per_wheel_Nm", peaks_torque},
          {"peaks",
           {{"inputs", inputs},
            {"deviations", deviations},
            {"rw3_momentum_Nms",
             {{"A", peak_json(r.peaks.wheel_momentum[0])}, {"B", peak_json(r.peaks.wheel_momentum[1])}}},
            {"dense_samples", r.peaks.samples},
            {"taken_over", "the dense output of every internal step"}}},
          {"rw3_momentum_Nms",
           {{"initial", any ? vector_json(r.wheel_momenta_Nms.col(0)) : json(nullptr)},
            {"final", vector_json(r.final_wheel_momenta_Nms)},
            {"predicted", vector_json(r.predicted_wheel_momenta.each_Nms)},
            {"predicted_total", r.predicted_wheel_momenta.total_Nms},
            {"predicted_by_linear_loop", vector_json(r.predicted_wheel_momenta.linear_Nms)}}},
          {"angular_momentum_Nms",
           {{"initial", vector_json(H.initial_Nms)},
            {"final", vector_json(H.final_Nms)},
            {"external_impulse", vector_json(H.external_impulse_Nms)},
            {"residual", H.residual_Nms},
            {"relative_residual", H.scale_Nms > 0 ? H.residual_Nms / H.scale_Nms : 0.0},
            {"scale", H.scale_Nms}}},
          {"predicted_equilibrium", equilibrium_to_json(r.predicted_equilibrium)},
          {"final_equilibrium", r.final_equilibrium ? equilibrium_to_json(*r.final_equilibrium) : json(nullptr)},
          {"wall_time_s", r.wall_time_s},
          {"relative_tolerance", integrator.relative_tolerance},
          {"max_steps_per_output", integrator.max_steps},
          {"method", method_name(integrator)},
          {"jacobian", jacobian_name(integrator)},
          {"statistics", integrator_statistics_to_json(r.statistics)}};
}

json boundary_transitions_json(const std::vector<sim::BoundaryTransition>& transitions) {
  json out = json::array();
  for (const auto& t : transitions) {
    out.push_back({{"below_percent", t.below_percent},
                   {"above_percent", t.above_percent},
                   {"at_percent", t.at_percent()},
                   {"below", sim::to_string(t.below)},
                   {"above", sim::to_string(t.above)}});
  }
  return out;
}

json boundary_json(const sim::BoundaryScan& b, const std::string& cost_level, const sim::Perturbation& perturbation) {
  json trials = json::array();
  for (const auto& t : b.trials) {
    trials.push_back({{"offset_percent", t.offset_percent},
                      {"outcome", sim::to_string(t.verdict)},
                      {"verdict_class", sim::to_string(t.verdict_class())},
                      {"converged", t.verdict == sim::Verdict::kConverged},
                      {"first_failing_dof", optional_text(t.first_failing_dof)},
                      {"diverged_at_s", optional_number(t.diverged_at_s)},
                      {"unstable_mode_dofs", optional_text(t.unstable_mode_dofs)},
                      {"final_rw3_momentum_Nms", vector_json(t.final_wheel_momenta_Nms)},
                      {"solver_message", optional_text(t.solver_message)},
                      {"steps", t.steps}});
  }
  const json transitions = boundary_transitions_json(b.transitions);
  json intervals = json::array();
  for (const auto& i : b.prediction.stable) intervals.push_back({i.from_percent, i.to_percent});
  const sim::BoundaryTrial* failure = b.critical_failure ? &*b.critical_failure : nullptr;
  return {
      {"cost_level", cost_level},
      {"low_percent", b.low_percent},
      {"high_percent", b.high_percent},
      {"grid_step_percent", b.grid_step_percent},
      {"precision_percent", b.precision_percent},
      {"critical_offset_percent", optional_number(b.critical_offset_percent)},
      {"critical_bracket_percent", b.critical_bracket
                                       ? json({b.critical_bracket->below_percent, b.critical_bracket->above_percent})
                                       : json(nullptr)},
      {"critical_bracket_below", b.critical_bracket ? json(sim::to_string(b.critical_bracket->below)) : json(nullptr)},
      {"failure_outcome", failure ? json(sim::to_string(failure->verdict)) : json(nullptr)},
      {"first_failing_dof", failure ? optional_text(failure->first_failing_dof) : json(nullptr)},
      {"diverged_at_s", failure ? optional_number(failure->diverged_at_s) : json(nullptr)},
      {"unstable_mode_dofs", failure ? optional_text(failure->unstable_mode_dofs) : json(nullptr)},
      {"failure_rw3_momentum_Nms", failure ? vector_json(failure->final_wheel_momenta_Nms) : json(nullptr)},
      {"fails_at_low_end", b.fails_at_low_end},
      {"nothing_fails", b.nothing_fails},
      {"unresolved_trials", b.unresolved},
      {"transitions", transitions},
      {"prediction",
       {{"stable_intervals_percent", intervals},
        {"transitions_percent", b.prediction.transitions_percent},
        {"first_unstable_outward_percent", optional_number(b.prediction.first_unstable_outward_percent)},
        {"equilibrium_there",
         b.prediction.at_first_unstable ? equilibrium_to_json(*b.prediction.at_first_unstable) : json(nullptr)}}},
      {"perturbation", {{"size", perturbation.size}, {"seed", perturbation.seed}}},
      {"trials", trials},
      {"wall_time_s", b.wall_time_s}};
}

std::string boundary_csv(const sim::BoundaryScan& b) {
  std::string csv =
      "offset_percent,outcome,verdict_class,converged,diverged_at_s,first_failing_dof,unstable_mode_dofs,h_A,h_B,"
      "steps\n";
  for (const auto& t : b.trials) {
    csv += fmt::format("{:.17g},{},{},{},{},{},{},{:.17g},{:.17g},{}\n", t.offset_percent, sim::to_string(t.verdict),
                       sim::to_string(t.verdict_class()), t.verdict == sim::Verdict::kConverged ? "true" : "false",
                       t.diverged_at_s ? fmt::format("{:.17g}", *t.diverged_at_s) : "", t.first_failing_dof,
                       t.unstable_mode_dofs, t.final_wheel_momenta_Nms(0), t.final_wheel_momenta_Nms(1), t.steps);
  }
  return csv;
}

}  // namespace emff::io
