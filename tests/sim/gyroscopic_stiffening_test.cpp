// Gyroscopic stiffening, the paper's subject: after an out-of-plane tilt, RW-3's stored momentum makes the attitude
// nutate at h/J' (≈ 4.22 rad/s at Table 2) instead of swinging at the orbital rates (≈ 0.06 rad/s). The frequency
// measured in the nonlinear response must be the linearization's, with and without the stored momentum.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <complex>
#include <numbers>

#include "emff/sim/closed_loop_run.hpp"
#include "emff/sim/pair_plant.hpp"
#include "support/paper_design.hpp"

namespace emff::sim {
namespace {

/// |Σ w_k (x_k − x̄) e^{−iωt_k}| with a Hann window w over uniformly spaced samples: the windowed spectrum at ω.
double spectrum(const std::vector<double>& t, const Eigen::VectorXd& x, double omega) {
  const double mean = x.mean(), span = t.back() - t.front();
  std::complex<double> sum = 0.0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double w = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * (t[k] - t.front()) / span);
    sum += w * (x(static_cast<Eigen::Index>(k)) - mean) * std::exp(std::complex<double>(0.0, -omega * t[k]));
  }
  return std::abs(sum);
}

/// The frequency of the spectrum's largest peak in [lo, hi]: a fine scan, then golden-section refinement.
double dominant_frequency(const std::vector<double>& t, const Eigen::VectorXd& x, double lo, double hi) {
  double best = lo, best_value = -1.0;
  constexpr int kScan = 1000;  // far finer than the Hann window's main lobe (4π / span)
  for (int i = 0; i <= kScan; ++i) {
    const double omega = lo + (hi - lo) * i / kScan;
    if (const double v = spectrum(t, x, omega); v > best_value) best_value = v, best = omega;
  }
  double a = best - (hi - lo) / kScan, b = best + (hi - lo) / kScan;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  for (int i = 0; i < 60; ++i) {
    const double c = b - g * (b - a), d = a + g * (b - a);
    if (spectrum(t, x, c) > spectrum(t, x, d)) {
      b = d;  // the maximum lies in [a, d]
    } else {
      a = c;  // in [c, b]
    }
  }
  return 0.5 * (a + b);
}

struct TiltResponse {
  std::vector<double> t;
  Eigen::VectorXd alpha1;
  Eigen::VectorXd linear_frequencies;  ///< |Im λ| of the open-loop linearization (Eqs. 66-67) [rad/s]
  /// The linearization's frequency nearest to ω.
  [[nodiscard]] double nearest(double omega) const {
    Eigen::Index i = 0;
    (linear_frequencies.array() - omega).abs().minCoeff(&i);
    return linear_frequencies(i);
  }
};

/// The open loop (u = u0, no feedback) after a 1 mrad roll of A, sampled every `dt` over `horizon`.
TiltResponse tilt(bool stores_momentum, double horizon, double dt) {
  model::TwoCraftParameters p = test_support::paper_table2();
  p.wheel_stores_momentum = stores_momentum;
  const test_support::PaperDesign design("reasonable", p);
  const PairPlant open(design.model, design.lin, PairClosedLoop::Gain::Zero());
  RunOptions o;
  o.start = open.start({{"alpha1", 1e-3}});
  o.perturbation.size = 0.0;
  o.horizon_s = horizon;
  o.initial_output_until_s = 0.0;
  o.output_interval_s = dt;
  o.linear = false;
  o.integrator.relative_tolerance = 1e-11;
  const RunResult r = run_closed_loop(open, o);
  EXPECT_EQ(r.times_s.back(), horizon);
  return {r.times_s, r.deviation.row(model::kAlpha1).transpose(),
          Eigen::EigenSolver<Eigen::MatrixXd>(design.lin.A, false).eigenvalues().imag().cwiseAbs()};
}

TEST(GyroscopicStiffening, TiltedStartNutatesAtTheLinearizationsFrequency) {
  // Stored momentum: the symmetric and antisymmetric nutation pairs (4.22296 and 4.22267 rad/s at Table 2) beat with
  // a period of ~6 h, so over 200 s they are one line; the measured peak must sit on them to 1e-4.
  const TiltResponse stiff = tilt(true, 200.0, 0.05);
  const double measured = dominant_frequency(stiff.t, stiff.alpha1, 1.0, 8.0);
  EXPECT_NEAR(measured, stiff.nearest(measured), 1e-4 * measured);
  EXPECT_EQ(stiff.nearest(measured), stiff.linear_frequencies.maxCoeff());  // the fastest mode: the nutation
  EXPECT_GT(measured, 4.0);  // h / J' ≈ 29.9 / 7.08: the stiffening itself
  // The tilt stays small: the stored momentum holds the attitude (gyroscopic rigidity).
  EXPECT_LT(stiff.alpha1.cwiseAbs().maxCoeff(), 1.5e-3);
}

TEST(GyroscopicStiffening, WithoutStoredMomentumTheRollSwingsAtAnOrbitalRate) {
  // RW-3 lumped into the body: nothing spins fast. A roll about the line of centres meets no magnetic stiffness,
  // so it turns with the slowest out-of-plane mode (≈ 5.7e-4 rad/s, a period of 3 h): α1 = 1 mrad · cos ωt, whose
  // zeros 2.8 h apart give ω. Seven thousand times slower than the stiffened nutation, and no trace of it.
  const TiltResponse soft = tilt(false, 9000.0, 5.0);
  std::vector<double> zeros;
  for (Eigen::Index k = 1; k < soft.alpha1.size(); ++k) {
    const double a = soft.alpha1(k - 1), b = soft.alpha1(k);
    if (a * b < 0) zeros.push_back(soft.t[static_cast<std::size_t>(k - 1)] + 5.0 * a / (a - b));
  }
  ASSERT_EQ(zeros.size(), 2u);
  const double measured = std::numbers::pi / (zeros[1] - zeros[0]);
  EXPECT_NEAR(measured, soft.nearest(measured), 0.01 * measured);
  EXPECT_LT(soft.linear_frequencies.maxCoeff(), 0.1);  // no fast mode at all without the stored momentum
  const TiltResponse stiff = tilt(true, 20.0, 0.05);
  EXPECT_GT(stiff.linear_frequencies.maxCoeff() / measured, 5000.0);
}

}  // namespace
}  // namespace emff::sim
