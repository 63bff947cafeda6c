#include "emff/io/boundary_output.hpp"

#include <fmt/format.h>

#include "emff/io/digest.hpp"
#include "emff/io/json.hpp"
#include "emff/io/run_output.hpp"

namespace emff::io {

using nlohmann::json;

json boundary_transitions_json(const sim::BoundaryScan& scan) {
  json out = json::array();
  for (const auto& t : scan.transitions) {
    const sim::BoundaryTrial* failing = sim::failing_trial(scan, t);
    out.push_back({{"below_percent", t.below_percent},
                   {"above_percent", t.above_percent},
                   {"at_percent", t.at_percent()},
                   {"below", sim::to_string(t.below)},
                   {"above", sim::to_string(t.above)},
                   {"cause", failing ? cause_json(failing->cause) : json(nullptr)}});
  }
  return out;
}

json boundary_trial_json(const sim::BoundaryTrial& t) {
  json trial = run_record(t);
  trial["offset_percent"] = t.offset_percent;
  return trial;
}

json boundary_json(const Scenario& scenario, const std::string& cost_level, const sim::ClosedLoopPlant& plant,
                   const sim::RunOptions& options, const sim::BoundaryScan& b) {
  json trials = json::array();
  for (const auto& t : b.trials) trials.push_back(boundary_trial_json(t));
  const sim::BoundaryTrial* failure = b.critical_failure ? &*b.critical_failure : nullptr;
  json prediction = nullptr;
  if (b.prediction) {
    json intervals = json::array();
    for (const auto& i : b.prediction->stable) intervals.push_back({i.from_percent, i.to_percent});
    prediction = {
        {"stable_intervals_percent", intervals},
        {"transitions_percent", b.prediction->transitions_percent},
        {"first_unstable_outward_percent", optional_number_json(b.prediction->first_unstable_outward_percent)},
        {"equilibrium_there",
         b.prediction->at_first_unstable ? equilibrium_to_json(*b.prediction->at_first_unstable) : json(nullptr)}};
  }
  json out = scenario_identity_json(scenario, plant);
  out.update(json{
      {"kind", "boundary"},
      {"cost_level", cost_level},
      {"direction", sim::to_string(b.direction)},
      {"low_percent", b.low_percent},
      {"high_percent", b.high_percent},
      {"grid_step_percent", b.grid_step_percent},
      {"precision_percent", b.precision_percent},
      {"reach_percent", b.reach_percent},
      {"reach_bound", b.reach_bound},
      {"critical_offset_percent", optional_number_json(b.critical_offset_percent)},
      {"critical_bracket_percent", b.critical_bracket
                                       ? json({b.critical_bracket->below_percent, b.critical_bracket->above_percent})
                                       : json(nullptr)},
      {"critical_bracket_below", b.critical_bracket ? json(sim::to_string(b.critical_bracket->below)) : json(nullptr)},
      {"critical_failure", failure ? boundary_trial_json(*failure) : json(nullptr)},
      {"failure_outcome", failure ? json(sim::to_string(failure->verdict)) : json(nullptr)},
      {"first_failing_bound", failure ? optional_text_json(failure->first_failing_bound) : json(nullptr)},
      {"first_failing_dof", failure ? optional_text_json(failure->first_failing_bound) : json(nullptr)},
      {"diverged_at_s", failure ? optional_number_json(failure->diverged_at_s) : json(nullptr)},
      {"unstable_mode_dofs", failure ? optional_text_json(failure->unstable_mode_dofs) : json(nullptr)},
      {"failure_wheel_momentum_Nms", failure ? vector_to_json(failure->final_wheel_momenta_Nms) : json(nullptr)},
      {"failure_rw3_momentum_Nms", failure ? vector_to_json(failure->final_wheel_momenta_Nms) : json(nullptr)},
      {"fails_at_low_end", b.fails_at_low_end},
      {"nothing_fails", b.nothing_fails},
      {"unresolved_trials", b.unresolved},
      {"transitions", boundary_transitions_json(b)},
      {"prediction", prediction},
      {"perturbation", {{"size", options.perturbation.size}, {"seed", options.perturbation.seed}}},
      {"horizon_s", options.horizon_s},
      {"relative_tolerance", options.integrator.relative_tolerance},
      {"trials", trials},
      {"wall_time_s", b.wall_time_s}});
  return out;
}

std::string boundary_csv(const sim::ClosedLoopPlant& plant, const sim::BoundaryScan& b) {
  std::string csv =
      "offset_percent,outcome,verdict_class,converged,diverged_at_s,first_failing_bound,unstable_mode_dofs";
  for (const auto& w : plant.wheel_channels()) csv += ",h_" + w.name;
  csv += ",steps\n";
  for (const auto& t : b.trials) {
    csv += fmt::format("{:.17g},{},{},{},{},{},{}", t.offset_percent, sim::to_string(t.verdict),
                       sim::to_string(t.verdict_class()), t.verdict == sim::Verdict::kConverged ? "true" : "false",
                       t.diverged_at_s ? fmt::format("{:.17g}", *t.diverged_at_s) : "", t.first_failing_bound,
                       t.unstable_mode_dofs);
    for (Eigen::Index k = 0; k < t.final_wheel_momenta_Nms.size(); ++k) {
      csv += fmt::format(",{:.17g}", t.final_wheel_momenta_Nms(k));
    }
    csv += fmt::format(",{}\n", t.steps);
  }
  return csv;
}

}  // namespace emff::io
