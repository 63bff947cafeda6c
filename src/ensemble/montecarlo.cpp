#include "emff/ensemble/montecarlo.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "emff/ensemble/ensemble_records.hpp"
#include "emff/ensemble/failure_sensitivity.hpp"
#include "emff/ensemble/montecarlo_sample.hpp"
#include "emff/ensemble/sample_statistics.hpp"
#include "emff/io/digest.hpp"
#include "emff/io/json.hpp"
#include "emff/io/run_output.hpp"
#include "emff/version.hpp"

namespace emff::ensemble {

bool is_plant_key(const io::Scenario& scenario, const std::string& key) {
  auto starts = [&key](const char* prefix) { return key.rfind(prefix, 0) == 0; };
  if (starts("simulation.") || starts("coils.")) return true;
  if (scenario.is_pair()) return starts("spacecraft.") || starts("spacecraft_b.");
  // A formation's craft: spacecraft.<name>.<key>, of which the craft as built, its hardware's limits and its start.
  if (!starts("spacecraft.")) return false;
  const std::size_t dot = key.find('.', std::string("spacecraft.").size());
  if (dot == std::string::npos) return false;
  const std::string own = key.substr(dot + 1);
  for (const char* plant : {"mass_kg", "inertia_kg_m2", "wheel_axial_inertia_kg_m2", "dipole_limit_Am2", "coil_",
                            "torque_limit_Nm", "wheel_speed_limit_rpm", "initial_"}) {
    if (own.rfind(plant, 0) == 0) return true;
  }
  return false;
}

void check_dispersions(const io::Scenario& scenario) {
  const MonteCarloSpec& spec = scenario.common().montecarlo;
  const std::string& source = scenario.common().source;
  if (spec.dispersions.empty()) {
    throw io::ScenarioError(source, 0, "montecarlo.dispersions", "the scenario declares no dispersions",
                            "a [montecarlo.dispersions] table (docs/ensembles.md; the paper scenario has one)");
  }
  for (const Dispersion& d : spec.dispersions) {
    if (spec.gain == io::SampleGain::kNominal && !is_plant_key(scenario, d.key)) {
      throw io::ScenarioError(
          source, 0, "montecarlo.dispersions." + d.key,
          fmt::format("{} shapes the design (its operating point, weights or trim), not the spacecraft, and each "
                      "sample runs the nominal design (gain = \"nominal\")",
                      d.key),
          "a key of the spacecraft as built, their limits, coils, the run or its start; or [montecarlo] gain = "
          "\"redesigned\" (emff montecarlo --redesign) to design each sample anew");
    }
    if (d.key == "simulation.perturbation_seed") {
      throw io::ScenarioError(source, 0, "montecarlo.dispersions." + d.key,
                              "each sample's perturbation seed is derived from (seed, index)",
                              "a dispersion of any other key");
    }
    for (const double value : {d.support_low(), d.support_high()}) {
      const std::string origin = fmt::format("montecarlo dispersion {}", d.key);
      try {
        (void)io::reparse_scenario(scenario, std::vector<io::Override>{io::number_override(d.key, value, origin)});
      } catch (const io::ScenarioError& e) {
        throw io::ScenarioError(source, 0, "montecarlo.dispersions." + d.key,
                                fmt::format("{} {} can draw {:g}, which the scenario refuses: {}",
                                            to_string(d.distribution), d.key, value, e.what()),
                                "a support inside the key's range (narrow sigma or truncate_sigma, or low/high)");
      }
    }
  }
}

std::vector<io::Override> sample_overrides(const MonteCarloSpec& spec, std::uint64_t seed, long index, long count) {
  const std::vector<double> values = draw_sample(spec, seed, index, count);
  std::vector<io::Override> out;
  out.reserve(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    const std::string& key = spec.dispersions[i].key;
    out.push_back(io::number_override(key, values[i], fmt::format("montecarlo sample {}: {}", index, key)));
  }
  return out;
}

bool redesigns_each_sample(const MonteCarloSpec& spec) {
  if (spec.gain == io::SampleGain::kNominal) return false;
  for (const Dispersion& d : spec.dispersions) {
    if (d.key.rfind("simulation.", 0) != 0) return true;
  }
  return false;
}

ProportionInterval wilson_interval(long successes, long n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double nn = static_cast<double>(n), p = static_cast<double>(successes) / nn, z2 = z * z;
  const double centre = (p + z2 / (2.0 * nn)) / (1.0 + z2 / nn);
  const double half = z / (1.0 + z2 / nn) * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn));
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

