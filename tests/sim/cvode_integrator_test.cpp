#include "emff/sim/cvode_integrator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using Eigen::MatrixXd;
using Eigen::Ref;
using Eigen::VectorXd;
using emff::sim::CvodeIntegrator;
using emff::sim::integrate;
using emff::sim::IntegrationError;
using emff::sim::IntegrationResult;
using emff::sim::IntegrationStatus;
using emff::sim::IntegratorOptions;
using emff::sim::JacobianSource;
using emff::sim::Method;
using emff::sim::NonlinearSolver;
using emff::sim::OdeSystem;
using emff::sim::RootAction;
using emff::sim::throw_if_failed;

// --- Tolerances -------------------------------------------------------------------------------------------------
// Solver settings for the closed-form checks: rtol 1e-10 with atol 1e-14 on O(1) solutions.
constexpr double kTightRtol = 1e-10;
constexpr double kTightAtol = 1e-14;
// CVODE controls the local error per step; the global error over a few dozen time constants/periods at rtol 1e-10
// stays within ~100·rtol (tolerance proportionality holds only roughly, hence the factor).
constexpr double kTightGlobalError = 1e-8;
// BDF damps oscillations slightly at every step (its stability region leaves the imaginary axis above order 2), so
// the relative energy error grows about linearly in time: ≈ 1.6e-8 after 3 periods at rtol 1e-10; bound 1e-7.
constexpr double kEnergyDrift = 1e-7;
// Root time error = height error / fall speed: at rtol 1e-10 on h0 = 10 m the height error is ≲ 100·rtol·h0 = 1e-7 m,
// at |v| ≈ 14 m/s ⇒ ≲ 1e-8 s (CVODE's own root location tolerance, 100·uround·(|t| + |h|), is far smaller).
constexpr double kRootTimeTolerance = 1e-8;
// Robertson against the 10–16-digit references: |yᵢ − refᵢ| ≤ factor·(rtol·|refᵢ| + atolᵢ), CVODE's own error
// weight scaled by a global-error factor of 100 (SUNDIALS' cvRoberts_dns check uses the same weight with 10·atol).
constexpr double kGlobalErrorFactor = 100.0;
// y1 + y2 + y3 is a linear invariant (the RHS components sum to zero, and so do the exact Jacobian's columns): BDF
// with Newton preserves it up to rounding, a few ulps per step over ~4e3 steps.
constexpr double kInvariantTolerance = 1e-11;
// Exact and difference-quotient Jacobians change only the Newton iteration, not the error control: the answers agree
// to the integration tolerance (rtol 1e-8 here), with a factor 100 for accumulation.
constexpr double kJacobianAgreement = 1e-6;
// Adams with fixed-point iteration is stability limited on Robertson: with the fast eigenvalue λ ≈ −1e4, |hλ| = O(1)
// forces h ≲ 1e-3 over 40 s, i.e. ≳ 1e4 steps, versus a few hundred for BDF. Ask for a ratio > 100 (measured ≈ 600).
constexpr double kAdamsOverBdfStepRatio = 100.0;
// At rtol 1e-6 (the default, and the Adams/BDF comparison) the global error stays ≲ 100·rtol, even on ẋ = x², whose
// ∂f/∂x = 2x amplifies errors (measured 2e-5 at t = 0.5 there; Robertson at t = 40: 2e-6).
constexpr double kLooseGlobalError = 1e-4;
// Tightening rtol from 1e-4 to 1e-8 shrinks the global error by ~1e4 in principle; ask for > 100.
constexpr double kConvergenceGain = 100.0;

std::vector<double> linspace(double a, double b, int count) {
  std::vector<double> t(static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) t[static_cast<std::size_t>(i)] = a + (b - a) * i / (count - 1);
  return t;
}

IntegratorOptions tight(Method method = Method::kBdf) {
  IntegratorOptions o;
  o.method = method;
  o.relative_tolerance = kTightRtol;
  o.absolute_tolerance = VectorXd::Constant(1, kTightAtol);
  o.max_steps = 100000;
  return o;
}

// ẋ = −k x: x(t) = x0 e^{−k t}.
OdeSystem scalar_decay(double k) {
  OdeSystem s;
  s.size = 1;
  s.rhs = [k](double, Ref<const VectorXd> x, Ref<VectorXd> xdot) { xdot[0] = -k * x[0]; };
  s.jacobian = [k](double, Ref<const VectorXd>, Ref<MatrixXd> J) { J(0, 0) = -k; };
  return s;
}

// ẍ = −ω² x as [x, v]: x = cos ωt, v = −ω sin ωt from [1, 0]; energy (v² + ω²x²)/2 = ω²/2.
OdeSystem oscillator(double omega) {
  OdeSystem s;
  s.size = 2;
  s.rhs = [omega](double, Ref<const VectorXd> x, Ref<VectorXd> xdot) {
    xdot[0] = x[1];
    xdot[1] = -omega * omega * x[0];
  };
  s.jacobian = [omega](double, Ref<const VectorXd>, Ref<MatrixXd> J) {
    J(0, 1) = 1.0;
    J(1, 0) = -omega * omega;
  };
  return s;
}

