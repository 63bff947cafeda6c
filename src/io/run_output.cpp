#include "emff/io/run_output.hpp"

#include <fmt/format.h>

#include <span>

#include "emff/io/csv_text.hpp"
#include "emff/io/digest.hpp"
#include "emff/io/json.hpp"
#include "emff/sim/pair_plant.hpp"

namespace emff::io {

using nlohmann::json;

namespace {

json peak_json(const sim::Peak& p) { return {{"value", p.value}, {"time_s", p.time_s}}; }

json method_name(const sim::IntegratorOptions& o) { return o.method == sim::Method::kBdf ? "bdf" : "adams"; }
json jacobian_name(const sim::IntegratorOptions& o) {
  return o.jacobian == sim::JacobianSource::kDifferenceQuotient ? "difference-quotient" : "exact";
}

/// Values by name, in the names' order.
json named(const std::vector<std::string>& names, const Eigen::VectorXd& values) {
  json out = json::object();
  for (std::size_t i = 0; i < names.size(); ++i) out[names[i]] = values(static_cast<Eigen::Index>(i));
  return out;
}

json named_peaks(const std::vector<std::string>& names, const std::vector<sim::Peak>& peaks) {
  json out = json::object();
  for (std::size_t i = 0; i < names.size(); ++i) out[names[i]] = peak_json(peaks[i]);
  return out;
}

std::vector<std::string> wheel_names(const sim::ClosedLoopPlant& plant) {
  std::vector<std::string> names;
  for (const auto& w : plant.wheel_channels()) names.push_back(w.name);
  return names;
}

json deviation_limits_json(const sim::DeviationLimits& l) {
  json criteria = json::array();
  if (l.fail_on_separation) criteria.push_back("separation_fraction");
  if (l.fail_on_angle) criteria.push_back("angle_rad");
  if (l.fail_on_rate) criteria.push_back("rate_per_s");
  return {{"separation_fraction", l.separation_fraction},
          {"angle_rad", l.angle_rad},
          {"rate_per_s", l.rate_per_s},
          {"fail_when_exceeded", criteria}};
}

}  // namespace

std::string run_csv(const sim::ClosedLoopPlant& plant, const sim::RunResult& r) {
  const auto& deviations = plant.deviation_names();
  const auto& inputs = plant.input_channels();
  const auto& wheels = plant.wheel_channels();
  std::string header = "time_s";
  for (const auto& d : deviations) header += ",d_" + d;
  for (const auto& u : inputs) header += ",u_" + u.name;
  for (const auto& w : wheels) header += ",h_" + w.name;
  const bool linear = r.linear_deviation.cols() == static_cast<Eigen::Index>(r.times_s.size());
  if (linear) {
    for (const auto& d : deviations) header += ",lin_d_" + d;
    for (const auto& u : inputs) header += ",lin_u_" + u.name;
  }
  const std::size_t columns = 1 + (linear ? 2 : 1) * (deviations.size() + inputs.size()) + wheels.size();
  CsvText csv(header, r.times_s.size(), columns);
  auto column = [](const Eigen::MatrixXd& m, Eigen::Index c) {
    return std::span<const double>(m.col(c).data(), static_cast<std::size_t>(m.rows()));
  };
  for (std::size_t j = 0; j < r.times_s.size(); ++j) {
    const auto c = static_cast<Eigen::Index>(j);
    csv.number(r.times_s[j]);
    csv.numbers(column(r.deviation, c));
    csv.numbers(column(r.inputs, c));
    csv.numbers(column(r.wheel_momenta_Nms, c));
    if (linear) {
      csv.numbers(column(r.linear_deviation, c));
      csv.numbers(column(r.linear_inputs, c));
    }
    csv.end_row();
  }
  return csv.take();
}

json start_to_json(const sim::ClosedLoopPlant& plant, const Eigen::VectorXd& start) {
  return named(plant.start_names(), start.size() ? start : Eigen::VectorXd::Zero(plant.start_size()));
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
  return {{"wheel_momentum_Nms", vector_to_json(e.wheel_momenta_Nms)},
          {"rw3_momentum_Nms", vector_to_json(e.wheel_momenta_Nms)},  // its older name, for one release
          {"stable", e.stable},
          {"max_real_part", e.max_real_part},
          {"spectral_abscissa", e.max_real_part},  // a formation summary's older name, for one release
          {"eigenvalues", eigenvalues},
          {"unstable_modes", unstable}};
}

json limit_use_to_json(const std::vector<sim::LimitUse>& uses) {
  json out = json::array();
  for (const sim::LimitUse& u : uses) {
    out.push_back({{"actuator", u.actuator},
                   {"unit", u.unit},
                   {"limit", u.limit},
                   {"peak_demand", peak_json(u.peak_demand)},
                   {"peak_demand_over_limit", u.peak_demand.value / u.limit},
                   {"time_beyond_s", u.time_beyond_s},
                   {"first_beyond_s", optional_number_json(u.first_beyond_s)}});
  }
  return out;
}

json plant_to_json(const sim::ClosedLoopPlant& plant) {
  const sim::PlantDescription& d = plant.description();
  json out = {{"kind", d.kind},
              {"force_model", d.force_model == model::ForceModel::kNearField ? "near_field" : "far_field"},
              {"controller_design_model", "far_field"}};
  if (d.coils) {
    out["coil_radius_m"] = d.coils->radius_m;
    out["quadrature_nodes"] = d.coils->quadrature_nodes;
    out["quadrature"] = d.coils->rule == model::CoilQuadratureRule::kTrapezoid ? "trapezoid" : "gauss-legendre";
  }
  const sim::ActuatorLimits& l = d.limits;
  out["differs_from_design"] = plant.plant_differs_from_design();
  if (l.any_coil_errors() || l.any_coil_offsets()) {
    json built = json::array();
    for (std::size_t i = 0; i < l.craft.size(); ++i) {
      built.push_back({{"craft", plant.craft_names()[i]},
                       {"coil_gain", l.craft[i].coil_gain},
                       {"coil_misalignment_rad", l.craft[i].coil_misalignment_rad},
                       {"coil_offset_m", l.craft[i].coil_offset_m}});
    }
    out["coils_as_built"] = built;
  }
  out["limits"] = {{"dipole_Am2", optional_number_json(l.dipole_Am2)},
                   {"dipole_limit_origin", optional_text_json(l.dipole_limit_origin)},
                   {"torque_Nm", optional_number_json(l.torque_Nm)},
                   {"wheel_speed_rad_s", optional_number_json(l.wheel_speed_rad_s)}};
  json channels = json::object();
  for (const auto& c : plant.input_channels()) {
    if (c.limit) channels[c.name] = *c.limit;
  }
  for (const auto& w : plant.wheel_channels()) {
    if (w.speed_limit_rad_s) channels[w.label + " speed"] = *w.speed_limit_rad_s;
  }
  out["limits_per_actuator"] = channels;
  return out;
}

json run_summary_json(const Scenario& scenario, const std::string& cost_level, const sim::ClosedLoopPlant& plant,
                      const sim::RunResult& r) {
  const auto& inputs = plant.input_channels();
  json peaks_dipole = json::object(), peaks_torque = json::object(), input_peaks = json::object();
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const sim::Peak& p = r.peaks.inputs[i];
    (inputs[i].kind == sim::ActuatorKind::kDipole ? peaks_dipole : peaks_torque)[inputs[i].name] = p.value;
    input_peaks[inputs[i].name] = peak_json(p);
  }
  const json wheel_peaks = named_peaks(wheel_names(plant), r.peaks.wheel_momenta);
  const bool any = !r.times_s.empty();
  const json wheel_momenta = {
      {"initial", any ? vector_to_json(r.wheel_momenta_Nms.col(0)) : json(nullptr)},
      {"final", vector_to_json(r.final_wheel_momenta_Nms)},
      {"predicted", r.predicted ? vector_to_json(r.predicted->wheel_momenta_Nms) : json(nullptr)},
      {"predicted_total", r.predicted ? optional_number_json(r.predicted->total_Nms) : json(nullptr)},
      {"predicted_by_linear_loop",
       r.predicted ? vector_to_json(r.predicted->linear_wheel_momenta_Nms) : json(nullptr)}};
  const sim::AngularMomentumBudget& H = r.angular_momentum;
  const sim::IntegratorOptions& integrator = r.options.integrator;
  const sim::Outcome& o = r.outcome;
  // The pair's radial offset Δr(0) (its start coordinate r), as the paper gives its runs; null for a formation.
  const auto* pair = dynamic_cast<const sim::PairPlant*>(&plant);
  std::optional<double> radial_offset_m;
  if (pair) radial_offset_m = r.options.start.size() ? r.options.start(model::kR) : 0.0;
  json linear_momentum = nullptr, momentum_alias = nullptr;
  const double relative_residual = H.scale_Nms > 0 ? H.residual_Nms / H.scale_Nms : 0.0;
  if (r.linear_momentum)
    linear_momentum = {{"change", r.linear_momentum->change_Ns}, {"scale", r.linear_momentum->scale_Ns}};
  // A formation summary's older names, for one release.
  momentum_alias = {
      {"initial_Nms", vector_to_json(H.initial_Nms)},
      {"final_Nms", vector_to_json(H.final_Nms)},
      {"external_impulse_Nms", vector_to_json(H.external_impulse_Nms)},
      {"residual_Nms", H.residual_Nms},
      {"scale_Nms", H.scale_Nms},
      {"linear_momentum_change_Ns", r.linear_momentum ? json(r.linear_momentum->change_Ns) : json(nullptr)},
      {"linear_momentum_scale_Ns", r.linear_momentum ? json(r.linear_momentum->scale_Ns) : json(nullptr)}};
  // Every field of a run's record (run_record), then what only a whole run's summary has.
  json summary = run_record(sim::summarize(r));
  summary.update(scenario_identity_json(scenario, plant));
  summary.update(
      json{{"kind", "closed_loop_run"},
           {"cost_level", cost_level},
           {"solver_failed", o.solver_failed()},
           {"solver_flag", optional_text_json(o.solver_flag)},
           {"horizon_s", r.options.horizon_s},
           {"radial_offset_m", radial_offset_m ? json(*radial_offset_m) : json(nullptr)},
           {"radial_offset_percent",
            radial_offset_m ? json(100.0 * *radial_offset_m / pair->trim().radius_m) : json(nullptr)},
           {"initial_deviation", start_to_json(plant, r.options.start)},
           {"perturbation",
            {{"size", r.options.perturbation.size},
             {"seed", r.options.perturbation.seed},
             {"values", start_to_json(plant, r.perturbation)}}},
           {"convergence_fraction", r.options.convergence_fraction},
           {"settling_fraction", r.options.settling_fraction},
           {"final_deviation", named(plant.deviation_names(), r.final_deviation)},
           {"plant", plant_to_json(plant)},
           {"saturation",
            {{"nonlinear", limit_use_to_json(r.limit_use)},
             {"nonlinear_taken_over",
              "the dense output of every internal step; coils and motors are clamped at their limits, wheel speeds are "
              "only checked (the plant does not cut the motor)"},
             {"linear_is_saturated", false},
             {"linear", limit_use_to_json(r.linear_limit_use)},
             {"linear_taken_over",
              "the output samples; the linear loop is u0 - K dz unclamped, so these are the times its demand exceeds a "
              "limit"}}},
           {"peak_dipole_per_coil_Am2", peaks_dipole},
           {"peak_torque_per_wheel_Nm", peaks_torque},
           {"peaks",
            {{"inputs", input_peaks},
             {"deviations", named_peaks(plant.deviation_names(), r.peaks.deviations)},
             {"wheel_momentum_Nms", wheel_peaks},
             {"rw3_momentum_Nms", wheel_peaks},  // its older name, for one release
             {"dense_samples", r.peaks.samples},
             {"taken_over", "the dense output of every internal step"}}},
           {"wheel_momentum_Nms", wheel_momenta},
           {"rw3_momentum_Nms", wheel_momenta},  // its older name, for one release
           {"angular_momentum_Nms",
            {{"initial", vector_to_json(H.initial_Nms)},
             {"final", vector_to_json(H.final_Nms)},
             {"external_impulse", vector_to_json(H.external_impulse_Nms)},
             {"residual", H.residual_Nms},
             {"relative_residual", relative_residual},
             {"scale", H.scale_Nms}}},
           {"linear_momentum_Ns", linear_momentum},
           {"momentum", momentum_alias},
           {"max_nonlinear_minus_linear", r.max_nonlinear_minus_linear},
           // The two runs are compared where both exist: up to where the nonlinear run ended (a divergence root or a
           // solver stop before the horizon ends it early).
           {"nonlinear_minus_linear_until_s", r.times_s.empty() ? json(nullptr) : json(r.times_s.back())},
           {"predicted_equilibrium", r.predicted ? equilibrium_to_json(r.predicted->equilibrium) : json(nullptr)},
           {"final_equilibrium", r.final_equilibrium ? equilibrium_to_json(*r.final_equilibrium) : json(nullptr)},
           {"wall_time_s", r.wall_time_s},
           {"relative_tolerance", integrator.relative_tolerance},
           {"max_steps_per_output", integrator.max_steps},
           {"method", method_name(integrator)},
           {"jacobian", jacobian_name(integrator)},
           {"integrator",  // a formation summary's older grouping, for one release
            {{"method", method_name(integrator)},
             {"jacobian", jacobian_name(integrator)},
             {"relative_tolerance", integrator.relative_tolerance}}},
           {"statistics", integrator_statistics_to_json(r.statistics)}});
  return summary;
}

