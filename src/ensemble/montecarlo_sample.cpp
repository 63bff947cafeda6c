#include "emff/ensemble/montecarlo_sample.hpp"

#include <string>

#include "emff/control/riccati.hpp"
#include "emff/ensemble/dispersion.hpp"
#include "emff/ensemble/montecarlo.hpp"
#include "emff/io/run_output.hpp"

namespace emff::ensemble {
namespace {

nlohmann::json unrun_record(const char* outcome, const std::exception& e) {
  return io::unrun_record(outcome, e.what());
}

/// The sample's case: its own trim and design when its draws change more than the start and the run's settings.
ClosedLoopCase sample_case(const io::Scenario& sample, const ClosedLoopCase& nominal, bool redesign) {
  return redesign ? prepare_case(sample, nominal.level) : with_scenario(nominal, sample);
}

}  // namespace

MonteCarloSample run_montecarlo_sample(const io::Scenario& scenario, const ClosedLoopCase& nominal, long index,
                                       const MonteCarloSampleOptions& options) {
  const io::MonteCarloSpec& spec = scenario.common().montecarlo;
  const std::vector<io::Override> draws = sample_overrides(spec, options.seed, index);
  nlohmann::json values = nlohmann::json::object();
  for (const auto& d : draws) values[d.key] = std::stod(d.value);
  MonteCarloSample out;
  std::optional<ClosedLoopCase> c;
  try {
    c = sample_case(io::reparse_scenario(scenario, draws), nominal, disperses_the_design(spec));
  } catch (const io::ScenarioError& e) {  // a combination of values the scenario's rules refuse
    out.record = unrun_record("invalid_sample", e);
  } catch (const control::CareSolutionError& e) {
    out.record = unrun_record("design_failed", e);
  } catch (const control::SlicotError& e) {
    out.record = unrun_record("design_failed", e);
  } catch (const std::domain_error& e) {  // no relative equilibrium for this sample's parameters
    out.record = unrun_record("design_failed", e);
  } catch (const std::invalid_argument& e) {  // a design the sample's parameters make impossible (not stabilizable)
    out.record = unrun_record("design_failed", e);
  }
  if (c) {
    sim::RunOptions run = c->run_options();
    if (options.adjust) options.adjust(run);
    run.start = c->scenario_start();
    run.linear = false;
    if (options.derive_perturbation_seed) run.perturbation.seed = sample_perturbation_seed(options.seed, index);
    sim::RunResult result = sim::run_closed_loop(*c->plant, run);
    out.record = io::run_record(sim::summarize(result));
    out.record["perturbation_seed"] = run.perturbation.seed;
    out.record["start"] = io::start_to_json(*c->plant, run.start);  // the start this sample ran from, drawn or not
    if (options.keep_run) {
      out.run = std::move(result);
      out.plant = c->plant;
    }
  }
  out.record["values"] = values;
  return out;
}

}  // namespace emff::ensemble
