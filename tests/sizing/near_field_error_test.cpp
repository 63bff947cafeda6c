// The far field's error against the exact coils (sizing/near_field_error.hpp): for the trim's axial arrangement it is
// the coaxial loops' closed form against the dipole law, whose crossings mpmath finds independently (30 digits):
// 1 % at d/R = 22.2626, 10 % at 6.75343, 50 % at 2.34877; and far away it falls as 5 (R/d)² (docs/near-field.md).
#include "emff/sizing/near_field_error.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace emff::sizing {
namespace {

TEST(NearFieldError, AxialCrossingsAreTheCoaxialClosedFormsOnes) {
  EXPECT_NEAR(separation_for_far_field_error(CoilArrangement::kAxial, 0.01), 22.2626022799, 1e-4);
  EXPECT_NEAR(separation_for_far_field_error(CoilArrangement::kAxial, 0.10), 6.75342779764, 1e-4);
  EXPECT_NEAR(separation_for_far_field_error(CoilArrangement::kAxial, 0.50), 2.34877209146, 1e-4);
}

TEST(NearFieldError, FarAwayTheAxialErrorIsFiveTimesTheSquareOfRadiusOverDistance) {
  const auto errors = far_field_errors(CoilArrangement::kAxial, {100.0, 200.0});
  for (const auto& e : errors) {
    EXPECT_NEAR(e.force_error * e.separation_over_radius * e.separation_over_radius, 5.0, 0.01);
    EXPECT_LT(e.torque_error, 1e-12);  // no torque in either model by symmetry
    EXPECT_LT(e.quadrature_error, 1e-10);
  }
}

TEST(NearFieldError, TheWorstOrientationErrsMoreAndEveryErrorFallsAtOrderTwo) {
  const auto axial = far_field_errors(CoilArrangement::kAxial, {20.0, 40.0});
  const auto worst = far_field_errors(CoilArrangement::kWorstOfSampled, {20.0, 40.0});
  const auto side = far_field_errors(CoilArrangement::kEquatorial, {20.0, 40.0});
  EXPECT_GE(worst[0].force_error, side[0].force_error * 0.99);
  for (const auto* curve : {&axial, &worst, &side}) {
    EXPECT_NEAR(std::log2((*curve)[0].force_error / (*curve)[1].force_error), 2.0, 0.05);
  }
  EXPECT_GT(worst[0].torque_error, 0.0);
  EXPECT_THROW(far_field_errors(CoilArrangement::kAxial, {1.9}), std::invalid_argument);
  EXPECT_THROW(separation_for_far_field_error(CoilArrangement::kAxial, 1.5), std::invalid_argument);
}

}  // namespace
}  // namespace emff::sizing
