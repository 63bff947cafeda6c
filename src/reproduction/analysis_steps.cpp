// The paper's analyses as steps of `emff reproduce`: parameters (Tables 2-4), trim and spectrum (Sec. III.B-IV.B),
// the LQR designs (Sec. IV.C-D), the independent N-craft model and the coil sizing (Sec. VI).
#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "emff/linear/rotating_frame_linearization.hpp"
#include "emff/model/two_craft_mapping.hpp"
#include "emff/physics/constants.hpp"
#include "emff/reproduction/reference_values.hpp"
#include "emff/reproduction/steps.hpp"
#include "emff/sim/cancellation.hpp"
#include "emff/sim/paper_law_on_n_craft_model.hpp"
#include "emff/sizing/coil_sizing.hpp"

namespace emff::reproduction {

std::string paper_level(const io::PairScenario& scenario) {
  return scenario.lqr.cost_levels.count("reasonable") ? "reasonable" : scenario.default_cost_level;
}

bool has_offset(const io::PairScenario& scenario, double percent) {
  return std::count(scenario.offsets_percent.begin(), scenario.offsets_percent.end(), percent) > 0;
}

ParametersStep parameters_step(const Context& context) {
  const io::PairScenario& scenario = context.scenario;
  const model::CraftParameters& c = scenario.parameters.craft_a;
  const double r0 = scenario.parameters.radius_m;
  ParametersStep step;
  auto& rows = step.comparisons;
  rows.push_back(compare(reference("table2_r0"), r0));
  rows.push_back(compare(reference("table2_mA"), c.body_mass_kg));
  rows.push_back(compare(reference("table2_mD"), c.wheel_mass_kg));
  rows.push_back(compare(reference("table2_I3A"), c.body_inertia_kg_m2[2]));
  rows.push_back(compare(reference("table2_I1A"), c.body_inertia_kg_m2[0]));
  rows.push_back(compare(reference("table2_I3D"), c.wheel_inertia_kg_m2[2]));
  rows.push_back(compare(reference("table2_I1D"), c.wheel_inertia_kg_m2[0]));
  rows.push_back(compare(reference("table2_spin"), scenario.parameters.spin_rate_rad_s));
  const control::LqrWeights paper_weights = control::paper_lqr_weights();
  const bool same_q = (scenario.lqr.state_weight - paper_weights.state_weight).norm() == 0.0;
  const bool same_r = (scenario.lqr.input_weight - paper_weights.input_weight).norm() == 0.0;
  rows.push_back(compare_claim(reference("table3_weights"), same_q ? "as Table 3" : "changed", same_q));
  rows.push_back(compare_claim(reference("table4_weights"), same_r ? "as Table 4" : "changed", same_r));
  rows.push_back(compare(reference("offset_10pct_m"), 0.10 * r0));
  rows.push_back(compare(reference("offset_35pct_m"), 0.35 * r0));
  return step;
}

SpectrumStep spectrum_step(const Context& context) {
  const model::TwoCraftParameters& p = context.scenario.parameters;
  SpectrumStep step;
  step.open_loop = linear::analyze_open_loop(context.model);
  const model::SteadySpin& trim = step.open_loop.linearization.trim;
  const double m = p.craft_a.total_mass_kg(), r0 = p.radius_m, spin = p.spin_rate_rad_s;
  const double I3A = p.craft_a.body_inertia_kg_m2[2], I3D = p.craft_a.wheel_inertia_kg_m2[2];
  const double mu0 = physics::kVacuumPermeability_T_m_per_A;
  auto& rows = step.comparisons;
  rows.push_back(compare(reference("eq49_dipole"), trim.dipole_Am2,
                         std::sqrt(m * 32 * std::numbers::pi * std::pow(r0, 5) * spin * spin / (3 * mu0))));
  rows.push_back(compare(reference("eq56_wheel_rate"), trim.wheel_rate_rad_s,
                         p.wheel_stores_momentum ? -spin * (I3A + I3D + m * r0 * r0) / I3D : 0.0));
  // Eqs. 72-74 for this scenario (I3A + I3D when RW-3 is lumped into the body).
  const double a = m * r0 * r0, I = p.wheel_stores_momentum ? I3A : I3A + I3D;
  const double root = std::sqrt((a + 2 * I) * (a + 2 * I) + 16 * I * I);
  step.eq73 = std::abs(spin) * std::sqrt((-a + root) / (2 * I));
  step.eq74 = std::abs(spin) * std::sqrt((a + root) / (2 * I));
  const double eq72_printed = std::abs(r0 * spin) * std::sqrt(m / (3 * p.craft_a.body_inertia_kg_m2[1]));
  const double eq72_corrected = std::abs(r0 * spin) * std::sqrt(m / (3 * I));
  double largest_real = -INFINITY, nearest74 = INFINITY, nearest72 = INFINITY, nearest_printed72 = INFINITY;
  for (const auto& mode : step.open_loop.modes.modes) {
    const auto e = mode.eigenvalue;
    largest_real = std::max(largest_real, e.real());
    if (std::abs(e.imag() - step.eq74) < std::abs(nearest74 - step.eq74)) nearest74 = e.imag();
    if (std::abs(e.imag() - eq72_corrected) < std::abs(nearest72 - eq72_corrected)) nearest72 = e.imag();
    if (std::abs(e.imag() - eq72_printed) < std::abs(nearest_printed72 - eq72_printed)) nearest_printed72 = e.imag();
  }
  rows.push_back(compare(reference("eq73_unstable"), largest_real, step.eq73));
  rows.push_back(compare(reference("eq74_oscillation"), nearest74, step.eq74));
  rows.push_back(compare(reference("eq72_as_printed"), nearest_printed72, eq72_printed));
  rows.push_back(compare(reference("eq72_corrected"), nearest72, eq72_corrected));
  using linear::ModeClass;
  const auto& modes = step.open_loop.modes;
  const int zero = modes.count(ModeClass::kZero), unstable = modes.count(ModeClass::kUnstableReal);
  const int stable = modes.count(ModeClass::kStableReal), axis = modes.count(ModeClass::kOscillatory);
  rows.push_back(compare_claim(reference("spectrum_shape"), fmt::format("{}, {}, {}, {}", zero, unstable, stable, axis),
                               zero == 2 && unstable == 1 && stable == 1 && axis == 14));
  rows.push_back(compare(reference("eq76_rank"), step.open_loop.controllability.rank));
  return step;
}

DesignsStep designs_step(const Context& context, const linear::Linearization& linearization) {
  DesignsStep step;
  for (const auto& level : control::level_names(context.scenario.lqr)) {
    try {
      const control::SteadySpinLqr& d =
          step.designs.emplace(level, control::design_steady_spin_lqr(linearization, context.scenario.lqr, level))
              .first->second;
      const double slowest = d.lqr.closed_loop_eigenvalues.real().maxCoeff();
      step.comparisons.push_back(compare_claim(reference("closed_loop_stable_{level}", level), slowest, slowest < 0));
      step.comparisons.push_back(compare_claim(reference("riccati_residual_{level}", level), d.lqr.relative_residual,
                                               d.lqr.relative_residual <= 1e-10));
    } catch (const sim::Cancelled&) {
      throw;
    } catch (const std::exception& e) {  // this level's weights cannot be designed for: the others still can
      step.failures.push_back({"LQR designs", level, std::nullopt, "", e.what()});
      step.comparisons.push_back(not_computed(reference("closed_loop_stable_{level}", level), e.what()));
    }
  }
  return step;
}

NCraftStep n_craft_step(const Context& context, const SpectrumStep& spectrum, const control::SteadySpinLqr* design) {
  const model::TwoCraftParameters& p = context.scenario.parameters;
  NCraftStep step;
  const model::RotatingFrameChart chart = model::paper_steady_spin_chart(p);
  const model::SteadySpin trim = model::steady_spin(p);
  const linear::RotatingFrameLinearization lin =
      linear::linearize_in_rotating_frame(chart, model::to_n_craft_input(trim.input()));
  // Eigenvalues of the scaled A (r0, Ω r0, 1 rad, Ω per coordinate): similar to A, better conditioned.
  const double spin = std::abs(p.spin_rate_rad_s);
  const Eigen::VectorXd scale = chart.natural_scales(p.radius_m);
  const Eigen::MatrixXd scaled = scale.cwiseInverse().asDiagonal() * lin.A * scale.asDiagonal();
  step.eigenvalues = Eigen::EigenSolver<Eigen::MatrixXd>(scaled, false).eigenvalues();
  step.states = chart.size();
  step.equilibrium_residual = lin.equilibrium_residual;
  double largest_real = -INFINITY, nearest74 = INFINITY;
  int at_zero = 0, at_plus_spin = 0, at_minus_spin = 0;
  const double cluster = 1e-2 * spin;  // multiple (defective) eigenvalues are counted within a radius
  for (const auto& e : step.eigenvalues) {
    largest_real = std::max(largest_real, e.real());
    if (std::abs(e.imag() - spectrum.eq74) < std::abs(nearest74 - spectrum.eq74)) nearest74 = e.imag();
    at_zero += std::abs(e) < cluster;
    at_plus_spin += std::abs(e - std::complex<double>(0, spin)) < cluster;
    at_minus_spin += std::abs(e + std::complex<double>(0, spin)) < cluster;
  }
  step.comparisons.push_back(compare(reference("n_craft_eq73"), largest_real, spectrum.eq73));
  step.comparisons.push_back(compare(reference("n_craft_eq74"), nearest74, spectrum.eq74));
  step.comparisons.push_back(compare_claim(reference("n_craft_extra_modes"),
                                           fmt::format("{}, {}, {}", at_zero, at_plus_spin, at_minus_spin),
                                           at_zero == 6 && at_plus_spin == 4 && at_minus_spin == 4));
  if (!design) return step;
  // The 10 % run on both models at the scenario's tolerance and at a hundredth of it. The difference must be small
  // (1e-6, scaled) and shrink with the tolerance: a model difference δ would not shrink, so δ is at most the
  // difference at rtol/100. (A factor of 10 is not enough: at the 1e-7 level the difference depends on each run's
  // step sequence, and the seeded perturbation's nutation makes that visible.)
  const auto plant = pair_plant(context, context.model, spectrum.open_loop.linearization, design->lqr.K);
  for (double factor : {1.0, 0.01}) {
    sim::RunOptions o = context.base;
    o.start = sim::InitialDeviation::radial(0.10 * p.radius_m).values;
    o.linear = false;
    o.integrator.relative_tolerance = std::max(1e-14, context.base.integrator.relative_tolerance * factor);
    const sim::RunResult paper_run = sim::run_closed_loop(*plant, o);
    if (paper_run.outcome.solver_failed()) {  // nothing to compare the free model with
      const std::string cause = fmt::format("the paper model's 10 % run at rtol {:g} could not be finished: {}",
                                            o.integrator.relative_tolerance, paper_run.outcome.solver_message);
      step.failures.push_back({"independent N-craft model", design->cost_level, 10.0, "radial", cause});
      step.comparisons.push_back(not_computed(reference("n_craft_run10", design->cost_level), cause));
      return step;
    }
    const sim::FormulationComparison run =
        sim::compare_with_n_craft_model(plant->loop(), paper_run.times_s, paper_run.states,
                                        o.integrator.relative_tolerance, o.integrator.max_wall_time_s);
    step.runs.push_back({o.integrator.relative_tolerance, run.ok, run.max_scaled_difference,
                         run.max_dependent_b_offset_m, run.wall_time_s, run.statistics.steps});
    if (!run.ok) {  // the free model's run could not be finished (a step or wall-time cap): it decides nothing
      const std::string cause = fmt::format("the N-craft model's 10 % run at rtol {:g} could not be finished: {}",
                                            o.integrator.relative_tolerance, run.message);
      step.failures.push_back({"independent N-craft model", design->cost_level, 10.0, "radial", cause});
      step.comparisons.push_back(not_computed(reference("n_craft_run10", design->cost_level), cause));
      return step;
    }
  }
  const double before = step.runs[0].max_scaled_difference, after = step.runs[1].max_scaled_difference;
  step.comparisons.push_back(compare_claim(
      reference("n_craft_run10", design->cost_level), fmt::format("{:.2e} → {:.2e}", before, after),
      after < 0.5 * before && after <= 1e-6,
      fmt::format("Same gain, same initial state; scaled by r0, 1 rad, r0 φ̇0, φ̇0 and the RW-3 rate. B stays at −r_A to "
                  "{:.1e} m in the free model.",
                  step.runs[0].max_dependent_b_offset_m)));
  return step;
}

SizingStep sizing_step() {
  SizingStep step;
  step.technology_A_m_per_kg = sizing::kPaperWireTechnology_A_m_per_kg;
  step.mass_radius_kg_m = {10.0, 30.0, 60.0, 100.0};
  step.technology_factors = {1.0, 3.0};
  const int n = 201;
  const auto designs = static_cast<Eigen::Index>(step.mass_radius_kg_m.size());
  step.force_N.resize(n, 2 * designs);
  for (int i = 0; i < n; ++i) {
    const double d = 5.0 * std::pow(200.0 / 5.0, i / 200.0);  // 5 m to 200 m, logarithmically (Fig. 12's range)
    step.separations_m.push_back(d);
    for (Eigen::Index f = 0; f < 2; ++f) {
      for (Eigen::Index m = 0; m < designs; ++m) {
        const double tech = step.technology_factors[static_cast<std::size_t>(f)] * step.technology_A_m_per_kg;
        const double mr = step.mass_radius_kg_m[static_cast<std::size_t>(m)];
        step.force_N(i, f * designs + m) = sizing::axial_force_N(tech, mr, mr, d);
      }
    }
  }
  step.example_force_N = 0.01;
  step.example_mass_radius_kg_m = 30.0;
  step.separation_today_m = sizing::separation_for_force_m(step.technology_A_m_per_kg, 30.0, 0.01);
  step.separation_3x_m = sizing::separation_for_force_m(3 * step.technology_A_m_per_kg, 30.0, 0.01);
  step.comparisons.push_back(compare(reference("coil_43m"), step.separation_today_m));
  step.comparisons.push_back(compare(reference("coil_77m"), step.separation_3x_m));
  // The coils by which the paper judges its runs (Sec. V): the same coil the saturation step limits the runs to.
  step.comparisons.push_back(
      compare(reference("coil_1e5"), sizing::dipole_capability(paper_hardware().coil)->max_dipole_Am2));
  std::vector<double> grid;
  for (int i = 0; i < 61; ++i) grid.push_back(2.2 * std::pow(200.0 / 2.2, i / 60.0));
  step.near_field_axial = sizing::far_field_errors(sizing::CoilArrangement::kAxial, grid);
  step.near_field_equatorial = sizing::far_field_errors(sizing::CoilArrangement::kEquatorial, grid);
  for (std::size_t k = 0; k < kFarFieldErrorFractions.size(); ++k) {
    step.axial_crossings_over_radius[k] =
        sizing::separation_for_far_field_error(sizing::CoilArrangement::kAxial, kFarFieldErrorFractions[k]);
    step.equatorial_crossings_over_radius[k] =
        sizing::separation_for_far_field_error(sizing::CoilArrangement::kEquatorial, kFarFieldErrorFractions[k]);
  }
  return step;
}

}  // namespace emff::reproduction
