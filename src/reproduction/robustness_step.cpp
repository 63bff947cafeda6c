// The report's robustness study: the scenario's [montecarlo] dispersions, the paper's design on each sample's
// spacecraft, as `emff montecarlo` runs them (the same library calls, so the summary is that command's for the same
// scenario, samples, seed and horizon), on all cores.
#include <numeric>

#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/ensemble/montecarlo.hpp"
#include "emff/ensemble/montecarlo_sample.hpp"
#include "emff/ensemble/parallel_for.hpp"
#include "emff/reproduction/steps.hpp"
#include "emff/sim/cancellation.hpp"

namespace emff::reproduction {

RobustnessStep robustness_step(const Context& context, const std::string& level) {
  RobustnessStep step;
  step.cost_level = level;
  const io::Scenario scenario(context.scenario);
  const io::MonteCarloSpec& spec = scenario.common().montecarlo;
  if (spec.dispersions.empty()) return step;  // nothing to study: the section says so
  try {
    ensemble::check_dispersions(scenario);
    const ensemble::ClosedLoopCase nominal = ensemble::prepare_case(scenario, level);
    sim::RunOptions identity = nominal.run_options();
    identity.horizon_s = context.base.horizon_s;
    identity.integrator = context.base.integrator;
    identity.start = nominal.scenario_start();
    ensemble::MonteCarloSampleOptions options;
    options.seed = spec.seed;
    options.samples = spec.samples;
    options.adjust = [&context](sim::RunOptions& o) {
      o.horizon_s = context.base.horizon_s;
      o.integrator = context.base.integrator;
    };
    std::vector<long> indices(static_cast<std::size_t>(spec.samples));
    std::iota(indices.begin(), indices.end(), 0L);
    std::vector<nlohmann::json> records(indices.size());
    ensemble::parallel_for(indices, context.threads, [&](long index) {
      nlohmann::json record = ensemble::run_montecarlo_sample(scenario, nominal, index, options).record;
      record["index"] = index;
      records[static_cast<std::size_t>(index)] = std::move(record);
    });
    step.summary = ensemble::montecarlo_summary(
        scenario, ensemble::montecarlo_header(nominal, identity, spec.samples, spec.seed), records, 10);
  } catch (const sim::Cancelled&) {
    throw;
  } catch (const std::exception& e) {
    step.failures.push_back({"robustness", level, std::nullopt, "", e.what()});
  }
  return step;
}

}  // namespace emff::reproduction
