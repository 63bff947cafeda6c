// Region-of-attraction maps, sweeps and Monte Carlo runs on threads, of either kind of scenario, with the same
// records and summaries as `emff roa`, `emff sweep` and `emff montecarlo` (the library's: no journal, the results
// come back as Python objects; the CLI keeps journals and files).
#include <fmt/format.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "emff/ensemble/montecarlo.hpp"
#include "emff/ensemble/montecarlo_sample.hpp"
#include "emff/ensemble/roa.hpp"
#include "emff/ensemble/sweep.hpp"

namespace emff::python {

void bind_ensembles(py::module_& m) {
  m.def(
      "_roa",
      [](const py::object& target, const py::object& x, const py::object& y, const std::optional<std::string>& cost,
         const py::object& initial, int threads, const std::optional<double>& horizon_s,
         const std::optional<double>& rtol, const std::optional<double>& perturbation,
         const std::optional<long long>& seed) {
        const ensemble::ClosedLoopCase c = case_of(target, cost);
        sim::RunOptions options = c.run_options();
        apply_run_arguments({horizon_s, rtol, perturbation, seed, std::nullopt}, options);
        const std::optional<sim::NamedValues> fixed = named_start_from(initial, std::nullopt);
        const sim::NamedValues base = fixed.value_or(c.scenario.common().start.value_or(sim::NamedValues{}));
        const ensemble::RoaGrid grid = ensemble::roa_grid(
            c, options, axis_spec(x, "x"), y.is_none() ? std::string() : axis_spec(y, "y"), base, fixed.has_value());
        const std::vector<nlohmann::json> records =
            run_all(grid.size(), threads, [&](long i) { return ensemble::roa_point_record(c, options, grid, i); });
        return to_python(ensemble::roa_summary(c, ensemble::roa_header(c, options, grid), records));
      },
      py::arg("target"), py::arg("x"), py::arg("y"), py::arg("cost"), py::arg("initial"), py::arg("threads"),
      py::arg("horizon_s"), py::arg("rtol"), py::arg("perturbation"), py::arg("seed"));

  m.def(
      "_sweep",
      [](const py::object& target, const std::string& param, bool log, const std::optional<std::string>& cost,
         const py::object& initial, const std::optional<double>& low_percent, const std::optional<double>& high_percent,
         double step_percent, double precision_percent, int threads, const std::optional<double>& horizon_s,
         const std::optional<double>& rtol, const std::optional<double>& perturbation,
         const std::optional<long long>& seed) {
        const io::Scenario& scenario = scenario_of(target);
        if (!scenario.closed_loop()) throw py::value_error("an open-loop formation has no closed loop to sweep");
        const ensemble::SweepSpec sweep = ensemble::parse_sweep(param, "param", log);
        ensemble::SweepRun run;
        run.level = scenario.checked_cost_level(cost.value_or(""));
        ensemble::check_sweep_values(scenario, sweep);
        const RunArguments arguments{horizon_s, rtol, perturbation, seed, std::nullopt};
        sim::RunOptions checked_options;  // the arguments checked once, here, as the CLI checks its options
        apply_run_arguments(arguments, checked_options);
        run.adjust = [arguments](sim::RunOptions& o) { apply_run_arguments(arguments, o); };
        if (low_percent) run.scan.low_percent = checked(*low_percent, "low_percent", -1e3, 1e3);
        if (high_percent) run.scan.high_percent = checked(*high_percent, "high_percent", -1e3, 1e3);
        run.scan.grid_step_percent = checked(step_percent, "step_percent", 1e-3, 100.0);
        run.scan.precision_percent = checked(precision_percent, "precision_percent", 1e-6, 50.0);
        if (auto fixed = named_start_from(initial, std::nullopt)) run.base = *fixed;
        const ensemble::ClosedLoopCase nominal = case_of(target, run.level);
        (void)nominal.plant->start(run.base);  // refuses an unknown start coordinate before any work
        const std::vector<nlohmann::json> records = run_all(
            sweep.axis.points, threads, [&](long i) { return ensemble::sweep_record(scenario, sweep, run, i); });
        return to_python(ensemble::sweep_summary(scenario, ensemble::sweep_header(nominal, sweep, run), records));
      },
      py::arg("scenario"), py::arg("param"), py::arg("log"), py::arg("cost"), py::arg("initial"),
      py::arg("low_percent"), py::arg("high_percent"), py::arg("step_percent"), py::arg("precision_percent"),
      py::arg("threads"), py::arg("horizon_s"), py::arg("rtol"), py::arg("perturbation"), py::arg("seed"));

  m.def(
      "_montecarlo",
      [](const py::object& target, const std::optional<std::string>& cost, const std::optional<long>& samples,
         const std::optional<long long>& seed, int threads, const std::optional<double>& horizon_s,
         const std::optional<double>& rtol, const std::optional<double>& perturbation, int worst, bool redesign,
         const std::optional<std::string>& sampling) {
        io::Scenario scenario = scenario_of(target);
        if (redesign) scenario.common().montecarlo.gain = io::SampleGain::kRedesigned;
        if (sampling) {
          if (*sampling != "random" && *sampling != "latin_hypercube") {
            throw py::value_error("sampling: \"random\" or \"latin_hypercube\"");
          }
          scenario.common().montecarlo.sampling =
              *sampling == "latin_hypercube" ? io::Sampling::kLatinHypercube : io::Sampling::kRandom;
        }
        ensemble::check_dispersions(scenario);
        const io::MonteCarloSpec& spec = scenario.common().montecarlo;
        const long count = samples.value_or(spec.samples);
        if (count < 1 || count > 10'000'000) throw py::value_error("samples: a whole number in [1, 10000000]");
        if (seed && (*seed < 0 || *seed > (1LL << 53))) throw py::value_error("seed: a whole number in [0, 2^53]");
        if (worst < 0 || worst > 1000) throw py::value_error("worst: a whole number in [0, 1000]");
        const std::uint64_t run_seed = seed ? static_cast<std::uint64_t>(*seed) : spec.seed;
        ensemble::ClosedLoopCase nominal = case_of(target, cost);
        nominal.scenario.common().montecarlo = scenario.common().montecarlo;  // as the header names it
        // The arguments are checked once, here, as the CLI checks its options before any sample runs.
        const RunArguments arguments{horizon_s, rtol, perturbation, std::nullopt, std::nullopt};
        sim::RunOptions identity = nominal.run_options();
        apply_run_arguments(arguments, identity);
        ensemble::MonteCarloSampleOptions sample_options;
        sample_options.seed = run_seed;
        sample_options.samples = count;
        sample_options.adjust = [arguments](sim::RunOptions& o) { apply_run_arguments(arguments, o); };
        sample_options.derive_perturbation_seed = !perturbation || *perturbation > 0;
        const std::vector<nlohmann::json> records = run_all(count, threads, [&](long i) {
          return ensemble::run_montecarlo_sample(scenario, nominal, i, sample_options).record;
        });
        return to_python(ensemble::montecarlo_summary(
            scenario, ensemble::montecarlo_header(nominal, identity, count, run_seed), records, worst));
      },
      py::arg("scenario"), py::arg("cost"), py::arg("samples"), py::arg("seed"), py::arg("threads"),
      py::arg("horizon_s"), py::arg("rtol"), py::arg("perturbation"), py::arg("worst"), py::arg("redesign"),
      py::arg("sampling"));
}

}  // namespace emff::python
