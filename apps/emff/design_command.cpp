// `emff design`: LQR for the spinning array at a named cost level (paper Sec. IV.C-D, Tables 3-4, Eqs. 77-81).
#include <fmt/format.h>

#include <algorithm>
#include <iostream>

#include "commands.hpp"
#include "emff/control/steady_spin_lqr.hpp"
#include "emff/io/json.hpp"
#include "emff/linear/linearize.hpp"
#include "emff/model/two_craft_model.hpp"
#include "formation_control_commands.hpp"

namespace emff::cli {
namespace {

struct DesignOptions {
  ScenarioOption scenario;
  std::string cost;
  bool json = false;
};

void print_text(const io::Scenario& scenario, const control::SteadySpinLqr& d) {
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
    if (options->scenario.given() && names_formation_scenario(options->scenario.path)) {
      design_formation_scenario(options->scenario, options->cost, options->json);
      return;
    }
    const io::Scenario scenario = load_scenario_option(options->scenario);
    const model::TwoCraftModel model(scenario.parameters);
    const linear::Linearization linearization = linear::linearize_about_steady_spin(model, 0.0);
    const std::string level = options->cost.empty() ? scenario.default_cost_level : options->cost;
    const control::SteadySpinLqr design = control::design_steady_spin_lqr(linearization, scenario.lqr, level);
    if (options->json) {
      nlohmann::json j = io::lqr_design_to_json(design);
      j["scenario"] = scenario.source;
      std::cout << j.dump(2) << "\n";
    } else {
      print_text(scenario, design);
    }
  });
}

}  // namespace emff::cli