// Robertson's chemical kinetics (SUNDIALS examples/cvode/serial/cvRoberts_dns.c; Hairer & Wanner II, Sec. IV.1):
// y1' = −0.04 y1 + 1e4 y2 y3, y2' = 0.04 y1 − 1e4 y2 y3 − 3e7 y2², y3' = 3e7 y2², y(0) = (1, 0, 0).
OdeSystem robertson() {
  OdeSystem s;
  s.size = 3;
  s.rhs = [](double, Ref<const VectorXd> y, Ref<VectorXd> yd) {
    yd[0] = -0.04 * y[0] + 1.0e4 * y[1] * y[2];
    yd[2] = 3.0e7 * y[1] * y[1];
    yd[1] = -yd[0] - yd[2];
  };
  s.jacobian = [](double, Ref<const VectorXd> y, Ref<MatrixXd> J) {
    J(0, 0) = -0.04;
    J(0, 1) = 1.0e4 * y[2];
    J(0, 2) = 1.0e4 * y[1];
    J(1, 0) = 0.04;
    J(1, 1) = -1.0e4 * y[2] - 6.0e7 * y[1];
    J(1, 2) = -1.0e4 * y[1];
    J(2, 1) = 6.0e7 * y[1];
  };
  return s;
}

VectorXd robertson_x0() { return (VectorXd(3) << 1.0, 0.0, 0.0).finished(); }

IntegratorOptions robertson_options(double rtol) {
  IntegratorOptions o;
  o.relative_tolerance = rtol;
  // cvRoberts_dns's atol ratios (1e-8, 1e-14, 1e-6 at rtol 1e-4), scaled with rtol: y2 is O(1e-5) and smaller.
  o.absolute_tolerance = (VectorXd(3) << 1e-4, 1e-10, 1e-4).finished() * rtol;
  o.max_steps = 100000;
  return o;
}

// Robertson reference values. t = 0.4, 4, 40: Hairer & Wanner's reference as tabulated in several independent test
// suites (y(40) = 0.7158270687, 9.185534764e-6, 0.2841637457); t = 1e11: the IVP Test Set (Mazzia & Magherini,
// Bari), problem ROBER. All re-checked for this test with SciPy's Radau (rtol 1e-13) and LSODA (rtol 1e-12), which
// agree with these to ≥ 10 digits.
struct RobertsonReference {
  double t;
  double y1, y2, y3;
};
constexpr RobertsonReference kRobertson[] = {
    {0.4, 0.9851721138609906, 3.386395378974907e-05, 0.014794022185220397},
    {4.0, 0.9055186785842563, 2.2404756875601894e-05, 0.09445891665887123},
    {40.0, 0.7158270687194086, 9.185534764557822e-06, 0.2841637457458318},
    {1e11, 0.2083340149701255e-07, 0.8333360770334713e-13, 0.9999999791665050},
};

double relative_error(double value, double reference) { return std::abs(value - reference) / std::abs(reference); }

// --- Closed forms -----------------------------------------------------------------------------------------------

TEST(CvodeIntegrator, ScalarDecayMatchesClosedFormWithBdfAndAdams) {
  const double k = 0.7, x0 = 2.0;
  const auto times = linspace(0.0, 10.0, 21);
  for (Method method : {Method::kBdf, Method::kAdams}) {
    const IntegrationResult r = integrate(scalar_decay(k), VectorXd::Constant(1, x0), times, tight(method));
    ASSERT_EQ(r.status, IntegrationStatus::kSuccess) << r.message;
    ASSERT_EQ(r.times, times);
    ASSERT_EQ(r.states.cols(), static_cast<Eigen::Index>(times.size()));
    for (std::size_t j = 0; j < times.size(); ++j) {
      const double exact = x0 * std::exp(-k * times[j]);
      EXPECT_LE(relative_error(r.states(0, static_cast<Eigen::Index>(j)), exact), kTightGlobalError)
          << "t = " << times[j];
    }
    EXPECT_EQ(r.final_time, times.back());
    EXPECT_GE(r.flag, 0) << r.flag_name;
    EXPECT_GT(r.statistics.steps, 0);
    EXPECT_GE(r.statistics.last_order, 1);
    EXPECT_GT(r.statistics.last_step, 0.0);
  }
}

