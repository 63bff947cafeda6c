// Google Benchmark cases for the model's hot paths. Speed is reported by the benchmark library; compare ratios
// within one run (docs/performance.md).
#include <benchmark/benchmark.h>

#include "emff/control/steady_spin_lqr.hpp"
#include "emff/linear/linearize.hpp"
#include "emff/sim/boundary_scan.hpp"
#include "emff/sim/closed_loop_run.hpp"
#include "emff/sim/initial_deviation.hpp"
#include "emff/sim/pair_plant.hpp"

namespace {

using namespace emff;

struct Setup {
  model::TwoCraftModel model{model::TwoCraftParameters{}};
  linear::Linearization lin = linear::linearize_about_steady_spin(model, 0.0);
  control::SteadySpinLqr design = control::design_steady_spin_lqr(lin, control::paper_lqr_weights(), "reasonable");
  sim::PairPlant plant{model, lin, design.lqr.K};
  const sim::PairClosedLoop& loop = plant.loop();
  model::StateVector<double> x = [this] {
    model::StateVector<double> s = loop.trim().state(100.0);
    s(model::kR) *= 1.1;
    return s;
  }();
};

const Setup& setup() {
  static const Setup s;
  return s;
}

void BM_ModelStateDerivative(benchmark::State& state) {
  const Setup& s = setup();
  const model::InputVector<double> u = s.loop.trim().input();
  for (auto _ : state) benchmark::DoNotOptimize(s.model.state_derivative(s.x, u));
}
BENCHMARK(BM_ModelStateDerivative);

void BM_ClosedLoopRightHandSide(benchmark::State& state) {
  const Setup& s = setup();
  for (auto _ : state) benchmark::DoNotOptimize(s.loop.state_derivative(100.0, s.x));
}
BENCHMARK(BM_ClosedLoopRightHandSide);

void BM_ClosedLoopJacobian(benchmark::State& state) {
  const Setup& s = setup();
  for (auto _ : state) benchmark::DoNotOptimize(s.loop.jacobian(100.0, s.x));
}
BENCHMARK(BM_ClosedLoopJacobian);

void BM_LinearizeAboutSteadySpin(benchmark::State& state) {
  const Setup& s = setup();
  for (auto _ : state) benchmark::DoNotOptimize(linear::linearize_about_steady_spin(s.model, 0.0));
}
BENCHMARK(BM_LinearizeAboutSteadySpin);

}  // namespace

namespace {

void BM_PaperTenPercentRun(benchmark::State& state) {
  // The case: nonlinear closed loop, 10 % radial offset, 10 h horizon, rtol 1e-10 (BDF, exact Jacobian).
  const Setup& s = setup();
  emff::sim::RunOptions o;
  o.start = s.plant.expansion(10.0);
  o.perturbation.size = 0.0;  // the same start as the SciPy baseline's
  o.horizon_s = 36000.0;
  o.integrator.relative_tolerance = 1e-10;
  o.linear = false;
  o.initial_output_until_s = 0.0;  // outputs every 20 s, the grid bench/scipy_baseline.py gives SciPy
  for (auto _ : state) benchmark::DoNotOptimize(emff::sim::run_closed_loop(s.plant, o));
}
BENCHMARK(BM_PaperTenPercentRun)->Unit(benchmark::kMillisecond);

void BM_PaperTenPercentRunWithReportGrid(benchmark::State& state) {
  // The same run with the report's output grid (1 s over the first 600 s, then 20 s): 600 more output points.
  const Setup& s = setup();
  emff::sim::RunOptions o;
  o.start = s.plant.expansion(10.0);
  o.perturbation.size = 0.0;
  o.linear = false;
  for (auto _ : state) benchmark::DoNotOptimize(emff::sim::run_closed_loop(s.plant, o));
}
BENCHMARK(BM_PaperTenPercentRunWithReportGrid)->Unit(benchmark::kMillisecond);

void BM_BoundaryScan(benchmark::State& state) {
  // The reasonable design's scan from -89.5 % to 89.5 % (2.5 % grid, transitions bisected to 0.5 %).
  const Setup& s = setup();
  const emff::sim::RunOptions o;
  for (auto _ : state) {
    benchmark::DoNotOptimize(emff::sim::scan_boundary(s.plant, o, emff::sim::BoundaryScanOptions{}));
  }
}
BENCHMARK(BM_BoundaryScan)->Unit(benchmark::kMillisecond);

}  // namespace
