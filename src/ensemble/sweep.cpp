#include "emff/ensemble/sweep.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "emff/control/riccati.hpp"
#include "emff/ensemble/ensemble_records.hpp"
#include "emff/ensemble/roa.hpp"
#include "emff/io/boundary_output.hpp"
#include "emff/io/digest.hpp"
#include "emff/io/json.hpp"
#include "emff/io/run_output.hpp"
#include "emff/version.hpp"

namespace emff::ensemble {
namespace {

/// The slowest closed-loop eigenvalue of the design (the designed ones: a formation's centre of mass is no part).
double slowest_designed_eigenvalue(const ClosedLoopCase& c) {
  const Eigen::VectorXcd& e =
      c.pair ? c.pair->design.lqr.closed_loop_eigenvalues : c.formation->design.lqr.closed_loop_eigenvalues;
  double slowest = -INFINITY;
  for (Eigen::Index i = 0; i < e.size(); ++i) slowest = std::max(slowest, e(i).real());
  return slowest;
}

sim::RunOptions adjusted(const ClosedLoopCase& c, const SweepRun& run) {
  sim::RunOptions options = c.run_options();
  if (run.adjust) run.adjust(options);
  return options;
}

}  // namespace

SweepSpec parse_sweep(const std::string& spec, const std::string& option, bool geometric) {
  SweepSpec sweep;
  sweep.axis = parse_grid_axis(spec, option, geometric);
  // KEY or KEY,KEY,...: several keys set to the same value (the RW-3 torque weights of both craft).
  for (std::size_t start = 0;;) {
    const auto comma = sweep.axis.name.find(',', start);
    sweep.keys.push_back(sweep.axis.name.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  for (const std::string& key : sweep.keys) {
    (void)io::parse_override_path(key, option + " " + spec);
    if (key.rfind("simulation.initial", 0) == 0 || key.rfind("montecarlo", 0) == 0) {
      throw std::invalid_argument(
          fmt::format("{} {}: sweep scans the boundary from the start; map starts with emff roa instead", option, key));
    }
    if (std::count(sweep.keys.begin(), sweep.keys.end(), key) > 1) {
      throw std::invalid_argument(fmt::format("{} {}: {} is given twice", option, spec, key));
    }
  }
  return sweep;
}

std::vector<io::Override> sweep_overrides(const SweepSpec& sweep, double value, const std::string& origin) {
  std::vector<io::Override> out;
  for (const std::string& key : sweep.keys) out.push_back(io::number_override(key, value, origin));
  return out;
}

void check_sweep_values(const io::Scenario& scenario, const SweepSpec& sweep) {
  for (const double v : sweep.axis.values()) {
    (void)io::reparse_scenario(scenario,
                               sweep_overrides(sweep, v, fmt::format("--param {}={:.17g}", sweep.axis.name, v)));
  }
}

nlohmann::json sweep_header(const ClosedLoopCase& nominal, const SweepSpec& sweep, const SweepRun& run) {
  sim::RunOptions identity = adjusted(nominal, run);
  identity.start = nominal.plant->start(run.base);
  const sim::BoundaryScanOptions& scan = run.scan;
  nlohmann::json header = ensemble_header("sweep", nominal, run.level);
  header.update(nlohmann::json{{"parameter", axis_to_json(sweep.axis, "")},
                               {"scan",
                                {{"direction", sim::to_string(scan.direction)},
                                 {"low_percent", io::optional_number_json(scan.low_percent)},
                                 {"high_percent", io::optional_number_json(scan.high_percent)},
                                 {"grid_step_percent", scan.grid_step_percent},
                                 {"precision_percent", scan.precision_percent}}},
                               {"simulation", io::run_options_identity(*nominal.plant, identity)}});
  return header;
}

nlohmann::json sweep_record(const io::Scenario& scenario, const SweepSpec& sweep, const SweepRun& run, long index) {
  const double v = sweep.axis.values()[static_cast<std::size_t>(index)];
  const io::Scenario s =
      io::reparse_scenario(scenario, sweep_overrides(sweep, v, fmt::format("--param value {}", index)));
  nlohmann::json record;
  std::optional<ClosedLoopCase> c;
  try {
    c = prepare_case(s, run.level);
  } catch (const control::CareSolutionError& e) {
    record = {{"design", "failed"}, {"message", e.what()}};
  } catch (const control::SlicotError& e) {
    record = {{"design", "failed"}, {"message", e.what()}};
  } catch (const std::domain_error& e) {  // no relative equilibrium for this value
    record = {{"design", "failed"}, {"message", e.what()}};
  } catch (const std::invalid_argument& e) {  // a design this value makes impossible (not stabilizable)
    record = {{"design", "failed"}, {"message", e.what()}};
  }
  if (c) {
    sim::BoundaryScanOptions scan = run.scan;
    scan.start = c->plant->start(run.base);
    if (scan.start.isZero(0.0)) scan.start.resize(0);
    const sim::BoundaryScan b = sim::scan_boundary(*c->plant, adjusted(*c, run), scan);
    const nlohmann::json transitions = io::boundary_transitions_json(b);
    record = {
        {"design", "ok"},
        {"critical_offset_percent", io::optional_number_json(b.critical_offset_percent)},
        {"critical_failure",
         b.critical_failure ? nlohmann::json(sim::to_string(b.critical_failure->verdict)) : nlohmann::json()},
        {"fails_at_low_end", b.fails_at_low_end},
        {"nothing_fails", b.nothing_fails},
        {"transitions", transitions},
        {"trials", b.trials.size()},
        {"low_percent", b.low_percent},
        {"high_percent", b.high_percent},
        {"unresolved", b.unresolved},
        {"predicted_first_unstable_outward_percent",
         b.prediction ? io::optional_number_json(b.prediction->first_unstable_outward_percent) : nlohmann::json()},
        {"closed_loop_max_real_per_s", slowest_designed_eigenvalue(*c)},
        {"message", nullptr}};
  }
  record["value"] = v;
  return record;
}

nlohmann::json sweep_summary(const io::Scenario& scenario, nlohmann::json header,
                             const std::vector<nlohmann::json>& records) {
  nlohmann::json summary = ensemble_summary(scenario, std::move(header));
  summary["values"] = records;
  return summary;
}

std::string sweep_csv(const SweepSpec& sweep, const std::vector<nlohmann::json>& records) {
  std::string csv = std::string("index,") + (sweep.keys.size() == 1 ? sweep.keys.front() : "value") +
                    ",design,critical_offset_percent,critical_failure,fails_at_low_end,nothing_fails,transitions,"
                    "unresolved,predicted_first_unstable_outward_percent,closed_loop_max_real_per_s\n";
  for (const auto& r : records) {
    std::string transitions;
    if (r.contains("transitions")) {
      for (const auto& t : r["transitions"]) {
        transitions += fmt::format("{}{:.6g}", transitions.empty() ? "" : " ",
                                   0.5 * (t["below_percent"].get<double>() + t["above_percent"].get<double>()));
      }
    }
    auto cell = [&r](const char* key) { return r.contains(key) ? io::csv_cell(r[key]) : std::string(); };
    csv += fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n", r["index"].get<long>(), io::csv_cell(r["value"]),
                       cell("design"), cell("critical_offset_percent"), cell("critical_failure"),
                       cell("fails_at_low_end"), cell("nothing_fails"), transitions, cell("unresolved"),
                       cell("predicted_first_unstable_outward_percent"), cell("closed_loop_max_real_per_s"));
  }
  return csv;
}

}  // namespace emff::ensemble