TEST(CvodeIntegrator, HarmonicOscillatorMatchesClosedFormAndConservesEnergy) {
  const double omega = 2.0;
  const auto times = linspace(0.0, 10.0, 101);  // ≈ 3.2 periods
  const VectorXd x0 = (VectorXd(2) << 1.0, 0.0).finished();
  for (Method method : {Method::kBdf, Method::kAdams}) {
    const IntegrationResult r = integrate(oscillator(omega), x0, times, tight(method));
    ASSERT_EQ(r.status, IntegrationStatus::kSuccess) << r.message;
    const double energy0 = 0.5 * omega * omega;
    for (Eigen::Index j = 0; j < r.states.cols(); ++j) {
      const double t = r.times[static_cast<std::size_t>(j)];
      EXPECT_NEAR(r.states(0, j), std::cos(omega * t), kTightGlobalError) << "t = " << t;
      EXPECT_NEAR(r.states(1, j), -omega * std::sin(omega * t), omega * kTightGlobalError) << "t = " << t;
      const double energy = 0.5 * (r.states(1, j) * r.states(1, j) + omega * omega * r.states(0, j) * r.states(0, j));
      EXPECT_LE(std::abs(energy - energy0) / energy0, kEnergyDrift) << "t = " << t;
    }
  }
}

TEST(CvodeIntegrator, ErrorShrinksAsRelativeToleranceTightens) {
  // Global error at t = 10 against the closed form, for rtol = 1e-4, 1e-6, 1e-8 (atol = 1e-3·rtol).
  const double omega = 2.0;
  const VectorXd x0 = (VectorXd(2) << 1.0, 0.0).finished();
  std::vector<double> errors;
  for (double rtol : {1e-4, 1e-6, 1e-8}) {
    IntegratorOptions o;
    o.relative_tolerance = rtol;
    o.absolute_tolerance = VectorXd::Constant(1, 1e-3 * rtol);
    const IntegrationResult r = integrate(oscillator(omega), x0, {0.0, 10.0}, o);
    ASSERT_EQ(r.status, IntegrationStatus::kSuccess) << r.message;
    const VectorXd exact = (VectorXd(2) << std::cos(omega * 10.0), -omega * std::sin(omega * 10.0)).finished();
    errors.push_back((r.final_state - exact).norm());
  }
  EXPECT_GT(errors[0], errors[1]);
  EXPECT_GT(errors[1], errors[2]);
  EXPECT_GT(errors[0] / errors[2], kConvergenceGain) << "errors " << errors[0] << ", " << errors[2];
}

// --- Roots ------------------------------------------------------------------------------------------------------

// Free fall [h, v] with the root function g = h: the ground contact.
OdeSystem free_fall(double g) {
  OdeSystem s;
  s.size = 2;
  s.rhs = [g](double, Ref<const VectorXd> x, Ref<VectorXd> xdot) {
    xdot[0] = x[1];
    xdot[1] = -g;
  };
  s.root_count = 1;
  s.roots = [](double, Ref<const VectorXd> x, Ref<VectorXd> out) { out[0] = x[0]; };
  return s;
}

TEST(CvodeIntegrator, FreeFallStopsAtTheGroundContactTime) {
  // h(t) = h0 − g t²/2 reaches 0 at √(2 h0 / g), falling (direction −1), with v = −g t there.
  const double h0 = 10.0, g = 9.81;
  const OdeSystem s = free_fall(g);
  const IntegrationResult r = integrate(s, (VectorXd(2) << h0, 0.0).finished(), {0.0, 1.0, 2.0, 3.0}, tight());
  const double t_contact = std::sqrt(2.0 * h0 / g);
  ASSERT_EQ(r.status, IntegrationStatus::kRootFound) << r.message;
  EXPECT_EQ(r.flag_name, "CV_ROOT_RETURN");
  ASSERT_EQ(r.root_events.size(), 1u);
  EXPECT_NEAR(r.root_events[0].time, t_contact, kRootTimeTolerance);
  EXPECT_EQ(r.root_events[0].directions, std::vector<int>{-1});
  EXPECT_NEAR(r.root_events[0].state[0], 0.0, g * t_contact * kRootTimeTolerance);  // |h| ≲ |v|·δt
  EXPECT_NEAR(r.root_events[0].state[1], -g * t_contact, g * kRootTimeTolerance);
  // Only the output times before the root are recorded; the root is where integration stopped.
  EXPECT_EQ(r.times, (std::vector<double>{0.0, 1.0}));
  EXPECT_EQ(r.states.cols(), 2);
  EXPECT_EQ(r.final_time, r.root_events[0].time);
  EXPECT_TRUE(r.ok());
  EXPECT_GT(r.statistics.root_evaluations, 0);
}

