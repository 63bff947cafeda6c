// A small analysis with emff's C++ library: the steady spin of a scenario (the paper's, or a file given as the first
// argument), its open-loop spectrum and controllability, the LQR design at each cost level, and a closed-loop run from
// an attitude error. Exit status 0 when every design converges from it.
#include <algorithm>
#include <cstdio>
#include <emff/control/steady_spin_lqr.hpp>
#include <emff/io/scenario.hpp>
#include <emff/linear/open_loop.hpp>
#include <emff/model/steady_spin.hpp>
#include <emff/sim/closed_loop_run.hpp>
#include <emff/sim/pair_plant.hpp>
#include <emff/version.hpp>
#include <exception>
#include <stdexcept>

int main(int argc, char** argv) {
  try {
    const emff::io::Scenario any =
        argc > 1 ? emff::io::load_scenario(argv[1]) : emff::io::Scenario(emff::io::paper_scenario());
    if (any.pair() == nullptr) {
      throw std::invalid_argument(any.common().source + " is a formation scenario; this example analyses the pair");
    }
    const emff::io::PairScenario& scenario = *any.pair();
    const emff::model::TwoCraftModel model(scenario.parameters);
    const emff::model::SteadySpin trim = emff::model::steady_spin(scenario.parameters);
    std::printf("emff %s: %s\n", emff::kVersion, scenario.source.c_str());
    std::printf("  steady spin: r0 %.3f m, dipole %.1f A·m², RW-3 %.0f rpm\n", trim.radius_m, trim.dipole_Am2,
                trim.wheel_rate_rpm());

    const emff::linear::OpenLoopAnalysis open_loop = emff::linear::analyze_open_loop(model);
    const Eigen::VectorXcd eigenvalues = open_loop.linearization.A.eigenvalues();
    const double largest = eigenvalues.real().maxCoeff();
    std::printf("  open loop: largest Re λ %.4e 1/s (%s), controllable: %s\n", largest,
                largest > 0 ? "unstable" : "stable", open_loop.controllability.controllable ? "yes" : "no");

    bool all_converged = true;
    for (const std::string& level : emff::control::level_names(scenario.lqr)) {
      const auto design = emff::control::design_steady_spin_lqr(open_loop.linearization, scenario.lqr, level);
      // The paper's closed loop behind the engine's plant interface; run_closed_loop takes a formation's plant alike.
      const emff::sim::PairPlant plant(model, open_loop.linearization, design.lqr.K, scenario.limits);
      emff::sim::RunOptions options = scenario.simulation;
      options.start = plant.start({{"alpha1", 0.05}});  // a 0.05 rad tilt of craft A (about 2.9°)
      options.horizon_s = 7200.0;
      options.linear = false;
      const emff::sim::RunResult run = emff::sim::run_closed_loop(plant, options);
      std::printf("  %-10s slowest closed-loop Re λ %.4e 1/s; from α1 = 0.05 rad: %s", level.c_str(),
                  design.lqr.closed_loop_eigenvalues.real().maxCoeff(), emff::sim::to_string(run.outcome.verdict));
      if (run.outcome.settling_time_s) std::printf(", settled in %.0f s", *run.outcome.settling_time_s);
      std::printf(" (%ld steps)\n", run.statistics.steps);
      all_converged = all_converged && run.outcome.converged();
    }
    return all_converged ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "spin_analysis: %s\n", e.what());
    return 2;
  }
}
