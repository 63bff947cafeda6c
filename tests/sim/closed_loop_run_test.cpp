// Closed-loop runs checked against independent facts: nonlinear and linear agree to second order for radial and
// general starts, results converge as the tolerance tightens, BDF and Adams agree where both are accurate, the exact
// and difference-quotient Jacobians give the same trajectory, the uncontrolled nominal stays put and conserves
// angular momentum, symmetry keeps a pure radial start in its subspace, peaks do not depend on the output grid, and
// divergence is reported as divergence.
#include "emff/sim/closed_loop_run.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "emff/control/steady_spin_lqr.hpp"
#include "emff/linear/physical_scales.hpp"
#include "emff/sim/initial_deviation.hpp"
#include "emff/sim/pair_plant.hpp"
#include "support/parameter_sets.hpp"

namespace emff::sim {
namespace {

struct PaperSystem {
  model::TwoCraftModel model{test_support::paper_table2()};
  linear::Linearization lin = linear::linearize_about_steady_spin(model, 0.0);
  control::SteadySpinLqr design(const std::string& level) const {
    return control::design_steady_spin_lqr(lin, control::paper_lqr_weights(), level);
  }
  PairPlant plant(const std::string& level) const { return {model, lin, design(level).lqr.K}; }
  Eigen::VectorXd scale = linear::physical_scales(lin.trim).state;
  double r0 = lin.trim.radius_m;
};

Eigen::VectorXd radial_start(double offset_m) { return InitialDeviation::radial(offset_m).values; }

/// Largest scaled |Δx| over a run (Δr/r0, rad, rates/φ̇0).
double max_scaled(const Eigen::MatrixXd& deviations, const Eigen::VectorXd& scale) {
  return (scale.cwiseInverse().asDiagonal() * deviations).cwiseAbs().maxCoeff();
}

/// Nonlinear minus linear (largest scaled difference over 1500 s at rtol 1e-12, no perturbation) from `direction`
/// scaled by 1e-3, 5e-4 and 2.5e-4: its log2 ratios are 2 for a remainder of second order in the amplitude.
void expect_second_order_remainder(const PaperSystem& s, const Eigen::VectorXd& direction) {
  const PairPlant plant = s.plant("reasonable");
  RunOptions o;
  o.horizon_s = 1500.0;
  o.output_interval_s = 5.0;
  o.integrator.relative_tolerance = 1e-12;
  o.perturbation.size = 0.0;  // the remainder of exactly this start
  std::vector<double> differences;
  for (double amplitude : {1e-3, 5e-4, 2.5e-4}) {
    o.start = amplitude * direction;
    const RunResult r = run_closed_loop(plant, o);
    ASSERT_EQ(r.times_s.back(), o.horizon_s);
    differences.push_back(max_scaled(r.deviation - r.linear_deviation, s.scale));
  }
  for (std::size_t i = 1; i < differences.size(); ++i) {
    EXPECT_NEAR(std::log2(differences[i - 1] / differences[i]), 2.0, 0.1) << "amplitude halved at step " << i;
  }
}

TEST(ClosedLoopSimulation, NonlinearMinusLinearShrinksQuadraticallyWithTheOffset) {
  // The dipole feedback is large (at 10 % offset the peak dipole is 10 μ0), so the bilinear dipole terms are small
  // only for offsets well below 1 %: test the asymptotic order there (0.1 %, 0.05 %, 0.025 % of r0).
  PaperSystem s;
  expect_second_order_remainder(s, radial_start(s.r0));
}

TEST(ClosedLoopSimulation, NonlinearMinusLinearShrinksQuadraticallyForAGeneralStart) {
  // Every one of the 20 initial deviations at once, in a fixed random direction of the scaled space (out of plane,
  // antisymmetric, rates and the RW-3 rates too: a wheel rate enters the spacecraft rows only at second order).
  PaperSystem s;
  std::mt19937_64 engine(2026);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Eigen::VectorXd direction(kInitialDeviations);
  const auto scales = initial_deviation_scales(s.lin.trim);
  for (int i = 0; i < kInitialDeviations; ++i) direction(i) = scales(i) * unit(engine);
  expect_second_order_remainder(s, direction);
}

TEST(ClosedLoopSimulation, ConvergesAsTheToleranceTightens) {
  PaperSystem s;
  const PairPlant plant = s.plant("reasonable");
  RunOptions o;
  o.start = radial_start(0.10 * s.r0);
  o.horizon_s = 2000.0;
  o.output_interval_s = 50.0;
  o.initial_output_until_s = 0.0;  // compare on the coarse grid; the bound below is for those times
  o.linear = false;
  o.integrator.relative_tolerance = 1e-13;
  const RunResult reference = run_closed_loop(plant, o);
  double previous = INFINITY;
  for (double rtol : {1e-6, 1e-8, 1e-10}) {
    o.integrator.relative_tolerance = rtol;
    const RunResult r = run_closed_loop(plant, o);
    const double error = max_scaled(r.deviation - reference.deviation, s.scale);
    EXPECT_LT(error, previous / 10.0) << "rtol " << rtol;  // 100× tighter tolerance: > 10× smaller error
    EXPECT_LT(error, 1e3 * rtol) << "rtol " << rtol;       // global error within a modest multiple of rtol
    previous = error;
  }
}

TEST(ClosedLoopSimulation, BdfAndAdamsAgreeWhereBothAreAccurate) {
  PaperSystem s;
  const PairPlant plant = s.plant("expensive");
  RunOptions o;
  o.start = radial_start(0.10 * s.r0);
  o.horizon_s = 1000.0;
  o.output_interval_s = 25.0;
  o.linear = false;
  const RunResult bdf = run_closed_loop(plant, o);
  o.integrator.method = Method::kAdams;
  const RunResult adams = run_closed_loop(plant, o);
  ASSERT_EQ(bdf.times_s.size(), adams.times_s.size());
  EXPECT_LT(max_scaled(bdf.deviation - adams.deviation, s.scale), 1e-7);
}

TEST(ClosedLoopSimulation, ExactAndDifferenceQuotientJacobiansGiveTheSameTrajectory) {
  PaperSystem s;
  const PairPlant plant = s.plant("reasonable");
  RunOptions o;
  o.start = radial_start(0.10 * s.r0);
  o.horizon_s = 1000.0;
  o.initial_output_until_s = 0.0;  // coarse grid, as in ConvergesAsTheToleranceTightens whose bound is reused
  o.linear = false;
  const RunResult exact = run_closed_loop(plant, o);
  o.integrator.jacobian = JacobianSource::kDifferenceQuotient;
  const RunResult dq = run_closed_loop(plant, o);
  // Both are within their global error of the truth; at rtol 1e-10 that is < 1e3 rtol (ConvergesAsTheToleranceTightens)
  // each, so they may differ by twice that.
  EXPECT_LT(max_scaled(exact.deviation - dq.deviation, s.scale), 2e3 * o.integrator.relative_tolerance);
  EXPECT_EQ(exact.statistics.rhs_evaluations_for_jacobian, 0);
  EXPECT_GT(dq.statistics.rhs_evaluations_for_jacobian, 0);
}

TEST(ClosedLoopSimulation, UncontrolledNominalStaysOnTheSpinAndConservesMomentum) {
  PaperSystem s;
  const PairPlant off(s.model, s.lin, PairClosedLoop::Gain::Zero());
  RunOptions o;
  o.horizon_s = 7200.0;  // one spin period; the open loop's e-folding time is 1/8.7e-4 = 1146 s
  o.output_interval_s = 100.0;
  o.linear = false;
  o.integrator.relative_tolerance = 1e-12;
  o.perturbation.size = 0.0;
  const RunResult nominal = run_closed_loop(off, o);
  // Rounding-level seeds grow by e^{6.3} over the period: stay far below 1e-6 of every scale.
  EXPECT_LT(max_scaled(nominal.deviation, s.scale), 1e-6);

  // Off the nominal (2 % radial offset, dipoles held at u0, motors idle) the array drifts, but total angular
  // momentum (orbit + bodies + wheels) and energy stay at their initial values to integration tolerance.
  o.start = radial_start(0.02 * s.r0);
  o.bounds.separation_fraction = 0.95;
  const RunResult drift = run_closed_loop(off, o);
  ASSERT_FALSE(drift.outcome.solver_failed());
  model::StateVector<double> x_start = s.lin.trim.state(0.0);
  x_start(model::kR) *= 1.02;
  const Eigen::Vector3d H0 = s.model.total_angular_momentum<double>(x_start);
  const double E0 = s.model.total_energy<double>(x_start, s.lin.trim.input());
  const double orbital =
      2.0 * s.model.parameters().craft_a.total_mass_kg() * std::pow(s.r0, 2) * s.lin.trim.spin_rate_rad_s;
  const double kinetic = orbital * s.lin.trim.spin_rate_rad_s;  // 2 m r0² φ̇0² ~ energy scale
  for (std::size_t j = 0; j < drift.times_s.size(); ++j) {
    const model::StateVector<double> x = drift.states.col(static_cast<Eigen::Index>(j));
    const Eigen::Vector3d H = s.model.total_angular_momentum<double>(x);
    EXPECT_LT((H - H0).norm(), 1e-8 * orbital) << "t = " << drift.times_s[j];
    EXPECT_LT(std::abs(s.model.total_energy<double>(x, s.lin.trim.input()) - E0), 1e-8 * kinetic);
  }
}

TEST(ClosedLoopSimulation, DivergenceIsReportedWithTimeAndDof) {
  PaperSystem s;
  const PairPlant plant = s.plant("reasonable");
  RunOptions o;
  o.start = radial_start(0.40 * s.r0);
  const RunResult r = run_closed_loop(plant, o);
  EXPECT_EQ(r.outcome.verdict, Verdict::kDiverged);
  EXPECT_FALSE(r.outcome.converged());
  EXPECT_FALSE(r.outcome.solver_failed());
  ASSERT_TRUE(r.outcome.diverged_at_s.has_value());
  // The paper (Sec. V) sees the 40 % run fail in α3 and β3 first; the runaway's rate crosses its bound first.
  EXPECT_TRUE(r.outcome.first_failing_bound.rfind("alpha3", 0) == 0 ||
              r.outcome.first_failing_bound.rfind("beta3", 0) == 0)
      << r.outcome.first_failing_bound;
  EXPECT_LT(*r.outcome.diverged_at_s, o.horizon_s);
}

TEST(ClosedLoopSimulation, PaperTenPercentRunConvergesForEveryCostLevel) {
  // Fig. 6: from Δr = 0.75 m the nonlinear closed loop returns to the nominal (all three levels, Sec. V).
  PaperSystem s;
  for (const std::string level : {"cheap", "reasonable", "expensive"}) {
    const PairPlant plant = s.plant(level);
    RunOptions o;
    o.start = radial_start(0.75);
    const RunResult r = run_closed_loop(plant, o);
    EXPECT_EQ(r.outcome.verdict, Verdict::kConverged) << level;
    ASSERT_TRUE(r.final_equilibrium.has_value());
    EXPECT_TRUE(r.final_equilibrium->stable) << level;
    // The start is the offset plus the seeded perturbation, recorded as such.
    EXPECT_EQ(r.start, o.start + r.perturbation);
    EXPECT_NEAR(r.deviation(0, 0), 0.75, 1e-5);
  }
}

TEST(ClosedLoopSimulation, PureRadialStartStaysInItsSymmetricSubspaceAndThePerturbedStartDoesNot) {
  // Two symmetries of the array map a pure radial start onto itself: the mirror z → −z in the orbital plane, which
  // flips ψ, α1, α2, β1, β2 (the out-of-plane states), and the exchange of A and B (a half turn about z), which swaps
  // α with β. The LQR design inherits the mirror symmetry exactly (the cross blocks of K between in-plane and
  // out-of-plane are zero), so the out-of-plane states stay at exactly 0 and α3 − β3 at rounding level: an
  // instability living there could never show. The seeded perturbation excites both subspaces.
  PaperSystem s;
  const control::SteadySpinLqr design = s.design("reasonable");
  const int out_of_plane[] = {model::kPsi, model::kAlpha1, model::kAlpha2, model::kBeta1, model::kBeta2};
  const int in_plane_inputs[] = {model::kMuA1, model::kMuA2, model::kMuB1, model::kMuB2, model::kTAm3, model::kTBm3};
  const int out_of_plane_inputs[] = {model::kMuA3, model::kMuB3, model::kTAm1,
                                     model::kTAm2, model::kTBm1, model::kTBm2};
  const int in_plane[] = {model::kR, model::kPhi, model::kAlpha3, model::kBeta3};
  for (int input : in_plane_inputs) {  // in-plane actuators ignore the out-of-plane states
    for (int dof : out_of_plane) {
      EXPECT_EQ(design.lqr.K(input, dof), 0.0);
      EXPECT_EQ(design.lqr.K(input, linear::kPaperDofs + dof), 0.0);
    }
  }
  for (int input : out_of_plane_inputs) {  // and out-of-plane actuators the in-plane states
    for (int dof : in_plane) {
      EXPECT_EQ(design.lqr.K(input, dof), 0.0);
      EXPECT_EQ(design.lqr.K(input, linear::kPaperDofs + dof), 0.0);
    }
  }
  const PairPlant plant(s.model, s.lin, design.lqr.K);
  RunOptions o;
  o.start = radial_start(0.10 * s.r0);
  o.horizon_s = 3600.0;
  o.perturbation.size = 0.0;
  const RunResult pure = run_closed_loop(plant, o);
  o.perturbation.size = 1e-6;
  const RunResult perturbed = run_closed_loop(plant, o);
  double pure_out = 0.0, perturbed_out = 0.0, antisymmetric = 0.0;
  for (int dof : out_of_plane) {
    for (int i : {dof, linear::kPaperDofs + dof}) {
      pure_out = std::max(pure_out, pure.deviation.row(i).cwiseAbs().maxCoeff());
      perturbed_out = std::max(perturbed_out, perturbed.deviation.row(i).cwiseAbs().maxCoeff() / s.scale(i));
    }
  }
  antisymmetric = (pure.deviation.row(model::kAlpha3) - pure.deviation.row(model::kBeta3)).cwiseAbs().maxCoeff();
  EXPECT_EQ(pure_out, 0.0);
  EXPECT_LT(antisymmetric, 1e-12);  // rounding of the two craft's operations in different order
  EXPECT_GT(perturbed_out, 1e-7);   // of the order of the 1e-6 perturbation
}

TEST(ClosedLoopSimulation, FinalWheelMomentaEqualTheConservationPrediction) {
  PaperSystem s;
  const PairPlant plant = s.plant("reasonable");
  const model::TwoCraftParameters& p = s.model.parameters();
  const double m = p.craft_a.total_mass_kg(), spin = s.lin.trim.spin_rate_rad_s;
  const double h0 = p.craft_a.wheel_inertia_kg_m2[2] * (spin + s.lin.trim.wheel_rate_rad_s);
  // Radial starts, outward and inward: by Eq. 55 for the offset orbit, each wheel ends at
  // h0 + m ((r0 + Δr)² − r0²) φ̇0 (the closed form, independent of the model's momentum function).
  for (double fraction : {0.10, 0.25, -0.20}) {
    RunOptions o;
    o.start = radial_start(fraction * s.r0);
    o.perturbation.size = 0.0;
    const RunResult r = run_closed_loop(plant, o);
    ASSERT_EQ(r.outcome.verdict, Verdict::kConverged) << fraction;
    ASSERT_TRUE(r.predicted.has_value());
    const double closed_form = h0 + m * (std::pow(s.r0 * (1 + fraction), 2) - s.r0 * s.r0) * spin;
    const Eigen::Vector2d final_h = r.wheel_momenta_Nms.rightCols<1>();
    for (int w = 0; w < 2; ++w) {
      EXPECT_NEAR(final_h(w), closed_form, 1e-7 * std::abs(h0)) << fraction;
      EXPECT_NEAR(r.predicted->wheel_momenta_Nms(w), closed_form, 1e-12 * std::abs(h0)) << fraction;
    }
  }
  // A start that is neither symmetric nor in plane: the total is conserved up to the RW-1/2 impulse (second order),
  // and the split between A and B is the linear loop's prediction, whose error is of second order in the start.
  std::vector<double> split_errors;
  for (double amplitude : {0.1, 0.01}) {
    RunOptions o;
    o.start = Eigen::VectorXd::Zero(kInitialDeviations);
    o.start(model::kR) = amplitude * 0.02 * s.r0;
    o.start(model::kAlpha3) = amplitude * 0.02;
    o.start(model::kAlpha1) = amplitude * 0.01;
    o.start(linear::kPaperDofs + model::kBeta2) = amplitude * 5 * spin;
    o.perturbation.size = 0.0;
    const RunResult r = run_closed_loop(plant, o);
    ASSERT_EQ(r.outcome.verdict, Verdict::kConverged);
    ASSERT_TRUE(r.predicted.has_value() && r.predicted->total_Nms.has_value());
    const Eigen::Vector2d final_h = r.wheel_momenta_Nms.rightCols<1>();
    const double total = final_h.sum();
    EXPECT_NEAR(total, *r.predicted->total_Nms + r.angular_momentum.external_impulse_Nms(2), 1e-7 * std::abs(h0));
    // The linear loop alone predicts the change of the total to first order: an independent route to it.
    const double change = total - r.wheel_momenta_Nms.col(0).sum();
    EXPECT_NEAR(r.predicted->linear_wheel_momenta_Nms.sum() - r.wheel_momenta_Nms.col(0).sum(), change,
                0.05 * std::abs(change));
    const double split = final_h(0) - final_h(1);
    const double predicted = r.predicted->wheel_momenta_Nms(0) - r.predicted->wheel_momenta_Nms(1);
    ASSERT_GT(std::abs(split), 0.0);  // the start does move momentum from one wheel to the other
    split_errors.push_back(std::abs(predicted - split));
  }
  // Ten times smaller start: the first-order split prediction's error falls by ~100 (second order); ask for > 50.
  EXPECT_GT(split_errors[0] / split_errors[1], 50.0) << split_errors[0] << " " << split_errors[1];
}

TEST(ClosedLoopSimulation, AngularMomentumBudgetCloses) {
  // H_end − H_start = ∫ external torque (the RW-1/2 reactions), for a general perturbed start.
  PaperSystem s;
  const PairPlant plant = s.plant("cheap");
  RunOptions o;
  o.start = Eigen::VectorXd::Zero(kInitialDeviations);
  o.start(model::kR) = 0.05 * s.r0;
  o.start(model::kBeta1) = 0.03;
  o.start(model::kPsi) = 0.01;
  o.horizon_s = 7200.0;
  const RunResult r = run_closed_loop(plant, o);
  ASSERT_EQ(r.outcome.verdict, Verdict::kConverged);
  const AngularMomentumBudget& H = r.angular_momentum;
  EXPECT_GT(H.external_impulse_Nms.head<2>().norm(), 1e-4 * H.scale_Nms);  // the tilt's momentum went to RW-1/2
  EXPECT_LT(H.residual_Nms, 1e-8 * H.scale_Nms);  // integration error of the run and of the quadrature
}

TEST(ClosedLoopSimulation, PeaksDoNotDependOnTheOutputGridAndCatchWhatSamplesMiss) {
  PaperSystem s;
  const PairPlant plant = s.plant("reasonable");
  RunOptions o;
  o.start = radial_start(0.10 * s.r0);
  o.horizon_s = 3600.0;
  o.linear = false;
  o.initial_output_until_s = 0.0;
  o.output_interval_s = 300.0;
  const RunResult coarse = run_closed_loop(plant, o);
  o.initial_output_interval_s = 0.01;
  o.initial_output_until_s = 600.0;
  o.output_interval_s = 1.0;
  const RunResult fine = run_closed_loop(plant, o);
  for (int i = 0; i < model::kNumInputs; ++i) {
    const double a = coarse.peaks.inputs[static_cast<std::size_t>(i)].value;
    const double b = fine.peaks.inputs[static_cast<std::size_t>(i)].value;
    EXPECT_NEAR(a, b, 1e-9 * std::max(b, 1e-30)) << model::input_name(i);
    // The fine samples (0.01 s, ~10 samples per fastest period) never exceed the dense peak, and come within the
    // curvature of a 0.01 s spacing of it.
    const double sampled = fine.inputs.row(i).cwiseAbs().maxCoeff();
    EXPECT_LE(sampled, b * (1 + 1e-9)) << model::input_name(i);
    EXPECT_GT(sampled, b * (1 - 1e-4)) << model::input_name(i);
  }
  // The coarse grid's samples (every 300 s) miss the dipole peak of the first minute by far.
  double peak_dipole = 0.0;
  for (int i = 0; i < 6; ++i) peak_dipole = std::max(peak_dipole, fine.peaks.inputs[static_cast<std::size_t>(i)].value);
  EXPECT_LT(coarse.inputs.topRows(6).cwiseAbs().maxCoeff(), 0.9 * peak_dipole);
  for (int i = 0; i < linear::kPaperStates; ++i) {
    EXPECT_NEAR(coarse.peaks.deviations[static_cast<std::size_t>(i)].value,
                fine.peaks.deviations[static_cast<std::size_t>(i)].value,
                1e-9 * fine.peaks.deviations[static_cast<std::size_t>(i)].value + 1e-300);
  }
}

TEST(ClosedLoopSimulation, PeaksMatchABruteForceSearchOfTheDenseOutput) {
  // The same integration again with an observer of its own that samples every internal step 400 times: its maxima
  // are the peaks to (h/400)² of the curvature. The run's peaks (five samples and a parabola per step) must agree to
  // 1e-8 of each peak, from above and below, for every coil, motor and deviation, for peaks inside a step and at its
  // ends alike. Tolerances are given explicitly so that both integrations take exactly the same steps.
  PaperSystem s;
  for (const std::string level : {"cheap", "reasonable", "expensive"}) {
    const PairPlant plant = s.plant(level);
    RunOptions o;
    o.start = radial_start(0.10 * s.r0);
    o.start(model::kAlpha1) = 0.01;
    o.start(model::kBeta2) = -0.01;
    o.perturbation.size = 0.0;
    o.horizon_s = 300.0;
    o.linear = false;
    o.integrator.absolute_tolerance = Eigen::VectorXd::Constant(model::kNumStates, 1e-12);
    const RunResult r = run_closed_loop(plant, o);
    ASSERT_EQ(r.outcome.verdict, Verdict::kNotSettled) << level;  // 300 s: not settled yet, and no divergence

    std::array<double, model::kNumInputs + linear::kPaperStates> brute{};
    OdeSystem system = pair_closed_loop_system(plant.loop());
    system.step_observer = [&](const DenseStep& step) {
      Eigen::VectorXd x(model::kNumStates);
      for (int k = 0; k <= 400; ++k) {
        const double t = k == 400 ? step.end() : step.start() + (step.end() - step.start()) * k / 400.0;
        step.state(t, x);
        const model::StateVector<double> xs = x;
        const model::InputVector<double> u = plant.loop().input<double>(t, xs);
        const auto dx = plant.loop().deviation<double>(t, xs);
        for (int i = 0; i < model::kNumInputs; ++i) brute[i] = std::max(brute[i], std::abs(u(i)));
        for (int i = 0; i < linear::kPaperStates; ++i) {
          brute[model::kNumInputs + i] = std::max(brute[model::kNumInputs + i], std::abs(dx(i)));
        }
      }
    };
    IntegratorOptions integrator = o.integrator;
    const IntegrationResult run =
        integrate(system, plant.initial_state(o.start), closed_loop_output_times(o), integrator);
    ASSERT_TRUE(run.ok()) << run.message;
    ASSERT_EQ(run.statistics.steps, r.statistics.steps) << level;  // the same steps
    for (int i = 0; i < model::kNumInputs; ++i) {
      const double peak = r.peaks.inputs[static_cast<std::size_t>(i)].value;
      EXPECT_NEAR(peak, brute[i], 1e-8 * peak + 1e-300) << level << " " << model::input_name(i);
    }
    for (int i = 0; i < linear::kPaperStates; ++i) {
      const double peak = r.peaks.deviations[static_cast<std::size_t>(i)].value;
      EXPECT_NEAR(peak, brute[model::kNumInputs + i], 1e-8 * peak + 1e-300)
          << level << " " << linear::paper_state_name(i);
    }
  }
}

}  // namespace
}  // namespace emff::sim