TEST(CvodeIntegrator, ContinuingThroughRootsRecordsEveryCrossingWithItsDirection) {
  // x = cos t, v = −sin t; g = (x, v). Zeros of x at π/2 + jπ (directions −, +, −), of v at jπ (+, −, +).
  OdeSystem s = oscillator(1.0);
  s.root_count = 2;
  s.roots = [](double, Ref<const VectorXd> x, Ref<VectorXd> out) { out = x; };
  IntegratorOptions o = tight();
  o.root_action = RootAction::kContinue;
  const auto times = linspace(0.0, 10.0, 6);
  const IntegrationResult r = integrate(s, (VectorXd(2) << 1.0, 0.0).finished(), times, o);
  ASSERT_EQ(r.status, IntegrationStatus::kSuccess) << r.message;
  EXPECT_EQ(r.times, times);
  constexpr double pi = std::numbers::pi;
  struct Expected {
    double t;
    std::vector<int> directions;
  };
  const std::vector<Expected> expected = {{pi / 2, {-1, 0}}, {pi, {0, 1}},          {3 * pi / 2, {1, 0}},
                                          {2 * pi, {0, -1}}, {5 * pi / 2, {-1, 0}}, {3 * pi, {0, 1}}};
  ASSERT_EQ(r.root_events.size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_NEAR(r.root_events[i].time, expected[i].t, kTightGlobalError) << "root " << i;
    EXPECT_EQ(r.root_events[i].directions, expected[i].directions) << "root " << i;
  }
}

// --- Dense output and the step observer --------------------------------------------------------------------------

// The observer's steps: each [start, end] as seen, plus the solution at its midpoint.
struct ObservedSteps {
  std::vector<double> starts, ends;
  std::vector<VectorXd> midpoints;
};

OdeSystem observed(OdeSystem s, ObservedSteps& seen) {
  s.step_observer = [&seen, n = s.size](const emff::sim::DenseStep& step) {
    seen.starts.push_back(step.start());
    seen.ends.push_back(step.end());
    VectorXd x(n);
    step.state(0.5 * (step.start() + step.end()), x);
    seen.midpoints.push_back(x);
  };
  return s;
}

TEST(CvodeDenseOutput, StepsTileTheRunAndTheInterpolantMatchesTheClosedForm) {
  // x = cos ωt: between the steps' ends the dense output is as accurate as at the output times.
  const double omega = 2.0;
  ObservedSteps seen;
  const auto times = linspace(0.0, 10.0, 11);
  const IntegrationResult r =
      integrate(observed(oscillator(omega), seen), (VectorXd(2) << 1.0, 0.0).finished(), times, tight());
  ASSERT_EQ(r.status, IntegrationStatus::kSuccess) << r.message;
  ASSERT_EQ(static_cast<long>(seen.ends.size()), r.statistics.steps);  // one call per internal step
  EXPECT_EQ(seen.starts.front(), 0.0);
  EXPECT_EQ(seen.ends.back(), 10.0);
  for (std::size_t i = 0; i < seen.ends.size(); ++i) {
    EXPECT_LT(seen.starts[i], seen.ends[i]);
    if (i > 0) {
      EXPECT_EQ(seen.starts[i], seen.ends[i - 1]) << "gap or overlap at step " << i;
    }
    const double t = 0.5 * (seen.starts[i] + seen.ends[i]);
    EXPECT_NEAR(seen.midpoints[i][0], std::cos(omega * t), kTightGlobalError) << "t = " << t;
  }
}

TEST(CvodeDenseOutput, InternalStepsDoNotDependOnTheOutputTimes) {
  // Two output grids over the same interval: the same steps, bitwise, hence the same state at the shared end.
  ObservedSteps coarse, fine;
  const VectorXd x0 = (VectorXd(2) << 1.0, 0.0).finished();
  const IntegrationResult a = integrate(observed(oscillator(3.0), coarse), x0, {0.0, 7.0}, tight());
  const IntegrationResult b = integrate(observed(oscillator(3.0), fine), x0, linspace(0.0, 7.0, 701), tight());
  ASSERT_TRUE(a.ok() && b.ok()) << a.message << b.message;
  EXPECT_EQ(coarse.ends, fine.ends);
  EXPECT_EQ(a.final_state, b.final_state);
  EXPECT_EQ(a.statistics.steps, b.statistics.steps);
}

TEST(CvodeDenseOutput, FindsThePeakThatTheOutputSamplesMiss) {
  // x = sin t sampled at multiples of π reads 0 at every output time; the dense output sees the peak 1 at π/2.
  OdeSystem s = oscillator(1.0);
  double peak = 0.0;
  s.step_observer = [&peak](const emff::sim::DenseStep& step) {
    VectorXd x(2);
    for (int i = 0; i <= 8; ++i) {
      step.state(step.start() + (step.end() - step.start()) * i / 8.0, x);
      peak = std::max(peak, std::abs(x[0]));
    }
  };
  constexpr double pi = std::numbers::pi;
  const IntegrationResult r = integrate(s, (VectorXd(2) << 0.0, 1.0).finished(), {0.0, pi, 2 * pi, 3 * pi}, tight());
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_LT(r.states.row(0).cwiseAbs().maxCoeff(), 1e-7);
  // Nine samples per step: the largest miss is the curvature over an eighth of the step, far below 1e-6 here.
  EXPECT_NEAR(peak, 1.0, 1e-6);
}

