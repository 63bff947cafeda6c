#pragma once
// Checks of an actuator's saturation record (sim::LimitUse) against the run's own samples, shared by the pair's and
// the formation's saturation tests: the time spent at the limit is integrated from the applied inputs (an
// independent reading of what the step monitor counted), the applied input never passes the limit, and a
// saturated actuator's demand did.
#include <gtest/gtest.h>

#include <cmath>

#include "emff/sim/closed_loop_run.hpp"

namespace emff::test {

/// The time the applied input `row` sat at `limit`, by the trapezoid rule over the output samples.
inline double time_on_limit(const sim::RunResult& r, Eigen::Index row, double limit) {
  const auto at = [&](std::size_t j) {
    return std::abs(r.inputs(row, static_cast<Eigen::Index>(j))) >= limit * (1.0 - 1e-12) ? 1.0 : 0.0;
  };
  double on_limit = 0.0;
  for (std::size_t k = 1; k < r.times_s.size(); ++k)
    on_limit += 0.5 * (r.times_s[k] - r.times_s[k - 1]) * (at(k - 1) + at(k));
  return on_limit;
}

/// Checks `use` (the record of input `row`) against the run; returns whether the actuator saturated. The sampled
/// time at the limit agrees with the monitored one within `tolerance_s` (the sampling interval's reach).
inline bool expect_consistent_limit_use(const sim::RunResult& r, Eigen::Index row, const sim::LimitUse& use,
                                        double tolerance_s = 1.0) {
  EXPECT_NEAR(use.time_beyond_s, time_on_limit(r, row, use.limit), tolerance_s) << use.actuator;
  EXPECT_LE(r.peaks.inputs[static_cast<std::size_t>(row)].value, use.limit * (1.0 + 1e-12))
      << use.actuator;  // applied: never beyond
  if (use.time_beyond_s <= 0.0) return false;
  EXPECT_GT(use.peak_demand.value, use.limit) << use.actuator;
  EXPECT_TRUE(use.first_beyond_s.has_value()) << use.actuator;
  return true;
}

}  // namespace emff::test