namespace {

/// A histogram of `values` over [low, high] in `bins` equal bins, split by converged or not.
nlohmann::json histogram(const std::vector<double>& values, const std::vector<bool>& converged, double low, double high,
                         int bins) {
  std::vector<long> pass(static_cast<std::size_t>(bins), 0), fail(static_cast<std::size_t>(bins), 0);
  std::vector<double> edges(static_cast<std::size_t>(bins + 1));
  if (!(high > low)) high = low + 1.0;
  for (int k = 0; k <= bins; ++k) edges[static_cast<std::size_t>(k)] = low + (high - low) * k / bins;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const int k = std::clamp(static_cast<int>((values[i] - low) / (high - low) * bins), 0, bins - 1);
    (converged[i] ? pass : fail)[static_cast<std::size_t>(k)]++;
  }
  return {{"edges", edges}, {"converged", pass}, {"not_converged", fail}};
}

double sample_mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

double sample_variance(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = sample_mean(v);
  double s = 0.0;
  for (double x : v) s += (x - m) * (x - m);
  return s / static_cast<double>(v.size() - 1);
}

/// Per dispersion, how the failures (the samples that did not converge) depend on its draws: the rate per decile with
/// its χ² homogeneity test, and a logistic fit on the standardized draws; then the dispersions ordered from the most
/// telling (the smallest p-value of the deciles' test, then the largest logistic |z|).
nlohmann::json failure_sensitivity(const MonteCarloSpec& spec, const std::vector<nlohmann::json>& records,
                                   const std::vector<bool>& converged) {
  std::vector<bool> failed;
  long failures = 0;
  for (bool c : converged) {
    failed.push_back(!c);
    failures += c ? 0 : 1;
  }
  nlohmann::json per_key = nlohmann::json::array();
  struct Strength {
    double p_value, z;
    std::string key;
  };
  std::vector<Strength> strength;
  for (const Dispersion& d : spec.dispersions) {
    std::vector<double> v;
    for (const auto& r : records) v.push_back(r["values"][d.key].get<double>());
    const DecileFailureRates deciles = failure_rates_by_decile(v, failed);
    const std::optional<LogisticFit> fit = logistic_failure_fit(v, failed);
    nlohmann::json logistic;  // null: too few distinct values
    if (fit && fit->separated) {
      logistic = {{"separated", true}};
    } else if (fit) {
      logistic = {{"separated", false},
                  {"intercept", fit->intercept},
                  {"slope_per_sigma", fit->slope_per_sigma},
                  {"slope_std_error", fit->slope_std_error},
                  {"z", fit->z}};
    }
    // The order: the deciles' homogeneity test first (it sees a band as well as a trend), by its p-value, smallest
    // first; ties (p-values that underflow to 0) by the logistic |z|, a separation the strongest.
    const DecileHomogeneityTest homogeneity = decile_homogeneity(deciles);
    const bool telling_separation = fit && fit->separated && failures > 0 && failures < static_cast<long>(v.size());
    const double z = telling_separation ? INFINITY : fit && !fit->separated ? std::abs(fit->z) : 0.0;
    strength.push_back({homogeneity.p_value, z, d.key});
    per_key.push_back({{"key", d.key},
                       {"deciles",
                        {{"edges", deciles.edges},
                         {"samples", deciles.samples},
                         {"failures", deciles.failures},
                         {"failure_rate", deciles.rates},
                         {"chi_square", homogeneity.chi_square},
                         {"degrees_of_freedom", homogeneity.degrees_of_freedom},
                         {"p_value", homogeneity.p_value}}},
                       {"logistic", logistic}});
  }
  std::stable_sort(strength.begin(), strength.end(), [](const Strength& a, const Strength& b) {
    return a.p_value != b.p_value ? a.p_value < b.p_value : a.z > b.z;
  });
  nlohmann::json order = nlohmann::json::array();
  for (const Strength& st : strength) order.push_back(st.key);
  return {{"failures", failures}, {"by_dispersion", per_key}, {"order", order}};
}

}  // namespace