TEST(CvodeDenseOutput, TheLastStepEndsAtTheRootAndTheObserverMayThrow) {
  const double h0 = 10.0, g = 9.81;
  const OdeSystem s = free_fall(g);
  ObservedSteps seen;
  const IntegrationResult r = integrate(observed(s, seen), (VectorXd(2) << h0, 0.0).finished(), {0.0, 3.0}, tight());
  ASSERT_EQ(r.status, IntegrationStatus::kRootFound) << r.message;
  EXPECT_EQ(seen.ends.back(), r.root_events[0].time);  // nothing past the root is observed
  // Asking the dense output for a time outside the step is refused, and the refusal reaches the caller intact.
  OdeSystem outside = s;
  outside.step_observer = [](const emff::sim::DenseStep& step) {
    VectorXd x(2);
    step.state(step.end() + 1.0, x);
  };
  EXPECT_THROW((void)integrate(outside, (VectorXd(2) << h0, 0.0).finished(), {0.0, 3.0}, tight()),
               std::invalid_argument);
}

// --- Robertson (stiff) ------------------------------------------------------------------------------------------

TEST(CvodeRobertson, BdfMatchesPublishedReferenceValues) {
  std::vector<double> times = {0.0};
  for (const auto& ref : kRobertson) times.push_back(ref.t);
  const IntegratorOptions o = robertson_options(1e-10);
  const IntegrationResult r = integrate(robertson(), robertson_x0(), times, o);
  ASSERT_EQ(r.status, IntegrationStatus::kSuccess) << r.message;
  const double rtol = o.relative_tolerance;
  const VectorXd& atol = o.absolute_tolerance;
  for (std::size_t i = 0; i < std::size(kRobertson); ++i) {
    const auto& ref = kRobertson[i];
    const auto j = static_cast<Eigen::Index>(i + 1);
    const double expected[3] = {ref.y1, ref.y2, ref.y3};
    for (Eigen::Index c = 0; c < 3; ++c) {
      const double bound = kGlobalErrorFactor * (rtol * std::abs(expected[c]) + atol[c]);
      EXPECT_LE(std::abs(r.states(c, j) - expected[c]), bound) << "y" << c + 1 << " at t = " << ref.t;
    }
    EXPECT_NEAR(r.states.col(j).sum(), 1.0, kInvariantTolerance) << "t = " << ref.t;
  }
  // BDF with Newton climbs to high order on the slow manifold; the Newton machinery was used.
  EXPECT_GE(r.statistics.last_order, 3);
  EXPECT_GT(r.statistics.jacobian_evaluations, 0);
  EXPECT_GT(r.statistics.linear_solver_setups, 0);
}

TEST(CvodeRobertson, AdamsNeedsFarMoreStepsThanBdf) {
  // Same tolerances, t ∈ [0, 40]: the fast eigenvalue (≈ −1e4) bounds the explicit-like Adams/fixed-point step.
  const std::vector<double> times = {0.0, 0.4, 4.0, 40.0};
  IntegratorOptions bdf = robertson_options(1e-6);
  IntegratorOptions adams = bdf;
  adams.method = Method::kAdams;  // kDefault → fixed-point iteration
  adams.max_steps = 1000000;
  const IntegrationResult rb = integrate(robertson(), robertson_x0(), times, bdf);
  const IntegrationResult ra = integrate(robertson(), robertson_x0(), times, adams);
  ASSERT_EQ(rb.status, IntegrationStatus::kSuccess) << rb.message;
  ASSERT_EQ(ra.status, IntegrationStatus::kSuccess) << ra.message;
  const double ratio = static_cast<double>(ra.statistics.steps) / static_cast<double>(rb.statistics.steps);
  EXPECT_GT(ratio, kAdamsOverBdfStepRatio) << "Adams " << ra.statistics.steps << " steps, BDF " << rb.statistics.steps;
  // Fixed-point iteration uses no Jacobian and no linear solver.
  EXPECT_EQ(ra.statistics.jacobian_evaluations, 0);
  EXPECT_EQ(ra.statistics.rhs_evaluations_for_jacobian, 0);
  // Both still land on the reference at t = 40 (loosely: rtol 1e-6).
  EXPECT_LE(relative_error(ra.final_state[0], kRobertson[2].y1), kLooseGlobalError);
  EXPECT_LE(relative_error(rb.final_state[0], kRobertson[2].y1), kLooseGlobalError);
}

TEST(CvodeRobertson, TooFewStepsIsReportedAsTooMuchWork) {
  IntegratorOptions adams = robertson_options(1e-6);
  adams.method = Method::kAdams;
  adams.max_steps = 50;
  const IntegrationResult r = integrate(robertson(), robertson_x0(), {0.0, 40.0}, adams);
  ASSERT_EQ(r.status, IntegrationStatus::kFailed);
  EXPECT_EQ(r.flag_name, "CV_TOO_MUCH_WORK");
  EXPECT_NE(r.message.find("max_steps = 50"), std::string::npos) << r.message;
  EXPECT_GT(r.final_time, 0.0);
  EXPECT_LT(r.final_time, 40.0);
  EXPECT_EQ(r.statistics.steps, 50);
  EXPECT_THROW(throw_if_failed(r), IntegrationError);
}

