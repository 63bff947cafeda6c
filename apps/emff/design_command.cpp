// `emff design`: LQR for the spinning array at a named cost level (paper Sec. IV.C-D, Tables 3-4, Eqs. 77-81).
#include <fmt/format.h>

#include <algorithm>
#include <iostream>
#include <limits>

#include "commands.hpp"
#include "emff/control/steady_spin_lqr.hpp"
#include "emff/ensemble/closed_loop_case.hpp"
#include "emff/io/formation_design_output.hpp"
#include "emff/io/json.hpp"
#include "emff/linear/linearize.hpp"
#include "emff/model/two_craft_model.hpp"

namespace emff::cli {
namespace {

struct DesignOptions {
  ScenarioOption scenario;
  std::string cost;
  bool json = false;
};

void print_formation_design(const io::FormationScenario& scenario, const sim::DesignedFormation& f) {
  const model::FormationTrim& t = f.trim;
  fmt::print("emff design: {} — formation \"{}\", {} spacecraft, cost level \"{}\"\n\n", scenario.source, scenario.name,
             scenario.craft.size(), f.design.cost_level);
  if (t.dipole_choice == "least norm") {
    fmt::print("Steady spin at {:.6g} rad/s (least-norm dipoles, {} of {} starts at the minimum)\n", t.spin_rate_rad_s,
               t.starts_at_minimum, t.starts);
  } else {
    fmt::print("Steady spin at {:.6g} rad/s (dipoles: {})\n", t.spin_rate_rad_s, t.dipole_choice);
  }
  if (t.family_dimension > 0) {
    fmt::print("  the dipoles that hold the array form a family of dimension {} about these (3N = {} components)\n",
               t.family_dimension, 3 * scenario.craft.size());
  } else if (t.family_dimension == 0) {
    fmt::print("  these dipoles are an isolated trim: no others nearby hold the array\n");
  }
  for (std::size_t i = 0; i < scenario.craft.size(); ++i) {
    fmt::print(
        "  {:<10} at ({:8.3f}, {:8.3f}, {:8.3f}) m  |μ| {:10.4e} A·m²  RW rates ({:.4g}, {:.4g}, {:.4g}) rad/s\n",
        scenario.craft[i].name, t.positions_m[i].x(), t.positions_m[i].y(), t.positions_m[i].z(),
        t.dipole_G_Am2[i].norm(), t.wheel_rate_rad_s[i].x(), t.wheel_rate_rad_s[i].y(), t.wheel_rate_rad_s[i].z());
  }
  fmt::print("  force residual {:.2e}, relative-equilibrium residual {:.2e}\n\n", t.force_residual,
             f.linearization.full.equilibrium_residual);
  const auto& lin = f.linearization;
  fmt::print(
      "Linearization: {} chart coordinates = {} designed + 6 centre of mass + {} wheel rates nothing depends on\n",
      f.chart.size(), lin.A.rows(), lin.dropped.size());
  const linear::ControllabilityReport& c = lin.controllability;
  if (c.test == linear::ControllabilityTest::kEveryEigenvalue) {
    fmt::print("  scaled PBH: {} ({} uncontrollable), Kalman rank {} of {}\n",
               c.controllable ? "controllable" : "NOT controllable", c.uncontrollable_eigenvalues.size(), c.rank,
               c.state_dimension);
  } else {
    fmt::print(
        "  scaled staircase form (SLICOT AB01ND; PBH at every eigenvalue only up to {} states): {} (controllable "
        "subspace {} of {})\n",
        linear::kEveryEigenvalueStateLimit, c.controllable ? "controllable" : "NOT controllable", c.rank,
        c.state_dimension);
  }
  // Which weights the scenario gave, and which follow from the array (Bryson's rule).
  std::size_t derived = 0, families = 0;
  for (const auto& g : f.weights.given) {
    for (bool given : g) derived += !given, ++families;
  }
  if (derived == 0) {
    fmt::print("  weights: the scenario's ([control.weights], [spacecraft.weights])\n");
  } else {
    fmt::print(
        "  weights: {} of {} weight families from the array (Bryson's rule: 10 % of each craft's spacing, that over "
        "1/Ω, 0.1 rad, its trim dipole, {:g} N·m motors or their limits; docs/n-craft-control.md), the rest the "
        "scenario's; `--json` lists them\n",
        derived, families, control::kDefaultMotorTorque_Nm);
  }
  fmt::print("  Riccati relative residual {:.3e}, accounting error {:.2e}\n\n", f.design.lqr.relative_residual,
             f.design.accounting_error);
  const Eigen::VectorXcd& e = f.design.lqr.closed_loop_eigenvalues;
  double slowest = -std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < e.size(); ++i) slowest = std::max(slowest, e(i).real());
  fmt::print(
      "Closed loop: {} designed eigenvalues, slowest real part {:.4e} 1/s; the centre of mass keeps 0, 0, ±iΩ, "
      "±iΩ and each dropped wheel rate 0\n",
      e.size(), slowest);
}

void print_text(const io::PairScenario& scenario, const control::SteadySpinLqr& d) {
  fmt::print("emff design: {} — cost level \"{}\"\n\n", scenario.source, d.cost_level);
  fmt::print("Riccati solution (SLICOT SB02OD, physically scaled and balanced)\n");
  fmt::print("  relative residual        {:.3e}  (bar 1e-10)\n", d.lqr.relative_residual);
  fmt::print("  symmetry error of P      {:.3e}\n", d.lqr.symmetry_error);
  fmt::print("  reciprocal condition     {:.3e}  (SLICOT RCOND)\n\n", d.lqr.reciprocal_condition);
  fmt::print("Gain K (12×18, Δu = −K Δx): largest |K| of each input row\n");
  for (int i = 0; i < model::kNumInputs; ++i) {
    Eigen::Index column = 0;
    const double largest = d.lqr.K.row(i).cwiseAbs().maxCoeff(&column);
    fmt::print("  {:<6} R = {:<8.1e} max |K| = {:.3e} on {}\n", model::input_name(i), d.R(i, i), largest,
               linear::paper_state_name(static_cast<int>(column)));
  }
  std::vector<std::complex<double>> e(d.lqr.closed_loop_eigenvalues.data(),
                                      d.lqr.closed_loop_eigenvalues.data() + d.lqr.closed_loop_eigenvalues.size());
  std::sort(e.begin(), e.end(),
            [](auto a, auto b) { return a.real() > b.real() || (a.real() == b.real() && a.imag() > b.imag()); });
  fmt::print("\nClosed-loop eigenvalues of A − BK (1/s), slowest first\n");
  for (const auto& v : e) fmt::print("  {:>14.6e} {:+14.6e}i\n", v.real(), v.imag());
  fmt::print("  stable: {} (slowest real part {:.3e} 1/s)\n", e.front().real() < 0 ? "yes" : "no", e.front().real());
}

}  // namespace