nlohmann::json montecarlo_header(const ClosedLoopCase& nominal, const sim::RunOptions& options, long samples,
                                 std::uint64_t seed) {
  const MonteCarloSpec& spec = nominal.scenario.common().montecarlo;
  nlohmann::json header = ensemble_header("montecarlo", nominal, nominal.level);
  header.update(nlohmann::json{{"samples", samples},
                               {"seed", seed},
                               {"dispersions", io::dispersions_to_json(spec)},
                               {"gain", to_string(spec.gain)},
                               {"sampling", to_string(spec.sampling)},
                               {"nominal_design_sha256", design_digest(*nominal.plant)},
                               {"simulation", io::run_options_identity(*nominal.plant, options)}});
  return header;
}

nlohmann::json montecarlo_summary(const io::Scenario& scenario, nlohmann::json header,
                                  const std::vector<nlohmann::json>& records, int worst_count) {
  const MonteCarloSpec& spec = scenario.common().montecarlo;
  nlohmann::json summary = ensemble_summary(scenario, std::move(header));
  const long samples = static_cast<long>(records.size());
  const OutcomeCounts counts = count_outcomes(records);
  const long converged = counts.converged;
  std::vector<bool> passed;
  for (const auto& r : records) passed.push_back(r["converged"].get<bool>());
  const ProportionInterval ci = wilson_interval(converged, samples);
  // The worst samples: failures first (diverged, unstable), then unresolved, then the slowest to converge; within a
  // class the largest final/initial scaled deviation first, then the index.
  std::vector<std::size_t> order(records.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  auto rank_of = [](const nlohmann::json& r) {
    const std::string c = r["class"].get<std::string>();
    return c == "fail" ? 0 : c == "unresolved" ? 1 : 2;
  };
  auto ratio = [](const nlohmann::json& r) -> double {
    if (!r.contains("final_scaled_deviation") || !r.contains("initial_scaled_deviation") ||
        !r["final_scaled_deviation"].is_number() || !r["initial_scaled_deviation"].is_number()) {
      return INFINITY;  // a sample that never ran (or a non-finite number, which JSON holds as null): worst
    }
    const double initial = r["initial_scaled_deviation"].get<double>();
    return initial > 0 ? r["final_scaled_deviation"].get<double>() / initial : 0.0;
  };
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const int ra = rank_of(records[a]), rb = rank_of(records[b]);
    if (ra != rb) return ra < rb;
    return ratio(records[a]) > ratio(records[b]);
  });
  nlohmann::json worst = nlohmann::json::array();
  for (std::size_t k = 0; k < std::min<std::size_t>(order.size(), static_cast<std::size_t>(worst_count)); ++k) {
    const auto& r = records[order[k]];
    worst.push_back({{"index", r["index"]},
                     {"outcome", r["outcome"]},
                     {"values", r["values"]},
                     {"final_to_initial_scaled_deviation", ratio(r)}});
  }
  nlohmann::json statistics = nlohmann::json::array();
  nlohmann::json histograms;
  for (const auto& d : spec.dispersions) {
    std::vector<double> v;
    for (const auto& r : records) v.push_back(r["values"][d.key].get<double>());
    statistics.push_back({{"key", d.key},
                          {"sample_mean", sample_mean(v)},
                          {"sample_variance", sample_variance(v)},
                          {"expected_mean", d.expected_mean()},
                          {"expected_variance", d.expected_variance()}});
    histograms[d.key] = histogram(v, passed, d.support_low(), d.support_high(), 20);
  }
  // The metrics of the runs, each with its unit, NumPy's statistics and a histogram over the data's own range.
  struct Metric {
    const char* key;
    const char* unit;
    bool converged_only;
  };
  nlohmann::json metric_statistics = nlohmann::json::object();
  nlohmann::json worst_by_metric = nlohmann::json::object();
  // Of the converged samples, except the time in saturation (of every sample that ran: saturation is what a failure
  // is often caused by). A diverged run's final deviation and peaks are where it crossed a bound, not a property of
  // the controller.
  for (const Metric& m : {Metric{"settling_time_s", "s", true}, Metric{"final_scaled_deviation", "1", true},
                          Metric{"peak_dipole_Am2", "A·m²", true}, Metric{"peak_torque_Nm", "N·m", true},
                          Metric{"time_in_saturation_s", "s", false}}) {
    std::vector<double> v;
    std::vector<std::pair<double, long>> by_value;  // (value, index), for the worst samples by this metric
    for (const auto& r : records) {
      if (m.converged_only && !r["converged"].get<bool>()) continue;
      if (!r.contains("metrics") || !r["metrics"][m.key].is_number()) continue;  // a sample that never ran
      v.push_back(r["metrics"][m.key].get<double>());
      by_value.emplace_back(v.back(), r["index"].get<long>());
    }
    // The largest first (every metric is worse larger), ties by index.
    std::stable_sort(by_value.begin(), by_value.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
    nlohmann::json worst_here = nlohmann::json::array();
    for (std::size_t k = 0; k < std::min(by_value.size(), static_cast<std::size_t>(worst_count)); ++k) {
      worst_here.push_back({{"index", by_value[k].second}, {"value", by_value[k].first}});
    }
    worst_by_metric[m.key] = std::move(worst_here);
    const SampleStatistics st = sample_statistics(v);
    const std::vector<double> edges = data_bin_edges(v);
    metric_statistics[m.key] = {{"unit", m.unit},  {"count", st.count},
                                {"mean", st.mean}, {"std", st.standard_deviation},
                                {"q05", st.q05},   {"q50", st.q50},
                                {"q95", st.q95},   {"min", st.min},
                                {"max", st.max},   {"histogram", {{"edges", edges}, {"counts", bin_counts(v, edges)}}}};
    if (std::string(m.key) == "settling_time_s" && !v.empty()) {
      // The figure's histogram of settling times: the same data-derived bins (before, 20 bins from 0, which put
      // every sample of a narrow spread in one bin).
      histograms["settling_time_s"] = {{"edges", edges},
                                       {"converged", bin_counts(v, edges)},
                                       {"not_converged", std::vector<long>(edges.size() - 1, 0)}};
    }
  }
  summary["sensitivity"] = failure_sensitivity(spec, records, passed);
  summary["samples"] = records;
  summary["sample_count"] = samples;
  summary["converged_count"] = converged;
  summary["converged_fraction"] = samples > 0 ? static_cast<double>(converged) / static_cast<double>(samples) : 0.0;
  summary["converged_fraction_interval"] = {
      {"low", ci.low}, {"high", ci.high}, {"confidence", 0.95}, {"method", "Wilson score"}};
  summary["outcome_counts"] = counts.by_outcome;
  summary["outcome_cause_counts"] = counts.by_outcome_and_cause;
  summary["worst_samples"] = worst;
  summary["worst_samples_by_metric"] = worst_by_metric;
  summary["dispersion_statistics"] = statistics;
  summary["histograms"] = histograms;
  summary["statistics"] = metric_statistics;
  return summary;
}

std::string montecarlo_csv(const MonteCarloSpec& spec, const std::vector<nlohmann::json>& records) {
  std::vector<std::string> columns;
  for (const char* key :
       {"converged", "outcome", "class", "cause/kind", "diverged_at_s", "first_failing_bound", "first_failing_dof",
        "settling_time_s", "final_scaled_deviation", "peak_dipole_Am2", "peak_torque_Nm", "steps"})
    columns.emplace_back(key);
  for (const auto& d : spec.dispersions) columns.push_back("values/" + d.key);
  return records_csv(records, columns);
}

}  // namespace emff::ensemble