TEST(CvodeRobertson, ExactAndDifferenceQuotientJacobiansAgreeAndCountAsExpected) {
  const std::vector<double> times = {0.0, 0.4, 4.0, 40.0, 4e5};
  struct Counted {
    long rhs = 0, jacobian = 0;
  };
  auto run = [&](JacobianSource source, Counted& counts) {
    OdeSystem s = robertson();
    auto rhs = s.rhs;
    auto jac = s.jacobian;
    s.rhs = [rhs, &counts](double t, Ref<const VectorXd> x, Ref<VectorXd> xdot) {
      ++counts.rhs;
      rhs(t, x, xdot);
    };
    s.jacobian = [jac, &counts](double t, Ref<const VectorXd> x, Ref<MatrixXd> J) {
      ++counts.jacobian;
      jac(t, x, J);
    };
    IntegratorOptions o = robertson_options(1e-8);
    o.jacobian = source;
    return integrate(s, robertson_x0(), times, o);
  };
  Counted exact_counts, dq_counts;
  const IntegrationResult exact = run(JacobianSource::kExact, exact_counts);
  const IntegrationResult dq = run(JacobianSource::kDifferenceQuotient, dq_counts);
  ASSERT_EQ(exact.status, IntegrationStatus::kSuccess) << exact.message;
  ASSERT_EQ(dq.status, IntegrationStatus::kSuccess) << dq.message;
  for (Eigen::Index j = 1; j < exact.states.cols(); ++j) {
    for (Eigen::Index i = 0; i < 3; ++i) {
      EXPECT_LE(relative_error(dq.states(i, j), exact.states(i, j)), kJacobianAgreement) << i << ", " << j;
    }
  }
  const auto& se = exact.statistics;
  const auto& sd = dq.statistics;
  // Exact: every Jacobian evaluation is a user call, and no RHS call is spent on Jacobians.
  EXPECT_GT(se.jacobian_evaluations, 0);
  EXPECT_EQ(exact_counts.jacobian, se.jacobian_evaluations);
  EXPECT_EQ(se.rhs_evaluations_for_jacobian, 0);
  EXPECT_EQ(exact_counts.rhs, se.rhs_evaluations);
  // Difference quotients: the user Jacobian is never called; CVODE's dense DQ costs one RHS call per column.
  EXPECT_GT(sd.jacobian_evaluations, 0);
  EXPECT_EQ(dq_counts.jacobian, 0);
  EXPECT_EQ(sd.rhs_evaluations_for_jacobian, 3 * sd.jacobian_evaluations);
  EXPECT_EQ(dq_counts.rhs, sd.rhs_evaluations + sd.rhs_evaluations_for_jacobian);
}

TEST(CvodeIntegrator, AutomaticJacobianUsesTheCallbackOnlyWhenGiven) {
  OdeSystem with = scalar_decay(3.0);
  OdeSystem without = with;
  without.jacobian = nullptr;
  const IntegrationResult a = integrate(with, VectorXd::Constant(1, 1.0), {0.0, 5.0});
  const IntegrationResult b = integrate(without, VectorXd::Constant(1, 1.0), {0.0, 5.0});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a.statistics.rhs_evaluations_for_jacobian, 0);
  EXPECT_EQ(b.statistics.rhs_evaluations_for_jacobian, b.statistics.jacobian_evaluations);
}

// --- Failures and exceptions ------------------------------------------------------------------------------------

struct ModelDomainError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

TEST(CvodeIntegrator, ExceptionsFromCallbacksReachTheCallerIntact) {
  // Right-hand side.
  OdeSystem s = scalar_decay(1.0);
  s.rhs = [](double t, Ref<const VectorXd> x, Ref<VectorXd> xdot) {
    if (t > 0.5) throw ModelDomainError("rhs: t > 0.5 is outside this model");
    xdot[0] = -x[0];
  };
  CvodeIntegrator integrator(s);
  try {
    (void)integrator.integrate(VectorXd::Constant(1, 1.0), {0.0, 1.0});
    ADD_FAILURE() << "expected ModelDomainError";
  } catch (const ModelDomainError& e) {
    EXPECT_STREQ(e.what(), "rhs: t > 0.5 is outside this model");
  }
  // The same integrator is usable again (fresh CVODE memory, no state left behind).
  const IntegrationResult again = integrator.integrate(VectorXd::Constant(1, 1.0), {0.0, 0.4});
  EXPECT_EQ(again.status, IntegrationStatus::kSuccess) << again.message;

  // Jacobian.
  OdeSystem sj = scalar_decay(1.0);
  sj.jacobian = [](double, Ref<const VectorXd>, Ref<MatrixXd>) { throw ModelDomainError("jacobian failed"); };
  EXPECT_THROW(
      {
        try {
          (void)integrate(sj, VectorXd::Constant(1, 1.0), {0.0, 1.0});
        } catch (const ModelDomainError& e) {
          EXPECT_STREQ(e.what(), "jacobian failed");
          throw;
        }
      },
      ModelDomainError);

  // Root function (a different exception type, to check the type survives).
  OdeSystem sr = scalar_decay(1.0);
  sr.root_count = 1;
  sr.roots = [](double t, Ref<const VectorXd>, Ref<VectorXd> g) {
    if (t > 0.1) throw std::out_of_range("root function out of range");
    g[0] = 1.0;
  };
  EXPECT_THROW((void)integrate(sr, VectorXd::Constant(1, 1.0), {0.0, 1.0}), std::out_of_range);
}

