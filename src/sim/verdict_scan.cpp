#include "emff/sim/verdict_scan.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <vector>

namespace emff::sim {

void check_scan_range(const VerdictScanRange& range) {
  const double low = range.low_percent, high = range.high_percent, step = range.grid_step_percent;
  if (!(std::isfinite(low) && std::isfinite(high) && low < high) || !(step > 0.0) || !std::isfinite(step) ||
      !(range.precision_percent > 0.0)) {
    throw std::invalid_argument(
        fmt::format("boundary scan: need low < high, a grid step > 0 and a precision > 0 (got "
                    "low {}, high {}, step {}, precision {})",
                    low, high, step, range.precision_percent));
  }
}

VerdictScan scan_verdicts(const VerdictScanRange& range, const std::function<VerdictClass(double)>& classify_at,
                          const TaskRunner& run_tasks) {
  check_scan_range(range);
  const double low = range.low_percent, high = range.high_percent, step = range.grid_step_percent;
  std::map<double, VerdictClass> trials;
  // Runs the offsets not yet tried, as one batch; the map is only touched here, on the calling thread.
  auto run = [&](std::vector<double> offsets) {
    std::sort(offsets.begin(), offsets.end());
    offsets.erase(std::unique(offsets.begin(), offsets.end()), offsets.end());
    std::erase_if(offsets, [&](double p) { return trials.count(p) > 0; });
    if (offsets.empty()) return;
    std::vector<VerdictClass> classes(offsets.size(), VerdictClass::kUnresolved);
    auto task = [&](std::size_t k) { classes[k] = classify_at(offsets[k]); };
    if (run_tasks) {
      run_tasks(offsets.size(), task);
    } else {
      for (std::size_t k = 0; k < offsets.size(); ++k) task(k);
    }
    for (std::size_t k = 0; k < offsets.size(); ++k) trials.emplace(offsets[k], classes[k]);
  };

  // The grid: both ends and every multiple k · step in between (integer k: no drift, 0 exactly when in range).
  std::vector<double> grid = {low};
  for (auto k = static_cast<long>(std::ceil(low / step));; ++k) {
    const double p = static_cast<double>(k) * step;
    if (!(p < high)) break;
    if (p > low) grid.push_back(p);
  }
  grid.push_back(high);
  run(grid);

  // Bisect every change of verdict class between neighbours, all open brackets a round at a time; a third class at
  // the midpoint splits the bracket in two.
  VerdictScan out;
  struct Bracket {
    double lo, hi;
  };
  std::vector<Bracket> open;
  for (std::size_t i = 0; i + 1 < grid.size(); ++i) {
    if (trials.at(grid[i]) != trials.at(grid[i + 1])) open.push_back({grid[i], grid[i + 1]});
  }
  while (!open.empty()) {
    std::vector<Bracket> narrowing;
    std::vector<double> midpoints;
    for (const Bracket& b : open) {
      const double mid = 0.5 * (b.lo + b.hi);
      if (b.hi - b.lo <= range.precision_percent || !(mid > b.lo && mid < b.hi)) {
        out.transitions.push_back({b.lo, b.hi, trials.at(b.lo), trials.at(b.hi)});
      } else {
        narrowing.push_back(b);
        midpoints.push_back(mid);
      }
    }
    run(midpoints);
    open.clear();
    for (const Bracket& b : narrowing) {
      const double mid = 0.5 * (b.lo + b.hi);
      const VerdictClass m = trials.at(mid);
      if (m != trials.at(b.lo)) open.push_back({b.lo, mid});
      if (m != trials.at(b.hi)) open.push_back({mid, b.hi});
    }
  }
  std::sort(out.transitions.begin(), out.transitions.end(),
            [](const auto& a, const auto& b) { return a.below_percent < b.below_percent; });

  for (const auto& [percent, verdict_class] : trials) {
    out.offsets_percent.push_back(percent);
    out.classes.push_back(verdict_class);
    if (verdict_class == VerdictClass::kUnresolved) ++out.unresolved;
  }
  out.nothing_fails =
      std::none_of(out.classes.begin(), out.classes.end(), [](VerdictClass c) { return c == VerdictClass::kFail; });

  // The critical offset: the first failing trial at or above 0, bracketed by the trial just below it, which must be
  // at or above 0 too (and so not failing); a failure at 0 itself is a critical offset of 0.
  for (std::size_t i = 0; i < out.offsets_percent.size(); ++i) {
    const double p = out.offsets_percent[i];
    if (p < 0.0 || out.classes[i] != VerdictClass::kFail) continue;
    out.critical_failure = i;
    const bool below_outward = i > 0 && out.offsets_percent[i - 1] >= 0.0;
    if (p == 0.0) {
      out.critical_offset_percent = 0.0;
      out.critical_bracket = BoundaryTransition{i > 0 ? out.offsets_percent[i - 1] : 0.0, 0.0,
                                                i > 0 ? out.classes[i - 1] : VerdictClass::kFail, VerdictClass::kFail};
    } else if (below_outward) {
      out.critical_bracket = BoundaryTransition{out.offsets_percent[i - 1], p, out.classes[i - 1], VerdictClass::kFail};
      out.critical_offset_percent = out.critical_bracket->at_percent();
    } else {
      out.fails_at_low_end = true;  // the range starts above 0 and the loop already fails there
    }
    break;
  }
  return out;
}

}  // namespace emff::sim
