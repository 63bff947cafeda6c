// The output grid is bounded before anything is allocated : a tiny interval or a huge horizon
// used to overflow the count of outputs (a long), and the run stopped near t = 600 s while reporting its horizon.
#include "emff/sim/output_grid.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "emff/sim/run_options.hpp"

namespace emff::sim {
namespace {

RunOptions paper_options() {
  RunOptions o;
  o.horizon_s = 36000.0;
  o.output_interval_s = 20.0;
  return o;
}

TEST(OutputGrid, EndsExactlyAtTheHorizonItReports) {
  RunOptions o = paper_options();
  const std::vector<double> t = closed_loop_output_times(o);
  EXPECT_EQ(t.front(), 0.0);
  EXPECT_EQ(t.back(), o.horizon_s);
  // The defaults: 1 s spacing over [0, 600) (600 points), then 20 s spacing from 600 s to 36000 s (1771 points).
  ASSERT_EQ(o.initial_output_interval_s, 1.0);
  ASSERT_EQ(o.initial_output_until_s, 600.0);
  EXPECT_EQ(t.size(), 600u + 1771u);
}

TEST(OutputGrid, ATinyIntervalIsRefusedNamingTheLimit) {
  RunOptions o = paper_options();
  o.output_interval_s = 1e-20;  // 3.6e24 points: more than a long holds
  try {
    (void)closed_loop_output_times(o);
    FAIL() << "a grid of 3.6e24 points was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("at most 100000"), std::string::npos) << e.what();
  }
}

TEST(OutputGrid, AHugeHorizonIsRefusedAndTheLastAcceptedGridReachesIt) {
  RunOptions o = paper_options();
  o.horizon_s = 1e21;
  EXPECT_THROW((void)closed_loop_output_times(o), std::invalid_argument);
  // Just inside the limit the grid still ends at the horizon.
  o.initial_output_interval_s = 0.0;
  o.horizon_s = 20.0 * static_cast<double>(kMaxOutputTimes - 1);
  const std::vector<double> t = closed_loop_output_times(o);
  EXPECT_EQ(static_cast<long>(t.size()), kMaxOutputTimes);
  EXPECT_EQ(t.back(), o.horizon_s);
  o.horizon_s += 20.0;
  EXPECT_THROW((void)closed_loop_output_times(o), std::invalid_argument);
}

TEST(OutputGrid, NonFiniteCountsAreRefused) {
  EXPECT_THROW(require_output_count(NAN, "nan"), std::invalid_argument);
  EXPECT_THROW(require_output_count(INFINITY, "inf"), std::invalid_argument);
  EXPECT_NO_THROW(require_output_count(static_cast<double>(kMaxOutputTimes), "the limit"));
}

}  // namespace
}  // namespace emff::sim
