#include "emff/sim/stability_boundary.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <stdexcept>

namespace emff::sim {

BoundaryScan scan_stability_boundary(const ClosedLoop& loop, const linear::Linearization& linearization,
                                     const SimulationOptions& options, const BoundaryScanOptions& scan) {
  const double edge = 100.0 * options.bounds.radius_fraction - 0.5;
  const VerdictScanRange range{scan.low_percent.value_or(-edge), scan.high_percent.value_or(edge),
                               scan.grid_step_percent, scan.precision_percent};
  const double low = range.low_percent, high = range.high_percent;
  check_scan_range(range);
  const double limit = 100.0 * options.bounds.radius_fraction;
  if (!(std::abs(low) < limit && std::abs(high) < limit)) {
    throw std::invalid_argument(
        fmt::format("boundary scan: the range [{}, {}] % must lie strictly inside the "
                    "divergence bound ±{} % of r0 (collision inward, escape outward)",
                    low, high, limit));
  }
  if (options.initial.values(model::kR) != 0.0) {
    throw std::invalid_argument("boundary scan: the scan sets Δr itself; give the other initial deviations only");
  }
  const auto start = std::chrono::steady_clock::now();
  const double r0 = loop.trim().radius_m;
  std::mutex trials_mutex;  // the trials may run on several threads (scan.run_tasks)
  std::map<double, BoundaryTrial> trials;
  const VerdictScan found = scan_verdicts(
      range,
      [&](double percent) {
        SimulationOptions o = options;
        o.linear = false;
        o.initial = options.initial;
        o.initial.values(model::kR) = percent / 100.0 * r0;
        const SimulationResult r = simulate_closed_loop(loop, linearization, o);
        BoundaryTrial t;
        t.offset_percent = percent;
        t.verdict = r.outcome.verdict;
        t.first_failing_dof = r.outcome.first_failing_dof;
        t.diverged_at_s = r.outcome.diverged_at_s;
        if (r.final_equilibrium && !r.final_equilibrium->stable)
          t.unstable_mode_dofs = unstable_dofs(*r.final_equilibrium);
        t.final_wheel_momenta_Nms = r.final_wheel_momenta_Nms;
        t.solver_message = r.outcome.solver_message;
        t.steps = r.statistics.steps;
        const std::lock_guard lock(trials_mutex);
        return trials.emplace(percent, t).first->second.verdict_class();
      },
      scan.run_tasks);

  BoundaryScan out;
  copy_verdict_scan(range, found, trials, out);
  out.prediction = predict_stable_offsets(loop, linearization, low, high, std::min(0.01, scan.precision_percent));
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace emff::sim
