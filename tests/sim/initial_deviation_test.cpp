// Initial deviations and the seeded perturbation: names round-trip, the state map is the trim plus the deviation,
// and the perturbation is reproducible bit for bit from its seed, bounded by its size, and off at size 0.
#include "emff/sim/initial_deviation.hpp"

#include <gtest/gtest.h>

#include <random>

#include "emff/linear/physical_scales.hpp"
#include "emff/sim/pair_plant.hpp"
#include "support/paper_design.hpp"
#include "support/parameter_sets.hpp"

namespace emff::sim {
namespace {

TEST(InitialDeviation, NamesAndUnitsFollowThePapersStateOrder) {
  const auto& names = initial_deviation_names();
  for (int i = 0; i < linear::kPaperStates; ++i) {
    EXPECT_EQ(std::string(names[static_cast<std::size_t>(i)]), linear::paper_state_name(i));
  }
  EXPECT_EQ(names[kWheelRateA], "delta3_dot");
  EXPECT_EQ(names[kWheelRateB], "epsilon3_dot");
  for (int i = 0; i < kInitialDeviations; ++i) {
    EXPECT_EQ(initial_deviation_index(names[static_cast<std::size_t>(i)]), i);
  }
  EXPECT_FALSE(initial_deviation_index("gamma").has_value());
  EXPECT_EQ(initial_deviation_unit(model::kR), "m");
  EXPECT_EQ(initial_deviation_unit(linear::kPaperDofs + model::kR), "m/s");
  EXPECT_EQ(initial_deviation_unit(model::kAlpha2), "rad");
  EXPECT_EQ(initial_deviation_unit(kWheelRateB), "rad/s");
}

TEST(InitialDeviation, StateIsTheTrimPlusTheDeviationAndBack) {
  const model::SteadySpin trim = model::steady_spin(test_support::paper_table2());
  InitialDeviation d;
  for (int i = 0; i < kInitialDeviations; ++i) d.values(i) = 1e-3 * (i + 1);
  const model::StateVector<double> x = initial_state(trim, d);
  EXPECT_EQ(x(model::kR), trim.radius_m + d.values(model::kR));
  EXPECT_EQ(x(model::kNumCoordinates + model::kEpsilon3), trim.wheel_rate_rad_s + d.values(kWheelRateB));
  EXPECT_EQ(x(model::kDelta3), 0.0);  // the wheel angles never enter (axisymmetric wheels)
  const InitialDeviation back = deviation_of(trim, 0.0, x);
  // Exact but for the rounding of trim + deviation − trim on the largest entry (the ~300 rad/s wheel rates).
  EXPECT_LT((back.values - d.values).cwiseAbs().maxCoeff(), 1e-13);
}

TEST(InitialDeviation, SeededPerturbationIsReproducibleBoundedAndOffAtZero) {
  // std::mt19937_64 is specified bit for bit: its 10000th output from the default seed is fixed by the standard
  // ([rand.predef]), so the same seed gives the same perturbation with any conforming library.
  std::mt19937_64 engine;
  engine.discard(9999);
  EXPECT_EQ(engine(), 9981545732273789042ull);

  const test_support::PaperDesign f;
  const PairPlant plant(f.model, f.lin, f.gain);
  const auto scale = initial_deviation_scales(plant.trim());
  const Eigen::VectorXd a = plant.perturbation({1e-6, 7});
  EXPECT_EQ(a, plant.perturbation({1e-6, 7}));
  EXPECT_NE(a, plant.perturbation({1e-6, 8}));
  EXPECT_LE((a.cwiseQuotient(scale)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_GT((a.cwiseQuotient(scale)).cwiseAbs().minCoeff(), 0.0);  // every state is perturbed
  // Size only scales it: the direction comes from the seed alone.
  const Eigen::VectorXd b = plant.perturbation({1e-8, 7});
  EXPECT_LT((b * 100.0 - a).cwiseAbs().maxCoeff(), 1e-12 * a.cwiseAbs().maxCoeff());
  EXPECT_EQ(plant.perturbation({0.0, 7}), Eigen::VectorXd::Zero(kInitialDeviations));
  EXPECT_NO_THROW((void)plant.perturbation({kMaxPerturbationSize, 7}));
  EXPECT_THROW((void)plant.perturbation({2 * kMaxPerturbationSize, 7}), std::invalid_argument);
  EXPECT_THROW((void)plant.perturbation({std::nan(""), 7}), std::invalid_argument);
  // The draws are the same numbers std::mt19937_64 gives, top 53 bits mapped to [-1, 1).
  std::mt19937_64 reference(7);
  const Eigen::VectorXd u = seeded_unit_draws(7, 3);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(u(i), 2.0 * (static_cast<double>(reference() >> 11) * 0x1.0p-53) - 1.0);
}

}  // namespace
}  // namespace emff::sim