json scenario_identity_json(const Scenario& scenario, const sim::ClosedLoopPlant& plant) {
  const ScenarioCommon& common = scenario.common();
  return {{"scenario", common.source},
          {"scenario_sha256", sha256_hex(common.text)},
          {"scenario_kind", scenario.kind()},
          {"formation", scenario.is_formation() ? json(scenario.name()) : json(nullptr)},
          {"spacecraft", plant.craft_names()},
          {"spacecraft_count", plant.craft_names().size()},
          {"wheels", wheel_names(plant)}};
}

json cause_json(const std::optional<sim::FailureCause>& cause) {
  if (!cause) return nullptr;
  const sim::FailureCause& c = *cause;
  json out = {{"kind", sim::to_string(c.kind)}, {"detail", c.detail}, {"bound", optional_text_json(c.bound)}};
  if (c.kind == sim::CauseKind::kCriterion) out["criterion"] = c.criterion;
  if (!c.modes.empty()) out["modes"] = c.modes;
  if (c.kind == sim::CauseKind::kSaturation) {
    out["actuator"] = c.actuator;
    out["saturated_s"] = c.saturated_s;
    out["then"] = c.then ? json(sim::to_string(*c.then)) : json(nullptr);
  }
  return out;
}

json limits_exceeded_json(const std::vector<sim::LimitExceeded>& limits) {
  json out = json::array();
  for (const sim::LimitExceeded& e : limits) {
    out.push_back({{"bound", e.bound},
                   {"kind", sim::to_string(e.kind)},
                   {"limit", e.limit},
                   {"unit", e.unit},
                   {"peak", finite_or_null(e.peak.value)},
                   {"at_s", e.peak.time_s},
                   {"first_s", e.first_s},
                   {"duration_s", e.duration_s},
                   {"beyond_at_end", e.beyond_at_end}});
  }
  return out;
}