TEST(CvodeIntegrator, FiniteTimeBlowUpIsAFailureWithTheTimeReached) {
  // ẋ = x², x(0) = 1: x = 1/(1 − t) blows up at t = 1; asking for t = 2 must fail near t = 1, not return NaN.
  OdeSystem s;
  s.size = 1;
  s.rhs = [](double, Ref<const VectorXd> x, Ref<VectorXd> xdot) { xdot[0] = x[0] * x[0]; };
  testing::internal::CaptureStderr();
  const IntegrationResult r = integrate(s, VectorXd::Constant(1, 1.0), {0.0, 0.5, 2.0});
  const std::string printed = testing::internal::GetCapturedStderr();
  ASSERT_EQ(r.status, IntegrationStatus::kFailed);
  EXPECT_FALSE(r.ok());
  EXPECT_GT(r.final_time, 0.99);
  EXPECT_LE(r.final_time, 1.0);
  EXPECT_TRUE(r.final_state.allFinite());
  EXPECT_EQ(r.times, (std::vector<double>{0.0, 0.5}));                // the output before the blow-up is kept
  EXPECT_LE(relative_error(r.states(0, 1), 2.0), kLooseGlobalError);  // x(0.5) = 1/(1 − 0.5)
  EXPECT_TRUE(r.states.allFinite());
  EXPECT_FALSE(r.flag_name.empty());
  EXPECT_NE(r.message.find(r.flag_name), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("toward the output time t = 2"), std::string::npos) << r.message;
  EXPECT_TRUE(printed.empty()) << "SUNDIALS printed to stderr: " << printed;
  try {
    throw_if_failed(r);
    ADD_FAILURE() << "expected IntegrationError";
  } catch (const IntegrationError& e) {
    EXPECT_EQ(e.flag_name(), r.flag_name);
    EXPECT_EQ(e.time(), r.final_time);
    EXPECT_EQ(std::string(e.what()), r.message);
  }
}

