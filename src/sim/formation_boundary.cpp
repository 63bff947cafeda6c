#include "emff/sim/formation_boundary.hpp"

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>

namespace emff::sim {

const char* to_string(FormationScanDirection direction) {
  return direction == FormationScanDirection::kExpansion ? "expansion" : "start";
}

FormationBoundaryScan scan_formation_boundary(const FormationLoop& loop, const FormationClosedLoopOptions& options,
                                              const FormationBoundaryOptions& scan) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("formation boundary scan: " + what); };
  if (options.initial_deviation.size() != 0) bad("the scan sets the start; leave the options' initial deviation empty");
  const int n = loop.chart.size();
  Eigen::VectorXd per_percent;  // the start at 1 %
  if (scan.direction == FormationScanDirection::kExpansion) {
    if (scan.start.size() != 0) bad("an expansion scan starts from the steady spin; it takes no start to scale");
    per_percent = formation_expansion(loop.chart, 1.0);
  } else {
    if (scan.start.size() != n || !scan.start.allFinite()) {
      bad(fmt::format("a scaled-start scan needs a finite start of {} chart coordinates (got {})", n,
                      scan.start.size()));
    }
    per_percent = scan.start / 100.0;
  }
  const FormationBoundReach reach = formation_bound_reach(loop, options, per_percent);
  if (!std::isfinite(reach.factor)) {
    bad("the start moves nothing the divergence bounds see (only the centre of mass, or nothing at all)");
  }
  const double edge = reach.factor - 0.5;
  const VerdictScanRange range{scan.low_percent.value_or(-edge), scan.high_percent.value_or(edge),
                               scan.grid_step_percent, scan.precision_percent};
  check_scan_range(range);
  if (!(std::abs(range.low_percent) < reach.factor && std::abs(range.high_percent) < reach.factor)) {
    bad(
        fmt::format("the range [{}, {}] % must lie strictly inside ±{:.6g} %, where the {} start meets the divergence "
                    "bound on {}",
                    range.low_percent, range.high_percent, reach.factor, to_string(scan.direction), reach.bound));
  }

  const auto started = std::chrono::steady_clock::now();
  std::mutex trials_mutex;  // the trials may run on several threads (scan.run_tasks)
  std::map<double, FormationBoundaryTrial> trials;
  const VerdictScan found = scan_verdicts(
      range,
      [&](double percent) {
        FormationClosedLoopOptions o = options;
        o.linear = false;
        o.initial_deviation = percent * per_percent;
        const FormationClosedLoopResult r = simulate_formation_closed_loop(loop, o);
        FormationBoundaryTrial t;
        t.offset_percent = percent;
        t.verdict = r.outcome.verdict;
        t.first_failing_dof = r.outcome.first_failing_dof;
        t.diverged_at_s = r.outcome.diverged_at_s;
        const bool reached_the_end = !r.outcome.diverged_at_s && !r.outcome.solver_failed();
        if (reached_the_end) t.final_spectral_abscissa = r.final_spectral_abscissa;
        t.final_scaled_deviation = r.outcome.final_scaled_deviation;
        t.final_time_s = r.final_time_s;
        t.solver_message = r.outcome.solver_message;
        t.steps = r.statistics.steps;
        const std::lock_guard lock(trials_mutex);
        return trials.emplace(percent, t).first->second.verdict_class();
      },
      scan.run_tasks);

  FormationBoundaryScan out;
  out.direction = scan.direction;
  copy_verdict_scan(range, found, trials, out);
  out.reach_percent = reach.factor;
  out.reach_bound = reach.bound;
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return out;
}

}  // namespace emff::sim