json run_record(const sim::RunSummary& r) {
  const char* verdict_class = sim::to_string(r.verdict_class());
  return {
      {"cause", cause_json(r.cause)},
      {"limits_exceeded", limits_exceeded_json(r.limits_exceeded)},
      {"converged", r.verdict == sim::Verdict::kConverged},
      {"outcome", sim::to_string(r.verdict)},
      {"verdict_class", verdict_class},
      {"class", verdict_class},  // its older name, for one release
      {"diverged_at_s", optional_number_json(r.diverged_at_s)},
      {"first_failing_bound", optional_text_json(r.first_failing_bound)},
      {"first_failing_dof", optional_text_json(r.first_failing_bound)},  // its older name, for one release
      {"unstable_mode_dofs", optional_text_json(r.unstable_mode_dofs)},
      {"settling_time_s", optional_number_json(r.settling_time_s)},
      {"initial_scaled_deviation", finite_or_null(r.initial_scaled_deviation)},
      {"final_scaled_deviation", finite_or_null(r.final_scaled_deviation)},
      {"final_spectral_abscissa", optional_number_json(r.final_spectral_abscissa)},
      {"final_time_s", r.final_time_s},
      {"final_wheel_momentum_Nms", vector_to_json(r.final_wheel_momenta_Nms)},
      {"final_rw3_momentum_Nms", vector_to_json(r.final_wheel_momenta_Nms)},  // its older name, for one release
      {"peak_dipole_Am2", r.peak_dipole_Am2},
      {"peak_torque_Nm", r.peak_torque_Nm},
      {"steps", r.steps},
      {"solver_message", optional_text_json(r.solver_message)},
  };
}

