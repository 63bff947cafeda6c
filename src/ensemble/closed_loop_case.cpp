#include "emff/ensemble/closed_loop_case.hpp"

namespace emff::ensemble {
namespace {

nlohmann::json optional_number(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }
nlohmann::json optional_text(const std::string& s) { return s.empty() ? nlohmann::json() : nlohmann::json(s); }

}  // namespace

ClosedLoopCase prepare_case(io::Scenario scenario, const std::string& level) {
  const std::string chosen = level.empty() ? scenario.default_cost_level : level;
  model::TwoCraftModel model(scenario.parameters);
  linear::Linearization lin = linear::linearize_about_steady_spin(model, 0.0);
  control::SteadySpinLqr design = control::design_steady_spin_lqr(lin, scenario.lqr, chosen);
  sim::ClosedLoop loop(model, design.lqr.K, scenario.simulation.limits, scenario.simulation.near_field_coils);
  return {std::move(scenario), chosen, model, std::move(lin), std::move(design), std::move(loop)};
}

nlohmann::json run_record(const sim::SimulationResult& r) {
  const sim::Outcome& o = r.outcome;
  std::string unstable;
  if (r.final_equilibrium && !r.final_equilibrium->stable) unstable = sim::unstable_dofs(*r.final_equilibrium);
  return {
      {"converged", o.converged()},
      {"outcome", sim::to_string(o.verdict)},
      {"class", sim::to_string(sim::classify(o.verdict))},
      {"diverged_at_s", optional_number(o.diverged_at_s)},
      {"first_failing_dof", optional_text(o.first_failing_dof)},
      {"unstable_mode_dofs", optional_text(unstable)},
      {"settling_time_s", optional_number(o.settling_time_s)},
      {"initial_scaled_deviation", o.initial_scaled_deviation},
      {"final_scaled_deviation", o.final_scaled_deviation},
      {"final_time_s", r.final_time_s},
      {"final_rw3_momentum_Nms", {r.final_wheel_momenta_Nms(0), r.final_wheel_momenta_Nms(1)}},
      {"peak_dipole_Am2", r.peaks.max_dipole_Am2()},
      {"peak_torque_Nm", r.peaks.max_torque_Nm()},
      {"steps", r.statistics.steps},
      {"solver_message", optional_text(o.solver_message)},
  };
}

sim::SimulationResult run_case(const ClosedLoopCase& c, sim::SimulationOptions options) {
  options.linear = false;
  return sim::simulate_closed_loop(c.loop, c.linearization, options);
}

nlohmann::json run_record(const ClosedLoopCase& c, sim::SimulationOptions options) {
  return run_record(run_case(c, options));
}

}  // namespace emff::ensemble
