// Region-of-attraction maps and Monte Carlo runs on threads, with the same records as `emff roa` and
// `emff montecarlo` (no journal: the results come back as Python objects; the CLI keeps journals and files).
#include <fmt/format.h>
#include <pybind11/stl.h>

#include <map>
#include <numeric>

#include "bindings.hpp"
#include "emff/ensemble/montecarlo.hpp"
#include "emff/ensemble/montecarlo_sample.hpp"
#include "emff/ensemble/parallel_for.hpp"
#include "emff/ensemble/roa.hpp"
#include "emff/io/digest.hpp"

namespace emff::python {
namespace {

nlohmann::json axis_json(const ensemble::GridAxis& a) {
  const int index = *sim::initial_deviation_index(a.name);
  return {{"name", a.name},
          {"low", a.low},
          {"high", a.high},
          {"points", a.points},
          {"unit", std::string(sim::initial_deviation_unit(index))},
          {"values", a.values()}};
}

/// Runs `task(i)` for i < total on `threads` threads (0: all cores); the records come back by index, each with it.
std::vector<nlohmann::json> run_all(long total, int threads, const std::function<nlohmann::json(long)>& task) {
  std::vector<long> indices(static_cast<std::size_t>(total));
  std::iota(indices.begin(), indices.end(), 0L);
  std::vector<nlohmann::json> records(static_cast<std::size_t>(total));
  {
    LongComputation computing;
    ensemble::parallel_for(indices, threads, [&](long i) {
      nlohmann::json record = task(i);
      record["index"] = i;
      records[static_cast<std::size_t>(i)] = std::move(record);
    });
  }
  return records;
}

nlohmann::json outcome_counts(const std::vector<nlohmann::json>& records, long& converged) {
  std::map<std::string, long> counts;
  converged = 0;
  for (const auto& r : records) {
    ++counts[r["outcome"].get<std::string>()];
    converged += r["converged"].get<bool>() ? 1 : 0;
  }
  return counts;
}

const ensemble::ClosedLoopCase& design_of(const py::object& target, const std::optional<std::string>& cost,
                                          std::optional<ensemble::ClosedLoopCase>& storage) {
  if (py::isinstance<ensemble::ClosedLoopCase>(target)) {
    const auto& c = target.cast<const ensemble::ClosedLoopCase&>();
    if (cost && *cost != c.level)
      throw py::value_error(fmt::format("cost \"{}\" given with a design at \"{}\"", *cost, c.level));
    return c;
  }
  if (!py::isinstance<io::Scenario>(target))
    throw py::type_error("expected an emff.Scenario (paper kind) or an emff.Design");
  const auto& scenario = target.cast<const io::Scenario&>();
  {
    py::gil_scoped_release release;
    storage = ensemble::prepare_case(scenario, cost.value_or(""));
  }
  return *storage;
}

}  // namespace

void bind_ensembles(py::module_& m) {
  m.def(
      "_roa",
      [](const py::object& target, const py::object& x, const py::object& y, const std::optional<std::string>& cost,
         const py::object& initial, int threads, const std::optional<double>& horizon_s,
         const std::optional<double>& rtol, const std::optional<double>& perturbation,
         const std::optional<long long>& seed) {
        std::optional<ensemble::ClosedLoopCase> storage;
        const ensemble::ClosedLoopCase& c = design_of(target, cost, storage);
        sim::SimulationOptions options = c.scenario.simulation;
        apply_run_arguments({horizon_s, rtol, perturbation, seed, std::nullopt}, options);
        const double r0 = c.scenario.parameters.radius_m;
        std::optional<sim::InitialDeviation> fixed;
        if (!initial.is_none()) fixed = initial_from(initial, std::nullopt, r0, {});
        options.initial = fixed.value_or(c.scenario.initial_deviation.value_or(sim::InitialDeviation{}));
        ensemble::RoaGrid grid{ensemble::roa_axis(axis_spec(x, "x"), "x", fixed, options, r0), std::nullopt};
        if (!y.is_none()) {
          grid.y = ensemble::roa_axis(axis_spec(y, "y"), "y", fixed, options, r0);
          if (grid.y->name == grid.x.name) throw py::value_error(fmt::format("x and y both map {}", grid.x.name));
        }
        const std::vector<nlohmann::json> records =
            run_all(grid.size(), threads, [&](long i) { return ensemble::roa_point_record(c, options, grid, i); });
        long converged = 0;
        nlohmann::json summary = {
            {"kind", "roa"},   {"scenario", c.scenario.source}, {"scenario_sha256", io::sha256_hex(c.scenario.text)},
            {"cost", c.level}, {"x", axis_json(grid.x)},        {"y", grid.y ? axis_json(*grid.y) : nlohmann::json()}};
        summary["outcome_counts"] = outcome_counts(records, converged);
        summary["points"] = records;
        summary["points_count"] = grid.size();
        summary["converged_count"] = converged;
        return to_python(summary);
      },
      py::arg("target"), py::arg("x"), py::arg("y"), py::arg("cost"), py::arg("initial"), py::arg("threads"),
      py::arg("horizon_s"), py::arg("rtol"), py::arg("perturbation"), py::arg("seed"));

  m.def(
      "_montecarlo",
      [](const io::Scenario& scenario, const std::optional<std::string>& cost, const std::optional<long>& samples,
         const std::optional<long long>& seed, int threads, const std::optional<double>& horizon_s,
         const std::optional<double>& rtol, const std::optional<double>& perturbation) {
        ensemble::check_dispersions(scenario);
        const ensemble::MonteCarloSpec& spec = scenario.montecarlo;
        const long count = samples.value_or(spec.samples);
        if (count < 1 || count > 10'000'000) throw py::value_error("samples: a whole number in [1, 10000000]");
        if (seed && (*seed < 0 || *seed > (1LL << 53))) throw py::value_error("seed: a whole number in [0, 2^53]");
        const std::uint64_t run_seed = seed ? static_cast<std::uint64_t>(*seed) : spec.seed;
        std::optional<ensemble::ClosedLoopCase> nominal;
        {
          py::gil_scoped_release release;
          nominal = ensemble::prepare_case(scenario, cost.value_or(""));
        }
        // The arguments are checked once, here, as the CLI checks its options before any sample runs.
        sim::SimulationOptions checked_options = scenario.simulation;
        const RunArguments arguments{horizon_s, rtol, perturbation, std::nullopt, std::nullopt};
        apply_run_arguments(arguments, checked_options);
        ensemble::MonteCarloSampleOptions sample_options;
        sample_options.seed = run_seed;
        sample_options.adjust = [&checked_options, &arguments](sim::SimulationOptions& o) {
          if (arguments.horizon_s) o.horizon_s = checked_options.horizon_s;
          if (arguments.rtol) o.integrator.relative_tolerance = checked_options.integrator.relative_tolerance;
          if (arguments.perturbation) o.perturbation.size = checked_options.perturbation.size;
        };
        sample_options.derive_perturbation_seed = !perturbation || *perturbation > 0;
        const std::vector<nlohmann::json> records = run_all(count, threads, [&](long i) {
          return ensemble::run_montecarlo_sample(scenario, *nominal, i, sample_options).record;
        });
        long converged = 0;
        nlohmann::json dispersions = nlohmann::json::array();
        for (const auto& d : spec.dispersions) {
          nlohmann::json j = {{"key", d.key},
                              {"distribution", ensemble::to_string(d.distribution)},
                              {"expected_mean", d.expected_mean()},
                              {"expected_variance", d.expected_variance()},
                              {"support", {d.support_low(), d.support_high()}}};
          dispersions.push_back(j);
        }
        nlohmann::json summary = {{"kind", "montecarlo"},
                                  {"scenario", scenario.source},
                                  {"scenario_sha256", io::sha256_hex(scenario.text)},
                                  {"cost", nominal->level},
                                  {"seed", run_seed},
                                  {"dispersions", dispersions},
                                  {"redesign_per_sample", ensemble::disperses_the_design(spec)}};
        summary["outcome_counts"] = outcome_counts(records, converged);
        const ensemble::ProportionInterval ci = ensemble::wilson_interval(converged, count);
        summary["samples"] = records;
        summary["sample_count"] = count;
        summary["converged_count"] = converged;
        summary["converged_fraction"] = static_cast<double>(converged) / static_cast<double>(count);
        summary["converged_fraction_interval"] = {
            {"low", ci.low}, {"high", ci.high}, {"confidence", 0.95}, {"method", "Wilson score"}};
        return to_python(summary);
      },
      py::arg("scenario"), py::arg("cost"), py::arg("samples"), py::arg("seed"), py::arg("threads"),
      py::arg("horizon_s"), py::arg("rtol"), py::arg("perturbation"));
}

}  // namespace emff::python
