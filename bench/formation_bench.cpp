// Google Benchmark cases for N-craft formations, N = 2, 3, 5, 8, 16: the model's right-hand side and
// exact Jacobian (allocation-free, on workspaces), the trim-linearize-design pipeline, and one closed-loop run.
// The pairwise forces make the right-hand side O(N²) and the Jacobian (16N directions) O(N³); docs/performance.md.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "emff/model/two_craft_mapping.hpp"
#include "emff/sim/closed_loop_run.hpp"
#include "emff/sim/designed_formation.hpp"
#include "emff/sim/formation_plant.hpp"

namespace {

using namespace emff;

/// N of the paper's craft on a line 7.5 m apart, spinning once in 2 h. The wheels rest relative to their bodies:
/// cancelling each craft's own share would spin the end wheels of a 16-craft line (56 m out) at 17,000 rad/s, and
/// the run would measure their nutation, not N.
model::FormationTrimRequest line_of(int n) {
  model::FormationTrimRequest r;
  for (int i = 0; i < n; ++i) {
    r.craft.push_back(model::n_craft_parameters(model::TwoCraftParameters{}).front());
    r.positions_m.emplace_back(7.5 * (i - 0.5 * (n - 1)), 0.0, 0.0);
  }
  r.spin_rate_rad_s = 2 * std::numbers::pi / 7200;
  r.wheel_momentum = model::WheelMomentumRule::kRestRelativeToBody;
  return r;
}

control::FormationLqrWeights weights_for(int n) {
  control::CraftLqrWeights w;
  w.position_per_m2 = Eigen::Vector3d(2.5, 0.4, 0.4);
  w.velocity_s2_per_m2 = Eigen::Vector3d(5e-3, 0.044, 8.9e-5);
  w.attitude_per_rad2 = Eigen::Vector3d(5, 25, 8);
  w.attitude_rate_s2_per_rad2 = Eigen::Vector3d::Constant(1e-2);
  w.dipole_per_A2m4 = Eigen::Vector3d(1e-9, 1e-11, 1e-11);
  w.motor_torque_per_N2m2 = Eigen::Vector3d(1e-4, 1e-4, 3e-4);
  control::FormationLqrWeights all;
  all.craft.assign(static_cast<std::size_t>(n), w);
  all.cost_levels = {{"reasonable", 1.0}};
  return all;
}

const sim::FormationPlant& plant_of(int n) {
  static std::map<int, std::unique_ptr<sim::FormationPlant>> cache;
  auto& p = cache[n];
  if (!p) {
    std::vector<std::string> names;
    for (int i = 0; i < n; ++i) names.push_back("sc" + std::to_string(i + 1));
    p = std::make_unique<sim::FormationPlant>(sim::design_formation(line_of(n), weights_for(n), "reasonable"), names);
  }
  return *p;
}

const sim::DesignedFormation& designed(int n) { return plant_of(n).design(); }

/// A state off the nominal: the first craft 1 cm out, every attitude 1 mrad off.
Eigen::VectorXd perturbed_state(const sim::DesignedFormation& f) {
  Eigen::VectorXd z = Eigen::VectorXd::Zero(f.chart.size());
  z(f.chart.craft_offset(0)) = -0.01;
  for (int i = 0; i < f.model.craft_count(); ++i) z(f.chart.craft_offset(i) + 6) = 1e-3;
  return f.chart.state<double>(z, 100.0);
}

void BM_NCraftRightHandSide(benchmark::State& state) {
  const auto& f = designed(static_cast<int>(state.range(0)));
  const Eigen::VectorXd x = perturbed_state(f);
  model::NCraftWorkspace<double> workspace(f.model);
  Eigen::VectorXd xdot(f.model.state_size());
  for (auto _ : state) {
    f.model.state_derivative<double>(x, f.trim.input, xdot, workspace);
    benchmark::DoNotOptimize(xdot.data());
  }
}
BENCHMARK(BM_NCraftRightHandSide)->Arg(2)->Arg(3)->Arg(5)->Arg(8)->Arg(16);

/// The baseline in the same run: the allocating convenience form (a workspace and an output vector per call).
void BM_NCraftRightHandSideAllocating(benchmark::State& state) {
  const auto& f = designed(static_cast<int>(state.range(0)));
  const Eigen::VectorXd x = perturbed_state(f);
  for (auto _ : state) {
    Eigen::VectorXd xdot;
    f.model.state_derivative<double>(x, f.trim.input, xdot);
    benchmark::DoNotOptimize(xdot.data());
  }
}
BENCHMARK(BM_NCraftRightHandSideAllocating)->Arg(2)->Arg(3)->Arg(5)->Arg(8)->Arg(16);

void BM_NCraftJacobian(benchmark::State& state) {
  const auto& f = designed(static_cast<int>(state.range(0)));
  const Eigen::VectorXd x = perturbed_state(f);
  model::NCraftJacobianWorkspace workspace(f.model);
  Eigen::MatrixXd J(f.model.state_size(), f.model.state_size());
  for (auto _ : state) {
    f.model.state_jacobian(x, f.trim.input, J, workspace);
    benchmark::DoNotOptimize(J.data());
  }
}
BENCHMARK(BM_NCraftJacobian)->Arg(2)->Arg(3)->Arg(5)->Arg(8)->Arg(16);

void BM_FormationClosedLoopRightHandSide(benchmark::State& state) {
  const sim::FormationPlant& plant = plant_of(static_cast<int>(state.range(0)));
  const sim::OdeSystem system = plant.system();
  Eigen::VectorXd x = perturbed_state(plant.design()), xdot(system.size);
  for (auto _ : state) {
    system.rhs(100.0, x, xdot);
    benchmark::DoNotOptimize(xdot.data());
  }
}
BENCHMARK(BM_FormationClosedLoopRightHandSide)->Arg(2)->Arg(3)->Arg(5)->Arg(8)->Arg(16);

void BM_FormationTrimLinearizeDesign(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(sim::design_formation(line_of(n), weights_for(n), "reasonable"));
}
BENCHMARK(BM_FormationTrimLinearizeDesign)->Arg(2)->Arg(3)->Arg(5)->Arg(8)->Arg(16)->Unit(benchmark::kMillisecond);
// The documented maximum and the step below it: one design each (about 3 s and 23 s).
BENCHMARK(BM_FormationTrimLinearizeDesign)->Arg(32)->Arg(64)->Iterations(1)->Unit(benchmark::kMillisecond);

/// The design's stages apart: the trim's search, then the chart and linearization with its controllability test.
void BM_FormationTrim(benchmark::State& state) {
  const model::FormationTrimRequest request = line_of(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(model::trim_formation(request));
}
BENCHMARK(BM_FormationTrim)->Arg(8)->Arg(16)->Arg(32)->Arg(64)->Unit(benchmark::kMillisecond);

void BM_FormationLinearize(benchmark::State& state) {
  const model::FormationTrimRequest request = line_of(static_cast<int>(state.range(0)));
  const model::NCraftModel model(request.craft);
  const model::FormationTrim trim = model::trim_formation(request);
  const model::RotatingFrameChart chart = linear::formation_chart(model, trim);
  const Eigen::VectorXd input_scale = linear::formation_input_scale(model, trim);
  for (auto _ : state) benchmark::DoNotOptimize(linear::linearize_formation(chart, trim.input, input_scale));
}
BENCHMARK(BM_FormationLinearize)->Arg(8)->Arg(16)->Arg(32)->Arg(64)->Unit(benchmark::kMillisecond);

/// The two controllability tests on one linearization: the PBH test at every eigenvalue (the baseline) and the
/// staircase form, in the same run.
void controllability_of_line(benchmark::State& state, linear::ControllabilityTest test) {
  const linear::FormationLinearization& lin = designed(static_cast<int>(state.range(0))).linearization;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        linear::analyze_controllability(lin.A, lin.B, lin.reduced_scale, lin.input_scale, 1e-10, 1e-10, 1e-8, test));
  }
}
void BM_FormationControllabilityEveryEigenvalue(benchmark::State& state) {
  controllability_of_line(state, linear::ControllabilityTest::kEveryEigenvalue);
}
void BM_FormationControllabilityStaircase(benchmark::State& state) {
  controllability_of_line(state, linear::ControllabilityTest::kStaircase);
}
BENCHMARK(BM_FormationControllabilityEveryEigenvalue)->Arg(5)->Arg(8)->Arg(16)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FormationControllabilityStaircase)->Arg(5)->Arg(8)->Arg(16)->Arg(64)->Unit(benchmark::kMillisecond);

/// One closed-loop run: 10 minutes from the perturbed start, BDF with the exact Jacobian, rtol 1e-10.
void BM_FormationClosedLoopRun(benchmark::State& state) {
  const sim::FormationPlant& plant = plant_of(static_cast<int>(state.range(0)));
  const sim::DesignedFormation& f = plant.design();
  sim::RunOptions o;
  o.start = f.chart.deviation(perturbed_state(f), 100.0);
  o.horizon_s = 600.0;
  o.output_interval_s = 60.0;
  o.linear = false;
  long steps = 0;
  for (auto _ : state) {
    const sim::RunResult r = sim::run_closed_loop(plant, o);
    steps = r.statistics.steps;
    benchmark::DoNotOptimize(r.final_time_s);
  }
  state.counters["steps"] = static_cast<double>(steps);
}
BENCHMARK(BM_FormationClosedLoopRun)->Arg(2)->Arg(3)->Arg(5)->Arg(8)->Arg(16)->Unit(benchmark::kMillisecond);

}  // namespace
