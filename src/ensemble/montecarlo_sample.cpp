#include "emff/ensemble/montecarlo_sample.hpp"

#include <algorithm>
#include <string>

#include "emff/control/riccati.hpp"
#include "emff/ensemble/dispersion.hpp"
#include "emff/ensemble/montecarlo.hpp"
#include "emff/io/digest.hpp"
#include "emff/io/json.hpp"
#include "emff/io/run_output.hpp"

namespace emff::ensemble {
namespace {

nlohmann::json unrun_record(const char* outcome, const std::exception& e) {
  return io::unrun_record(outcome, e.what());
}

/// The sample's case: the nominal design on the sample's plant, or its own trim and design when each sample is
/// designed anew.
ClosedLoopCase sample_case(const io::Scenario& sample, const ClosedLoopCase& nominal, bool redesign) {
  return redesign ? prepare_case(sample, nominal.level) : with_scenario(nominal, sample);
}

}  // namespace

std::string design_digest(const sim::ClosedLoopPlant& plant) {
  // The law's numbers as the machine holds them: the gain, column by column, then the trim input.
  std::string bytes;
  const Eigen::MatrixXd& K = plant.deviation_gain();
  const Eigen::VectorXd& u0 = plant.nominal_input();
  bytes.append(reinterpret_cast<const char*>(K.data()), static_cast<std::size_t>(K.size()) * sizeof(double));
  bytes.append(reinterpret_cast<const char*>(u0.data()), static_cast<std::size_t>(u0.size()) * sizeof(double));
  return io::sha256_hex(bytes);
}

nlohmann::json sample_metrics(const sim::RunSummary& summary, const sim::RunResult& result) {
  // The longest any one coil or wheel motor was held at its limit (a wheel's speed is checked, not clamped).
  double saturated_s = 0.0;
  for (const sim::LimitUse& use : result.limit_use) {
    if (use.unit != "rad/s") saturated_s = std::max(saturated_s, use.time_beyond_s);
  }
  nlohmann::json m = {{"final_scaled_deviation", io::finite_or_null(summary.final_scaled_deviation)},
                      {"peak_dipole_Am2", io::finite_or_null(summary.peak_dipole_Am2)},
                      {"peak_torque_Nm", io::finite_or_null(summary.peak_torque_Nm)},
                      {"time_in_saturation_s", saturated_s}};
  m["settling_time_s"] = summary.settling_time_s ? nlohmann::json(*summary.settling_time_s) : nlohmann::json();
  return m;
}

MonteCarloSample run_montecarlo_sample(const io::Scenario& scenario, const ClosedLoopCase& nominal, long index,
                                       const MonteCarloSampleOptions& options) {
  const io::MonteCarloSpec& spec = scenario.common().montecarlo;
  const std::vector<io::Override> draws = sample_overrides(spec, options.seed, index, options.samples);
  nlohmann::json values = nlohmann::json::object();
  for (const auto& d : draws) values[d.key] = std::stod(d.value);
  MonteCarloSample out;
  std::optional<ClosedLoopCase> c;
  try {
    c = sample_case(io::reparse_scenario(scenario, draws), nominal, redesigns_each_sample(spec));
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
    const sim::RunSummary summary = sim::summarize(result);
    out.record = io::run_record(summary);
    out.record["perturbation_seed"] = run.perturbation.seed;
    out.record["start"] = io::start_to_json(*c->plant, run.start);  // the start this sample ran from, drawn or not
    out.record["design_sha256"] = design_digest(*c->plant);
    out.record["metrics"] = sample_metrics(summary, result);
    if (options.keep_run) {
      out.run = std::move(result);
      out.plant = c->plant;
    }
  }
  out.record["values"] = values;
  return out;
}

}  // namespace emff::ensemble
