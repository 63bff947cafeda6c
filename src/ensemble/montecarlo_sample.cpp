#include "emff/ensemble/montecarlo_sample.hpp"

#include <string>

#include "emff/control/riccati.hpp"
#include "emff/ensemble/montecarlo.hpp"

namespace emff::ensemble {
namespace {

nlohmann::json unrun_record(const char* outcome, const std::exception& e) {
  return {{"converged", false}, {"outcome", outcome}, {"class", "unresolved"}, {"solver_message", e.what()}};
}

}  // namespace

MonteCarloSample run_montecarlo_sample(const io::Scenario& scenario, const ClosedLoopCase& nominal, long index,
                                       const MonteCarloSampleOptions& options) {
  const MonteCarloSpec& spec = scenario.montecarlo;
  const std::vector<io::Override> draws = sample_overrides(spec, options.seed, index);
  nlohmann::json values = nlohmann::json::object();
  for (const auto& d : draws) values[d.key] = std::stod(d.value);
  MonteCarloSample out;
  try {
    const io::Scenario s = io::reparse_scenario(scenario, draws);
    sim::SimulationOptions run_options = s.simulation;
    if (options.adjust) options.adjust(run_options);
    run_options.initial = s.initial_deviation.value_or(sim::InitialDeviation{});
    if (options.derive_perturbation_seed) run_options.perturbation.seed = sample_perturbation_seed(options.seed, index);
    sim::SimulationResult run = disperses_the_design(spec)
                                    ? run_case(prepare_case(s, nominal.level), run_options)
                                    : run_case({s, nominal.level, nominal.model, nominal.linearization, nominal.design,
                                                sim::ClosedLoop(nominal.model, nominal.design.lqr.K, run_options.limits,
                                                                run_options.near_field_coils)},
                                               run_options);
    out.record = run_record(run);
    out.record["perturbation_seed"] = run_options.perturbation.seed;
    if (options.keep_run) out.run = std::move(run);
  } catch (const io::ScenarioError& e) {  // a combination of values the scenario's rules refuse
    out.record = unrun_record("invalid_sample", e);
  } catch (const control::CareSolutionError& e) {
    out.record = unrun_record("design_failed", e);
  } catch (const control::SlicotError& e) {
    out.record = unrun_record("design_failed", e);
  } catch (const std::domain_error& e) {  // no relative equilibrium for this sample's parameters
    out.record = unrun_record("design_failed", e);
  }
  out.record["values"] = values;
  return out;
}

}  // namespace emff::ensemble