TEST(CvodeIntegrator, NonFiniteRightHandSideIsReportedNotPropagated) {
  // NaN from the very first call: CV_FIRST_RHSFUNC_ERR.
  OdeSystem s;
  s.size = 2;
  s.rhs = [](double, Ref<const VectorXd>, Ref<VectorXd> xdot) {
    xdot[0] = 0.0;
    xdot[1] = std::numeric_limits<double>::quiet_NaN();
  };
  const IntegrationResult r = integrate(s, VectorXd::Zero(2), {0.0, 1.0});
  ASSERT_EQ(r.status, IntegrationStatus::kFailed);
  EXPECT_EQ(r.flag_name, "CV_FIRST_RHSFUNC_ERR");
  EXPECT_NE(r.message.find("non-finite"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("component 1"), std::string::npos) << r.message;
  EXPECT_TRUE(r.final_state.allFinite());

  // Inf beyond t = 0.5 (a model whose domain ends there): CVODE cuts the step nonfinite_retry_limit times without
  // getting past the bad point, then emff stops it (CV_RHSFUNC_FAIL) instead of letting it creep to max_steps.
  OdeSystem late;
  late.size = 1;
  late.rhs = [](double t, Ref<const VectorXd> x, Ref<VectorXd> xdot) {
    xdot[0] = t > 0.5 ? std::numeric_limits<double>::infinity() : -x[0];
  };
  const IntegrationResult rl = integrate(late, VectorXd::Constant(1, 1.0), {0.0, 0.25, 1.0});
  ASSERT_EQ(rl.status, IntegrationStatus::kFailed);
  EXPECT_LE(rl.final_time, 0.5);
  EXPECT_GT(rl.final_time, 0.25);
  EXPECT_TRUE(rl.final_state.allFinite());
  EXPECT_NE(rl.message.find("non-finite"), std::string::npos) << rl.message;
  EXPECT_NE(rl.message.find("nonfinite_retry_limit = 20"), std::string::npos) << rl.message;
  EXPECT_EQ(rl.flag_name, "CV_RHSFUNC_FAIL");
  EXPECT_LT(rl.statistics.steps, 1000);  // gave up promptly (≈ 40 steps), not after max_steps = 10000
  EXPECT_EQ(rl.times, (std::vector<double>{0.0, 0.25}));
  EXPECT_LE(relative_error(rl.states(0, 1), std::exp(-0.25)), kLooseGlobalError);  // recorded before the trouble
}

TEST(CvodeIntegrator, NeverEvaluatesBeyondTheLastOutputTime) {
  double t_max = -1.0;
  OdeSystem s = scalar_decay(1.0);
  auto rhs = s.rhs;
  s.rhs = [&](double t, Ref<const VectorXd> x, Ref<VectorXd> xdot) {
    t_max = std::max(t_max, t);
    rhs(t, x, xdot);
  };
  const IntegrationResult r = integrate(s, VectorXd::Constant(1, 1.0), {0.0, 0.3, 1.7});
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_LE(t_max, 1.7);
}

TEST(CvodeIntegrator, MovedIntegratorKeepsWorking) {
  CvodeIntegrator a(scalar_decay(2.0), tight());
  CvodeIntegrator b(std::move(a));
  const IntegrationResult r = b.integrate(VectorXd::Constant(1, 1.0), {0.0, 1.0});
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_LE(relative_error(r.final_state[0], std::exp(-2.0)), kTightGlobalError);
  EXPECT_EQ(b.options().relative_tolerance, kTightRtol);
}

TEST(CvodeIntegrator, RejectsInvalidSetUpWithAMessageNamingTheField) {
  auto expect_invalid = [](auto&& action, const std::string& needle) {
    try {
      action();
      ADD_FAILURE() << "expected std::invalid_argument mentioning " << needle;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  const OdeSystem good = scalar_decay(1.0);
  const VectorXd x0 = VectorXd::Constant(1, 1.0);
  expect_invalid(
      [&] {
        OdeSystem s = good;
        s.size = 0;
        CvodeIntegrator{s};
      },
      "OdeSystem::size");
  expect_invalid(
      [&] {
        OdeSystem s = good;
        s.rhs = nullptr;
        CvodeIntegrator{s};
      },
      "OdeSystem::rhs");
  expect_invalid(
      [&] {
        OdeSystem s = good;
        s.root_count = 2;
        CvodeIntegrator{s};
      },
      "OdeSystem::roots");
  expect_invalid(
      [&] {
        OdeSystem s = good;
        s.jacobian = nullptr;
        IntegratorOptions o;
        o.jacobian = JacobianSource::kExact;
        CvodeIntegrator{s, o};
      },
      "OdeSystem::jacobian");
  expect_invalid(
      [&] {
        IntegratorOptions o;
        o.relative_tolerance = 0.0;
        CvodeIntegrator{good, o};
      },
      "relative_tolerance");
  expect_invalid(
      [&] {
        IntegratorOptions o;
        o.absolute_tolerance = VectorXd::Constant(2, 1e-9);
        CvodeIntegrator{good, o};
      },
      "absolute_tolerance");
  expect_invalid(
      [&] {
        IntegratorOptions o;
        o.absolute_tolerance[0] = -1.0;
        CvodeIntegrator{good, o};
      },
      "absolute_tolerance[0]");
  expect_invalid(
      [&] {
        IntegratorOptions o;
        o.max_order = 6;
        CvodeIntegrator{good, o};
      },
      "max_order");
  expect_invalid(
      [&] {
        IntegratorOptions o;
        o.max_steps = 0;
        CvodeIntegrator{good, o};
      },
      "max_steps");
  expect_invalid([&] { (void)integrate(good, VectorXd::Constant(2, 1.0), {0.0, 1.0}); }, "x0 has size 2");
  expect_invalid([&] { (void)integrate(good, x0, {0.0}); }, "at least 2");
  expect_invalid([&] { (void)integrate(good, x0, {0.0, 1.0, 1.0}); }, "strictly increasing");
  expect_invalid([&] { (void)integrate(good, VectorXd::Constant(1, NAN), {0.0, 1.0}); }, "not finite");
}

TEST(CvodeIntegrator, AdamsWithNewtonIsAvailable) {
  IntegratorOptions o = tight(Method::kAdams);
  o.nonlinear_solver = NonlinearSolver::kNewton;
  const IntegrationResult r = integrate(oscillator(1.0), (VectorXd(2) << 1.0, 0.0).finished(), {0.0, 3.0}, o);
  ASSERT_TRUE(r.ok()) << r.message;
  EXPECT_NEAR(r.final_state[0], std::cos(3.0), kTightGlobalError);
  EXPECT_GT(r.statistics.jacobian_evaluations, 0);
  EXPECT_GT(r.statistics.last_order, 5);  // Adams climbs above BDF's maximum order 5 on this smooth problem
}

}  // namespace
