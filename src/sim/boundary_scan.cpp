#include "emff/sim/boundary_scan.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <stdexcept>

namespace emff::sim {
namespace {

[[noreturn]] void bad(const std::string& what) { throw std::invalid_argument("boundary scan: " + what); }

/// The family's start at 100 %, less its fixed part.
Eigen::VectorXd full_step(const ClosedLoopPlant& plant, const BoundaryScanOptions& scan) {
  return scan.direction == ScanDirection::kExpansion ? plant.expansion(100.0) : scan.start;
}

void check_family(const ClosedLoopPlant& plant, const BoundaryScanOptions& scan) {
  const int n = plant.start_size();
  if (scan.direction == ScanDirection::kExpansion) {
    if (scan.start.size() == 0) return;
    if (scan.start.size() != n || !scan.start.allFinite()) {
      bad(fmt::format("the fixed part of an expansion scan needs {} finite start coordinates (got {})", n,
                      scan.start.size()));
    }
    const Eigen::VectorXd moved = plant.expansion(1.0);
    for (int i = 0; i < n; ++i) {
      if (moved(i) != 0.0 && scan.start(i) != 0.0) {
        bad(fmt::format("the scan sets {} itself; give the other start coordinates only", plant.start_names()[i]));
      }
    }
    return;
  }
  if (scan.start.size() != n || !scan.start.allFinite()) {
    bad(fmt::format("a scaled-start scan needs a finite start of {} coordinates (got {})", n, scan.start.size()));
  }
  if (scan.start.isZero(0.0)) bad("a scaled-start scan needs a start that is not zero");
}

BoundaryTrial trial_of(double percent, const RunResult& r) {
  BoundaryTrial t;
  static_cast<RunSummary&>(t) = summarize(r);
  t.offset_percent = percent;
  return t;
}

}  // namespace

const char* to_string(ScanDirection direction) {
  return direction == ScanDirection::kExpansion ? "expansion" : "start";
}

const BoundaryTrial* failing_trial(const BoundaryScan& scan, const BoundaryTransition& transition) {
  const double at = transition.below == VerdictClass::kFail   ? transition.below_percent
                    : transition.above == VerdictClass::kFail ? transition.above_percent
                                                              : std::numeric_limits<double>::quiet_NaN();
  for (const BoundaryTrial& t : scan.trials) {
    if (t.offset_percent == at) return &t;
  }
  return nullptr;
}

Eigen::VectorXd boundary_start(const ClosedLoopPlant& plant, const BoundaryScanOptions& scan, double percent) {
  if (scan.direction == ScanDirection::kScaledStart) return percent * (scan.start / 100.0);
  Eigen::VectorXd start = plant.expansion(percent);
  if (scan.start.size()) start += scan.start;
  return start;
}

BoundaryScan scan_boundary(const ClosedLoopPlant& plant, const RunOptions& options, const BoundaryScanOptions& scan) {
  if (options.start.size() != 0) bad("the scan sets the start; leave the run options' start empty");
  check_family(plant, scan);
  const std::vector<DivergenceBound> bounds = plant.divergence_bounds(options.bounds);
  const BoundReach reach =
      bound_reach(plant, bounds, scan.direction == ScanDirection::kExpansion ? scan.start : Eigen::VectorXd(),
                  full_step(plant, scan));
  if (!std::isfinite(reach.positive) || !std::isfinite(reach.negative)) {
    bad("the family moves nothing the divergence bounds see (only the centre of mass, or nothing at all)");
  }
  const double up = 100.0 * reach.positive, down = 100.0 * reach.negative;
  const VerdictScanRange range{scan.low_percent.value_or(-(down - 0.5)), scan.high_percent.value_or(up - 0.5),
                               scan.grid_step_percent, scan.precision_percent};
  check_scan_range(range);
  if (!(range.low_percent > -down && range.high_percent < up)) {
    bad(fmt::format(
        "the range [{}, {}] % must lie strictly inside [{:.6g}, {:.6g}] %, where the {} family meets the divergence "
        "bounds ({} inward, {} outward)",
        range.low_percent, range.high_percent, -down, up, to_string(scan.direction), reach.negative_bound,
        reach.positive_bound));
  }

  const auto started = std::chrono::steady_clock::now();
  std::mutex trials_mutex;  // the trials may run on several threads (scan.run_tasks)
  std::map<double, BoundaryTrial> trials;
  const VerdictScan found = scan_verdicts(
      range,
      [&](double percent) {
        RunOptions o = options;
        o.linear = false;
        o.start = boundary_start(plant, scan, percent);
        const BoundaryTrial t = trial_of(percent, run_closed_loop(plant, o));
        const std::lock_guard lock(trials_mutex);
        return trials.emplace(percent, t).first->second.verdict_class();
      },
      scan.run_tasks);

  BoundaryScan out;
  out.direction = scan.direction;
  copy_verdict_scan(range, found, trials, out);
  out.reach_percent = up;
  out.reach_bound = reach.positive_bound;
  out.prediction = predict_stable_offsets(plant, scan, range.low_percent, range.high_percent,
                                          std::min(0.01, scan.precision_percent));
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  return out;
}

std::optional<StableOffsetPrediction> predict_stable_offsets(const ClosedLoopPlant& plant,
                                                             const BoundaryScanOptions& scan, double low_percent,
                                                             double high_percent, double precision_percent) {
  if (!(low_percent < high_percent) || !std::isfinite(low_percent) || !std::isfinite(high_percent) ||
      !(precision_percent > 0.0)) {
    throw std::invalid_argument(
        fmt::format("predict_stable_offsets: need low < high and precision > 0 (got low {}, high {}, precision {})",
                    low_percent, high_percent, precision_percent));
  }
  if (!plant.predicted_equilibrium(boundary_start(plant, scan, low_percent))) return std::nullopt;
  auto equilibrium = [&](double percent) {
    return plant.predicted_equilibrium(boundary_start(plant, scan, percent))->equilibrium;
  };
  StableOffsetPrediction out;
  out.low_percent = low_percent;
  out.high_percent = high_percent;
  out.precision_percent = precision_percent;
  // A 0.5 % grid (the wheel momentum is a quadratic in the offset, smooth), then bisection of every change.
  const int cells = std::max(1, static_cast<int>(std::ceil((high_percent - low_percent) / 0.5)));
  std::vector<double> grid;
  std::vector<bool> stable;
  for (int i = 0; i <= cells; ++i) {
    grid.push_back(low_percent + (high_percent - low_percent) * i / cells);
    stable.push_back(equilibrium(grid.back()).stable);
  }
  double interval_start = grid.front();  // meaningful while stable[i] holds
  for (int i = 0; i < cells; ++i) {
    if (stable[i] == stable[i + 1]) continue;
    double lo = grid[i], hi = grid[i + 1];
    while (hi - lo > precision_percent) {
      const double mid = 0.5 * (lo + hi);
      (equilibrium(mid).stable == stable[i] ? lo : hi) = mid;
    }
    const double at = 0.5 * (lo + hi);
    out.transitions_percent.push_back(at);
    if (stable[i]) {
      out.stable.push_back({interval_start, at});
    } else {
      interval_start = at;
    }
  }
  if (stable.back()) out.stable.push_back({interval_start, grid.back()});
  // The smallest outward offset that is not stable: the start of the outward range itself, or the end of the stable
  // interval that holds it.
  const double from = std::max(0.0, low_percent);
  if (from <= high_percent) {
    if (!equilibrium(from).stable) {
      out.first_unstable_outward_percent = from;
    } else {
      for (const auto& interval : out.stable) {
        if (interval.from_percent <= from && from <= interval.to_percent) {
          if (interval.to_percent < high_percent) out.first_unstable_outward_percent = interval.to_percent;
          break;
        }
      }
    }
  }
  if (out.first_unstable_outward_percent) {
    out.at_first_unstable = equilibrium(*out.first_unstable_outward_percent + 0.5 * precision_percent);
  }
  return out;
}

}  // namespace emff::sim
