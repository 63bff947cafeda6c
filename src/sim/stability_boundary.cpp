#include "emff/sim/stability_boundary.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <stdexcept>

namespace emff::sim {

BoundaryScan scan_stability_boundary(const ClosedLoop& loop, const linear::Linearization& linearization,
                                     const SimulationOptions& options, const BoundaryScanOptions& scan) {
  const double edge = 100.0 * options.bounds.radius_fraction - 0.5;
  const double low = scan.low_percent.value_or(-edge), high = scan.high_percent.value_or(edge);
  if (!(std::isfinite(low) && std::isfinite(high) && low < high) || !(scan.grid_step_percent > 0.0) ||
      !(scan.precision_percent > 0.0) || !std::isfinite(scan.grid_step_percent)) {
    throw std::invalid_argument(fmt::format("boundary scan: need low < high, a grid step > 0 and a precision > 0 (got "
                                            "low {}, high {}, step {}, precision {})",
                                            low, high, scan.grid_step_percent, scan.precision_percent));
  }
  const double limit = 100.0 * options.bounds.radius_fraction;
  if (!(std::abs(low) < limit && std::abs(high) < limit)) {
    throw std::invalid_argument(fmt::format("boundary scan: the range [{}, {}] % must lie strictly inside the "
                                            "divergence bound ±{} % of r0 (collision inward, escape outward)",
                                            low, high, limit));
  }
  if (options.initial.values(model::kR) != 0.0) {
    throw std::invalid_argument("boundary scan: the scan sets Δr itself; give the other initial deviations only");
  }
  const auto start = std::chrono::steady_clock::now();
  BoundaryScan out;
  out.low_percent = low;
  out.high_percent = high;
  out.grid_step_percent = scan.grid_step_percent;
  out.precision_percent = scan.precision_percent;
  const double r0 = loop.trim().radius_m;

  SimulationOptions o = options;
  o.linear = false;
  std::map<double, BoundaryTrial> trials;
  auto trial = [&](double percent) -> const BoundaryTrial& {
    if (auto it = trials.find(percent); it != trials.end()) return it->second;
    o.initial = options.initial;
    o.initial.values(model::kR) = percent / 100.0 * r0;
    const SimulationResult r = simulate_closed_loop(loop, linearization, o);
    BoundaryTrial t;
    t.offset_percent = percent;
    t.verdict = r.outcome.verdict;
    t.first_failing_dof = r.outcome.first_failing_dof;
    t.diverged_at_s = r.outcome.diverged_at_s;
    if (r.final_equilibrium && !r.final_equilibrium->stable) t.unstable_mode_dofs = unstable_dofs(*r.final_equilibrium);
    t.final_wheel_momenta_Nms = r.final_wheel_momenta_Nms;
    t.solver_message = r.outcome.solver_message;
    t.steps = r.statistics.steps;
    return trials.emplace(percent, t).first->second;
  };

  // The grid: both ends and every multiple k · step in between (integer k: no drift, 0 exactly when in range).
  std::vector<double> grid = {low};
  for (auto k = static_cast<long>(std::ceil(low / scan.grid_step_percent));; ++k) {
    const double p = static_cast<double>(k) * scan.grid_step_percent;
    if (!(p < high)) break;
    if (p > low) grid.push_back(p);
  }
  grid.push_back(high);
  for (double p : grid) trial(p);

  // Bisect every change of verdict class between neighbours; a third class at the midpoint splits the bracket in two.
  struct Bracket {
    double lo, hi;
  };
  std::vector<Bracket> open;
  for (std::size_t i = 0; i + 1 < grid.size(); ++i) {
    if (trial(grid[i]).verdict_class() != trial(grid[i + 1]).verdict_class()) open.push_back({grid[i], grid[i + 1]});
  }
  while (!open.empty()) {
    const Bracket b = open.back();
    open.pop_back();
    const VerdictClass lo = trial(b.lo).verdict_class(), hi = trial(b.hi).verdict_class();
    const double mid = 0.5 * (b.lo + b.hi);
    if (b.hi - b.lo <= scan.precision_percent || !(mid > b.lo && mid < b.hi)) {
      out.transitions.push_back({b.lo, b.hi, lo, hi});
      continue;
    }
    const VerdictClass m = trial(mid).verdict_class();
    if (m != lo) open.push_back({b.lo, mid});
    if (m != hi) open.push_back({mid, b.hi});
  }
  std::sort(out.transitions.begin(), out.transitions.end(),
            [](const auto& a, const auto& b) { return a.below_percent < b.below_percent; });

  for (const auto& [percent, t] : trials) {
    out.trials.push_back(t);
    if (t.verdict_class() == VerdictClass::kUnresolved) ++out.unresolved;
  }
  out.nothing_fails = std::none_of(out.trials.begin(), out.trials.end(),
                                   [](const BoundaryTrial& t) { return t.verdict_class() == VerdictClass::kFail; });

  // The critical offset: the first failing trial at or above 0, bracketed by the trial just below it, which must be
  // at or above 0 too (and so not failing); a failure at 0 itself is a critical offset of 0.
  for (std::size_t i = 0; i < out.trials.size(); ++i) {
    const BoundaryTrial& t = out.trials[i];
    if (t.offset_percent < 0.0 || t.verdict_class() != VerdictClass::kFail) continue;
    out.critical_failure = t;
    const bool below_outward = i > 0 && out.trials[i - 1].offset_percent >= 0.0;
    if (t.offset_percent == 0.0) {
      out.critical_offset_percent = 0.0;
      out.critical_bracket = BoundaryTransition{i > 0 ? out.trials[i - 1].offset_percent : 0.0, 0.0,
                                                i > 0 ? out.trials[i - 1].verdict_class() : VerdictClass::kFail,
                                                VerdictClass::kFail};
    } else if (below_outward) {
      out.critical_bracket =
          BoundaryTransition{out.trials[i - 1].offset_percent, t.offset_percent, out.trials[i - 1].verdict_class(),
                             VerdictClass::kFail};
      out.critical_offset_percent = out.critical_bracket->at_percent();
    } else {
      out.fails_at_low_end = true;  // the range starts above 0 and the loop already fails there
    }
    break;
  }

  out.prediction = predict_stable_offsets(loop, linearization, low, high, std::min(0.01, scan.precision_percent));
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace emff::sim