json unrun_record(const std::string& outcome, const std::string& reason) {
  json record = run_record(sim::RunSummary{});
  for (auto& [key, value] : record.items()) value = nullptr;
  record["converged"] = false;
  record["outcome"] = outcome;
  record["verdict_class"] = record["class"] = "unresolved";
  record["solver_message"] = reason;
  record["limits_exceeded"] = json::array();
  return record;
}

json run_options_identity(const sim::ClosedLoopPlant& plant, const sim::RunOptions& s) {
  const sim::IntegratorOptions& i = s.integrator;
  const sim::ActuatorLimits& limits = plant.description().limits;
  return {
      {"initial", start_to_json(plant, s.start)},
      {"perturbation", {{"size", s.perturbation.size}, {"seed", s.perturbation.seed}}},
      {"horizon_s", s.horizon_s},
      {"output_interval_s", s.output_interval_s},
      {"initial_output_interval_s", s.initial_output_interval_s},
      {"initial_output_until_s", s.initial_output_until_s},
      {"relative_tolerance", i.relative_tolerance},
      {"method", method_name(i)},
      {"jacobian", jacobian_name(i)},
      {"max_steps_per_output", i.max_steps},
      {"max_wall_time_s", i.max_wall_time_s},
      {"dipole_limit_Am2", optional_number_json(limits.dipole_Am2)},
      {"torque_limit_Nm", optional_number_json(limits.torque_Nm)},
      {"limits_per_actuator", plant_to_json(plant)["limits_per_actuator"]},
      {"force_model", plant_to_json(plant)["force_model"]},
      {"divergence",
       {{"separation_fraction", s.bounds.separation_fraction},
        {"escape_fraction", s.bounds.escape_fraction},
        {"angle_rad", s.bounds.angle_rad},
        {"rate_per_s", s.bounds.rate_per_s}}},
      {"limits", deviation_limits_json(s.limits)},
      {"convergence_fraction", s.convergence_fraction},
      {"settling_fraction", s.settling_fraction},
  };
}

}  // namespace emff::io
