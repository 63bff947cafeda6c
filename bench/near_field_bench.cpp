// The near-field coil loads against the far-field dipole law: the cost of one pair's loads per quadrature
// order and rule, of the plant's right-hand side and exact Jacobian, and of a paper run with each plant. Compare the
// ratios within one run (docs/near-field.md, "Cost").
#include <benchmark/benchmark.h>

#include "emff/control/steady_spin_lqr.hpp"
#include "emff/linear/linearize.hpp"
#include "emff/physics/coil_triad.hpp"
#include "emff/physics/dipole.hpp"
#include "emff/sim/closed_loop_run.hpp"
#include "emff/sim/pair_plant.hpp"

namespace {

using namespace emff;

// A general pair at the paper's separation: both craft tilted, all six coils carrying current.
struct Pair {
  physics::CoilTriadPose<double> a{
      physics::dcm_321(Eigen::Vector3d(0.3, -0.2, 1.1)), {15.0, 0.0, 0.0}, {1.7e4, 3e3, -2e3}, 0.75};
  physics::CoilTriadPose<double> b{
      physics::dcm_321(Eigen::Vector3d(-0.1, 0.25, 0.4)), {0.0, 0.0, 0.0}, {1.7e4, -1e3, 4e3}, 0.75};
};

void BM_FarFieldPairLoads(benchmark::State& state) {
  const Pair p;
  const Eigen::Vector3d dipole_a = p.a.dcm_G_body * p.a.dipole_body_Am2,
                        dipole_b = p.b.dcm_G_body * p.b.dipole_body_Am2;
  const Eigen::Vector3d offset = p.a.centre_G_m - p.b.centre_G_m;
  for (auto _ : state) {
    benchmark::DoNotOptimize(physics::far_field_force(dipole_a, dipole_b, offset));
    benchmark::DoNotOptimize(physics::far_field_torque(dipole_a, dipole_b, offset));
  }
}
BENCHMARK(BM_FarFieldPairLoads);

void BM_NearFieldPairLoadsGaussLegendre(benchmark::State& state) {
  const Pair p;
  const physics::CircleQuadrature rule = physics::circle_gauss_legendre(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(physics::coil_triad_loads(p.a, p.b, rule));
}
BENCHMARK(BM_NearFieldPairLoadsGaussLegendre)->Arg(4)->Arg(8)->Arg(16)->Arg(32)->Arg(64);

void BM_NearFieldPairLoadsTrapezoid(benchmark::State& state) {
  const Pair p;
  const physics::CircleQuadrature rule = physics::circle_trapezoid(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(physics::coil_triad_loads(p.a, p.b, rule));
}
BENCHMARK(BM_NearFieldPairLoadsTrapezoid)->Arg(4)->Arg(8)->Arg(16)->Arg(32)->Arg(64);

struct Plant {
  model::TwoCraftModel model{model::TwoCraftParameters{}};
  linear::Linearization lin = linear::linearize_about_steady_spin(model, 0.0);
  control::SteadySpinLqr design = control::design_steady_spin_lqr(lin, control::paper_lqr_weights(), "reasonable");
  sim::PairPlant far_plant{model, lin, design.lqr.K};
  sim::PairPlant near_plant{
      model, lin, design.lqr.K, {}, model::CoilGeometry{0.75, 16, model::CoilQuadratureRule::kGaussLegendre}};
  const sim::PairClosedLoop& far = far_plant.loop();
  const sim::PairClosedLoop& near = near_plant.loop();
  model::StateVector<double> x = [this] {
    model::StateVector<double> s = far.trim().state(100.0);
    s(model::kR) *= 1.1;
    s(model::kAlpha1) += 0.01;
    return s;
  }();
};
const Plant& plant() {
  static const Plant p;
  return p;
}

void BM_ClosedLoopRightHandSideFarField(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(plant().far.state_derivative(100.0, plant().x));
}
BENCHMARK(BM_ClosedLoopRightHandSideFarField);

void BM_ClosedLoopRightHandSideNearField16(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(plant().near.state_derivative(100.0, plant().x));
}
BENCHMARK(BM_ClosedLoopRightHandSideNearField16);

void BM_ClosedLoopJacobianFarField(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(plant().far.jacobian(100.0, plant().x));
}
BENCHMARK(BM_ClosedLoopJacobianFarField);

void BM_ClosedLoopJacobianNearField16(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(plant().near.jacobian(100.0, plant().x));
}
BENCHMARK(BM_ClosedLoopJacobianNearField16)->Unit(benchmark::kMicrosecond);

void paper_run(benchmark::State& state, const sim::PairPlant& pair) {
  sim::RunOptions o;
  o.start = pair.expansion(10.0);
  o.linear = false;
  for (auto _ : state) benchmark::DoNotOptimize(sim::run_closed_loop(pair, o));
}
void BM_PaperRunFarField(benchmark::State& state) { paper_run(state, plant().far_plant); }
BENCHMARK(BM_PaperRunFarField)->Unit(benchmark::kMillisecond);
void BM_PaperRunNearField16(benchmark::State& state) { paper_run(state, plant().near_plant); }
BENCHMARK(BM_PaperRunNearField16)->Unit(benchmark::kMillisecond);

}  // namespace