void register_design(CLI::App& app) {
  auto options = std::make_shared<DesignOptions>();
  CLI::App* cmd = app.add_subcommand(
      "design",
      "LQR design at a cost level (paper Sec. IV.C-D, Tables 3-4); on a closed-loop formation scenario (a [spin] "
      "table) the N-craft trim, reduced design and its mode accounting");
  add_scenario_option(cmd, options->scenario);
  cmd->add_option("--cost", options->cost,
                  "Cost level: cheap, reasonable, expensive, or one the scenario defines "
                  "(default: the scenario's default_cost_level)");
  cmd->add_flag("--json", options->json, "Print one JSON object on stdout instead of the text report");
  cmd->callback([options] {
    io::Scenario scenario = load_scenario_option(options->scenario);
    const ensemble::ClosedLoopCase c = ensemble::prepare_case(std::move(scenario), options->cost);
    if (const io::FormationScenario* formation = c.scenario.formation()) {
      if (options->json) {
        std::cout << io::formation_design_to_json(*formation, *c.formation).dump(2) << "\n";
      } else {
        print_formation_design(*formation, *c.formation);
      }
      return;
    }
    if (options->json) {
      nlohmann::json j = io::lqr_design_to_json(c.pair->design);
      j["scenario"] = c.scenario.common().source;
      std::cout << j.dump(2) << "\n";
    } else {
      print_text(*c.scenario.pair(), c.pair->design);
    }
  });
}

}  // namespace emff::cli
