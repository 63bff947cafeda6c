#include "emff/io/paper_reproduction.hpp"

#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <tuple>

#include "emff/control/steady_spin_lqr.hpp"
#include "emff/io/atomic_file.hpp"
#include "emff/io/digest.hpp"
#include "emff/io/json.hpp"
#include "emff/io/simulation_output.hpp"
#include "emff/linear/open_loop.hpp"
#include "emff/linear/rotating_frame_linearization.hpp"
#include "emff/model/two_craft_mapping.hpp"
#include "emff/physics/constants.hpp"
#include "emff/sim/n_craft_closed_loop.hpp"
#include "emff/sim/stability_boundary.hpp"
#include "emff/sizing/coil_sizing.hpp"
#include "emff/version.hpp"
#include "reproduction_closed_loop.hpp"
#include "reproduction_comparisons.hpp"

namespace emff::io {
namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;
using detail::claim;
using detail::Comparison;
using detail::numeric;
using detail::to_json;

std::string csv_eigenvalues(const linear::ModalAnalysis& modes) {
  std::string out = "re,im,class\n";
  for (const auto& m : modes.modes) {
    out += fmt::format("{:.17g},{:.17g},{}\n", m.eigenvalue.real(), m.eigenvalue.imag(),
                       linear::to_string(m.classification));
  }
  return out;
}

/// The paper's numbers again from emff's second formulation, the N-craft model (docs/n-craft-model.md): its
/// rotating-frame spectrum against Eqs. 73-74 and the expected extra modes, and the "reasonable" 10 % run repeated
/// on it under the same gain (when the scenario defines that level). Appends the comparisons; returns the data for
/// summary.json.
json n_craft_cross_check(const model::TwoCraftParameters& p, double eq73, double eq74, const sim::ClosedLoop* loop,
                         const linear::Linearization& linearization, const sim::SimulationOptions& options,
                         std::vector<Comparison>& comparisons) {
  const std::string section = "n_craft";
  const model::RotatingFrameChart chart = model::paper_steady_spin_chart(p);
  const model::SteadySpin trim = model::steady_spin(p);
  const linear::RotatingFrameLinearization lin =
      linear::linearize_in_rotating_frame(chart, model::to_n_craft_input(trim.input()));
  // Eigenvalues of the scaled A (r0, Ω r0, 1 rad, Ω per coordinate): similar to A, better conditioned.
  const double spin = std::abs(p.spin_rate_rad_s);
  const Eigen::VectorXd scale = chart.natural_scales(p.radius_m);
  const Eigen::MatrixXd scaled = scale.cwiseInverse().asDiagonal() * lin.A * scale.asDiagonal();
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(scaled, false).eigenvalues();
  double largest_real = -INFINITY, nearest74 = INFINITY;
  int at_zero = 0, at_plus_spin = 0, at_minus_spin = 0;
  const double cluster = 1e-2 * spin;  // multiple (defective) eigenvalues are counted within a radius
  json eigenvalues = json::array();
  for (const auto& e : ev) {
    eigenvalues.push_back({e.real(), e.imag()});
    largest_real = std::max(largest_real, e.real());
    if (std::abs(e.imag() - eq74) < std::abs(nearest74 - eq74)) nearest74 = e.imag();
    at_zero += std::abs(e) < cluster;
    at_plus_spin += std::abs(e - std::complex<double>(0, spin)) < cluster;
    at_minus_spin += std::abs(e + std::complex<double>(0, spin)) < cluster;
  }
  comparisons.push_back(numeric("n_craft_eq73", section, "unstable eigenvalue of the N-craft model (rotating frame)",
                                "1/s", eq73, "Eq. 73 evaluated for the scenario", largest_real, 1e-8));
  comparisons.push_back(numeric("n_craft_eq74", section, "in-plane oscillation of the N-craft model", "rad/s", eq74,
                                "Eq. 74 evaluated for the scenario", nearest74, 1e-8));
  comparisons.push_back(claim(
      "n_craft_extra_modes", section, "eigenvalues at 0, +iφ̇0, −iφ̇0 (N-craft model, 26 states)",
      "6, 4, 4: the paper's 2, 2, 2 plus the RW-3 rates (0, 0) and the free centre of mass (0, 0, ±iφ̇0 twice)",
      fmt::format("{}, {}, {}", at_zero, at_plus_spin, at_minus_spin),
      at_zero == 6 && at_plus_spin == 4 && at_minus_spin == 4,
      "The paper's linearization embeds exactly in the N-craft model's; the rest is the centre of mass, which the "
      "paper fixes (docs/n-craft-model.md §4)."));
  json out = {
      {"states", chart.size()}, {"eigenvalues", eigenvalues}, {"equilibrium_residual", lin.equilibrium_residual}};
  if (loop) {
    // The run on both models at the scenario's tolerance and at a hundredth of it. The difference must be small (1e-6,
    // scaled) and shrink with the tolerance: a model difference δ would not shrink, so δ is at most the difference
    // at rtol/100. (A factor of 10 is not enough: at the 1e-7 level the difference depends on each run's step
    // sequence, and the seeded perturbation's nutation makes that visible.)
    json runs = json::array();
    double difference[2] = {0.0, 0.0};
    bool ok = true;
    for (int k = 0; k < 2; ++k) {
      sim::SimulationOptions o = options;
      o.initial = sim::InitialDeviation::radial(0.10 * p.radius_m);
      o.linear = false;
      o.integrator.relative_tolerance = std::max(1e-14, options.integrator.relative_tolerance * (k == 0 ? 1.0 : 0.01));
      const sim::SimulationResult paper_run = sim::simulate_closed_loop(*loop, linearization, o);
      const sim::FormulationComparison run =
          sim::compare_with_n_craft_model(*loop, paper_run.times_s, paper_run.nonlinear_state,
                                          o.integrator.relative_tolerance);
      ok = ok && run.ok && !paper_run.outcome.solver_failed();
      difference[k] = run.max_scaled_difference;
      runs.push_back({{"relative_tolerance", o.integrator.relative_tolerance},
                      {"ok", run.ok},
                      {"max_scaled_difference", run.max_scaled_difference},
                      {"max_dependent_b_offset_m", run.max_dependent_b_offset_m},
                      {"wall_time_s", run.wall_time_s},
                      {"steps", run.statistics.steps}});
    }
    comparisons.push_back(claim(
        "n_craft_run10", section,
        "10 % run (reasonable) on the N-craft model: max scaled difference from the paper model, at rtol and rtol/100",
        "≤ 1e-6 and shrinking with the tolerance", json(fmt::format("{:.2e} → {:.2e}", difference[0], difference[1])),
        ok && difference[1] < 0.5 * difference[0] && difference[1] <= 1e-6,
        fmt::format("Same gain, same initial state; scaled by r0, 1 rad, r0 φ̇0, φ̇0 and the RW-3 rate. B stays at −r_A "
                    "to {:.1e} m in the free model.",
                    runs[0]["max_dependent_b_offset_m"].get<double>())));
    out["run10"] = runs;
  }
  return out;
}

}  // namespace

namespace {

ReproductionResult reproduce_into(const Scenario& scenario, const ReproductionOptions& options,
                                  const std::filesystem::path& staging) {
  const auto start = Clock::now();
  ReproductionResult result;
  result.out = options.out;
  const std::filesystem::path out = options.out;
  std::filesystem::remove_all(staging);
  std::filesystem::create_directories(staging / "data");

  json steps = json::array();
  auto step = [&](const std::string& name, auto&& body) {
    if (options.progress) options.progress(name);
    const auto t0 = Clock::now();
    body();
    steps.push_back({{"name", name}, {"wall_time_s", std::chrono::duration<double>(Clock::now() - t0).count()}});
  };

  std::vector<Comparison> comparisons;
  json summary;
  summary["emff_version"] = kVersion;
  summary["scenario"] = {{"source", scenario.source}, {"sha256", sha256_hex(scenario.text)}};

  const model::TwoCraftModel model(scenario.parameters);
  const auto& p = scenario.parameters;
  const double m = p.craft_a.total_mass_kg(), r0 = p.radius_m, spin = p.spin_rate_rad_s;
  const double I3A = p.craft_a.body_inertia_kg_m2[2], I3D = p.craft_a.wheel_inertia_kg_m2[2];
  linear::OpenLoopAnalysis open_loop;

  // --- The paper's inputs (Tables 2-4, the runs): shown beside the scenario's so a changed scenario is visible ------
  {
    const auto& c = p.craft_a;
    const double rev_per_2h = 2.0 * std::numbers::pi / 7200.0;
    const std::vector<std::tuple<std::string, std::string, std::string, double, double>> table2 = {
        {"table2_r0", "nominal array radius r0", "m", 7.5, r0},
        {"table2_mA", "spacecraft mass m_A", "kg", 600.0, c.body_mass_kg},
        {"table2_mD", "reaction wheel mass m_D", "kg", 8.9, c.wheel_mass_kg},
        {"table2_I3A", "spacecraft inertia about z, I3A", "kg·m²", 10.0, c.body_inertia_kg_m2[2]},
        {"table2_I1A", "spacecraft inertia about the radial axis, I1A = I2A", "kg·m²", 7.0, c.body_inertia_kg_m2[0]},
        {"table2_I3D", "wheel inertia about z, I3D", "kg·m²", 0.1, c.wheel_inertia_kg_m2[2]},
        {"table2_I1D", "wheel inertia about the radial axis, I1D = I2D", "kg·m²", 0.08, c.wheel_inertia_kg_m2[0]},
        {"table2_spin", "nominal array spin rate (1 rev / 2 h)", "rad/s", rev_per_2h, spin}};
    for (const auto& [id, quantity, unit, paper_value, ours] : table2) {
      comparisons.push_back(numeric(id, "Parameters", quantity, unit, paper_value, "Table 2", ours, 1e-12,
                                    "An input: differs only if the scenario changed it."));
    }
    const control::LqrWeights paper_weights = control::paper_lqr_weights();
    const bool same_q = (scenario.lqr.state_weight - paper_weights.state_weight).norm() == 0.0;
    const bool same_r = (scenario.lqr.input_weight - paper_weights.input_weight).norm() == 0.0;
    comparisons.push_back(claim("table3_weights", "Parameters", "state penalties (Table 3)", "Table 3",
                                same_q ? "as Table 3" : "changed", same_q,
                                "An input: differs only if the scenario changed it."));
    comparisons.push_back(claim("table4_weights", "Parameters", "\"reasonable\" actuator penalties (Table 4)",
                                "Table 4", same_r ? "as Table 4" : "changed", same_r,
                                "An input: differs only if the scenario changed it."));
    for (const auto& [percent, meters, text] : std::vector<std::tuple<double, double, std::string>>{
             {10.0, 0.75, "0.75 m (Sec. V)"}, {35.0, 2.6, "~2.6 m (Sec. V)"}}) {
      comparisons.push_back(numeric(fmt::format("offset_{:g}pct_m", percent), "Parameters",
                                    fmt::format("{:g} % radial offset in metres", percent), "m", meters, text,
                                    percent / 100.0 * r0, percent == 35.0 ? 0.05 : 1e-12,
                                    percent == 35.0 ? "The paper rounds 2.625 m to ~2.6 m." : ""));
    }
  }

  // --- Trim, spectrum, controllability (Sec. III.B-IV.B) ---------------------------------------------------------
  double eq73 = 0.0, eq74 = 0.0;  // the closed forms, also checked against the N-craft model below
  step("trim, open-loop spectrum and controllability", [&] {
    open_loop = linear::analyze_open_loop(model);
    const auto& trim = open_loop.linearization.trim;
    json ol = open_loop_to_json(open_loop);
    summary["trim"] = ol["nominal"];
    summary["open_loop"] = {{"eigenvalues", ol["eigenvalues"]}, {"modes", ol["modes"]}};
    summary["controllability"] = ol["controllability"];
    write_file_atomically(staging / "data" / "open_loop_eigenvalues.csv", csv_eigenvalues(open_loop.modes));

    const double mu0 = physics::kVacuumPermeability_T_m_per_A;
    comparisons.push_back(numeric("eq49_dipole", "Trim", "nominal dipole μA1,0 = μB1,0", "A·m²",
                                  std::sqrt(m * 32 * std::numbers::pi * std::pow(r0, 5) * spin * spin / (3 * mu0)),
                                  "Eq. 49 evaluated for the scenario", trim.dipole_Am2, 1e-12));
    comparisons.push_back(numeric("eq56_wheel_rate", "Trim", "RW-3 rate δ̇3,0 = ε̇3,0", "rad/s",
                                  p.wheel_stores_momentum ? -spin * (I3A + I3D + m * r0 * r0) / I3D : 0.0,
                                  "Eq. 56 evaluated for the scenario", trim.wheel_rate_rad_s, 1e-12));
    const double a = m * r0 * r0, I = p.wheel_stores_momentum ? I3A : I3A + I3D;
    const double root = std::sqrt((a + 2 * I) * (a + 2 * I) + 16 * I * I);
    double largest_real = -INFINITY, nearest74 = INFINITY, nearest72 = INFINITY;
    eq73 = std::abs(spin) * std::sqrt((-a + root) / (2 * I));
    eq74 = std::abs(spin) * std::sqrt((a + root) / (2 * I));
    const double eq72_printed = std::abs(r0 * spin) * std::sqrt(m / (3 * p.craft_a.body_inertia_kg_m2[1]));
    const double eq72_corrected = std::abs(r0 * spin) * std::sqrt(m / (3 * I));
    double nearest_to_printed72 = INFINITY;
    for (const auto& mode : open_loop.modes.modes) {
      const auto e = mode.eigenvalue;
      largest_real = std::max(largest_real, e.real());
      if (std::abs(e.imag() - eq74) < std::abs(nearest74 - eq74)) nearest74 = e.imag();
      if (std::abs(e.imag() - eq72_corrected) < std::abs(nearest72 - eq72_corrected)) nearest72 = e.imag();
      if (std::abs(e.imag() - eq72_printed) < std::abs(nearest_to_printed72 - eq72_printed))
        nearest_to_printed72 = e.imag();
    }
    comparisons.push_back(numeric("eq73_unstable", "Open-loop spectrum", "unstable real eigenvalue λ15", "1/s", eq73,
                                  "Eq. 73 evaluated for the scenario", largest_real, 1e-8));
    comparisons.push_back(numeric("eq74_oscillation", "Open-loop spectrum", "in-plane oscillation |λ17|", "rad/s", eq74,
                                  "Eq. 74 evaluated for the scenario", nearest74, 1e-8));
    comparisons.push_back(
        numeric("eq72_as_printed", "Open-loop spectrum", "differential yaw |λ13| (Eq. 72 as printed, I2A)", "rad/s",
                eq72_printed, "Eq. 72 evaluated for the scenario", nearest_to_printed72, 1e-8,
                "Eq. 72 prints I2A; the mode is yaw α3 − β3, whose inertia is I3A: with I3A the closed "
                "form matches to 1e-8 (docs/derivation.md §7)."));
    comparisons.push_back(numeric("eq72_corrected", "Open-loop spectrum", "differential yaw |λ13| (Eq. 72 with I3A)",
                                  "rad/s", eq72_corrected, "Eq. 72 with the inertia corrected", nearest72, 1e-8));
    using linear::ModeClass;
    const auto& modes = open_loop.modes;
    comparisons.push_back(
        claim("spectrum_shape", "Open-loop spectrum", "eigenvalue classes (origin, unstable, stable, imaginary)",
              "2, 1, 1, 14",
              fmt::format("{}, {}, {}, {}", modes.count(ModeClass::kZero), modes.count(ModeClass::kUnstableReal),
                          modes.count(ModeClass::kStableReal), modes.count(ModeClass::kOscillatory)),
              modes.count(ModeClass::kZero) == 2 && modes.count(ModeClass::kUnstableReal) == 1 &&
                  modes.count(ModeClass::kStableReal) == 1 && modes.count(ModeClass::kOscillatory) == 14));
    comparisons.push_back(
        numeric("eq76_rank", "Controllability", "rank of the controllability matrix", "", 18, "Eq. 76: 18",
                open_loop.controllability.rank, 0.0,
                "Rank of the physically scaled, column-normalized matrix; PBH confirms every eigenvalue."));
  });

  // --- LQR designs (Sec. IV.C-D) ----------------------------------------------------------------------------------
  std::map<std::string, control::SteadySpinLqr> designs;
  step("LQR designs", [&] {
    std::string csv = "cost_level,re,im\n";
    json js = json::object();
    for (const auto& level : control::level_names(scenario.lqr)) {
      designs.emplace(level, control::design_steady_spin_lqr(open_loop.linearization, scenario.lqr, level));
      const auto& d = designs.at(level);
      for (Eigen::Index i = 0; i < d.lqr.closed_loop_eigenvalues.size(); ++i) {
        csv += fmt::format("{},{:.17g},{:.17g}\n", level, d.lqr.closed_loop_eigenvalues(i).real(),
                           d.lqr.closed_loop_eigenvalues(i).imag());
      }
      json dj = lqr_design_to_json(d);
      dj.erase("P");
      js[level] = dj;
      const double slowest = d.lqr.closed_loop_eigenvalues.real().maxCoeff();
      comparisons.push_back(claim("closed_loop_stable_" + level, "LQR designs",
                                  fmt::format("closed loop \"{}\" stable (slowest Re λ, 1/s)", level),
                                  "stable (Fig. 5)", slowest, slowest < 0));
      comparisons.push_back(
          {"riccati_residual_" + level, "LQR designs", fmt::format("relative Riccati residual \"{}\"", level), "",
           "≤ 1e-10 (issue bar)", std::nullopt, d.lqr.relative_residual, std::nullopt,
           d.lqr.relative_residual <= 1e-10 ? "pass" : "differs", "The paper reports no residual; the bar is emff's."});
    }
    summary["designs"] = js;
    write_file_atomically(staging / "data" / "closed_loop_eigenvalues.csv", csv);
  });

  // --- Closed-loop runs (Sec. V) ----------------------------------------------------------------------------------
  sim::SimulationOptions base = scenario.simulation;
  if (options.horizon_s) base.horizon_s = *options.horizon_s;
  const detail::ClosedLoopReproduction closed_loop{scenario, model, open_loop.linearization, designs, base, staging,
                                                   comparisons};
  step("closed-loop runs", [&] {
    summary["attitude_error"] = initial_deviation_to_json(detail::report_attitude_error());
    summary["runs"] = detail::reproduce_runs(closed_loop);
  });
  if (!designs.empty()) {
    step("gyroscopic stiffening", [&] { summary["stiffening"] = detail::reproduce_stiffening(closed_loop); });
  }

  // --- The independent N-craft model (issue 6) --------------------------------------------------------------------
  if (p.wheel_stores_momentum) {
    step("independent N-craft model", [&] {
      std::optional<sim::ClosedLoop> loop;
      if (designs.count("reasonable")) loop.emplace(model, designs.at("reasonable").lqr.K, base.limits);
      summary["n_craft"] =
          n_craft_cross_check(p, eq73, eq74, loop ? &*loop : nullptr, open_loop.linearization, base, comparisons);
    });
  }

  // --- Stability boundary ----------------------------------------------------------------------------------------
  step("stability boundary", [&] {
    summary["boundary"] = detail::reproduce_boundaries(closed_loop, options.boundary_precision_percent);
  });

  // --- Coil sizing (Sec. VI) ---------------------------------------------------------------------------------------
  step("coil sizing", [&] {
    const double tech = sizing::kPaperWireTechnology_A_m_per_kg;
    const std::vector<double> mass_radius = {10.0, 30.0, 60.0, 100.0};
    std::string csv = "separation_m";
    for (double factor : {1.0, 3.0})
      for (double mr : mass_radius) csv += fmt::format(",force_N_tech{:g}_McRc{:g}", factor, mr);
    csv += "\n";
    for (int i = 0; i <= 200; ++i) {
      const double d = 5.0 * std::pow(200.0 / 5.0, i / 200.0);
      csv += fmt::format("{:.10g}", d);
      for (double factor : {1.0, 3.0})
        for (double mr : mass_radius) csv += fmt::format(",{:.10g}", sizing::axial_force_N(factor * tech, mr, mr, d));
      csv += "\n";
    }
    write_file_atomically(staging / "data" / "coil_force_vs_separation.csv", csv);
    const double today = sizing::separation_for_force_m(tech, 30.0, 0.01);
    const double better = sizing::separation_for_force_m(3 * tech, 30.0, 0.01);
    const json example = {{"force_N", 0.01},
                          {"McRc_kg_m", 30.0},
                          {"separation_today_m", today},
                          {"separation_3x_m", better},
                          {"technology_A_m_per_kg", tech}};
    write_file_atomically(staging / "data" / "coil_worked_example.json", example.dump(2) + "\n");
    summary["sizing"] = example;
    comparisons.push_back(numeric("coil_43m", "Coil sizing", "separation for 10 mN, 1 m × 30 kg coils, today's wire",
                                  "m", 43.0, "43 m (Sec. VI)", today, 0.5 / 43.0, "The paper rounds to the metre."));
    comparisons.push_back(numeric("coil_77m", "Coil sizing", "same with 3× better wire", "m", 77.0,
                                  "≈ 77 m, read off Fig. 12b", better, 0.05,
                                  "Eq. 83 gives d ∝ √(Ic/ρc): 43.45 × √3; the paper's value is read off a log plot."));
    comparisons.push_back(numeric("coil_1e5", "Coil sizing", "dipole of 100 A × 600 turns, 0.75 m coil", "A·m²", 1e5,
                                  "~1e5 (Sec. V)", 600.0 * 100.0 * std::numbers::pi * 0.75 * 0.75, 0.5,
                                  "Eq. 19, μ = n i π R²; \"~\" read as within 50 %."));
  });

  json jc = json::array();
  for (const auto& c : comparisons) {
    jc.push_back(to_json(c));
    ++result.comparisons;
    if (c.status == "pass") ++result.passed;
    if (c.status == "differs") ++result.differing;
  }
  summary["comparisons"] = jc;
  summary["figures_expected"] = {"fig04_open_loop_poles", "fig05_closed_loop_poles", "fig06_states_10pct",
                                 "fig07_inputs_10pct",    "fig08_states_35pct",      "fig09_inputs_35pct",
                                 "fig10_states_40pct",    "fig11_inputs_40pct",      "fig06t_states_10pct",
                                 "fig07t_inputs_10pct",   "fig08t_states_35pct",     "fig09t_inputs_35pct",
                                 "fig10t_states_40pct",   "fig11t_inputs_40pct",     "fig12_coil_force",
                                 "boundary",              "stiffening"};
  write_file_atomically(staging / "scenario.toml", scenario.text);

  if (options.render) {
    step("figures and report", [&] {
      summary["steps"] = steps;
      write_file_atomically(staging / "summary.json", summary.dump(2) + "\n");
      const std::string command = fmt::format("PYTHONPATH='{}' '{}' -m emff_report '{}'", options.python_path.string(),
                                              options.python, staging.string());
      const int status = std::system(command.c_str());
      if (status != 0) {
        const std::string how = WIFEXITED(status) ? fmt::format("exit status {}", WEXITSTATUS(status))
                                                  : fmt::format("wait status {}", status);
        throw std::runtime_error(fmt::format("the report renderer failed ({}): {}", how, command));
      }
    });
  }
  result.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count();
  summary["steps"] = steps;
  summary["wall_time_s"] = result.wall_time_s;
  write_file_atomically(staging / "summary.json", summary.dump(2) + "\n");

  // Swap the finished folder in: the old report survives until the new one is complete.
  const std::filesystem::path old =
      out.parent_path() / fmt::format(".{}.old-{}", out.filename().string(), static_cast<long>(::getpid()));
  std::filesystem::remove_all(old);  // a leftover from an earlier crash of this pid
  const bool had_previous = std::filesystem::exists(out);
  if (had_previous) std::filesystem::rename(out, old);
  try {
    std::filesystem::rename(staging, out);
  } catch (...) {
    if (had_previous) std::filesystem::rename(old, out);  // put the previous report back
    throw;
  }
  std::filesystem::remove_all(old);
  return result;
}

}  // namespace

ReproductionResult reproduce_paper(const Scenario& scenario, const ReproductionOptions& options) {
  std::filesystem::path out = options.out;
  if (!out.has_filename()) out = out.parent_path();  // "out/paper/" names the folder "paper"
  const std::filesystem::path staging =
      out.parent_path() / fmt::format(".{}.tmp-{}", out.filename().string(), static_cast<long>(::getpid()));
  try {
    ReproductionOptions normalized = options;
    normalized.out = out;
    return reproduce_into(scenario, normalized, staging);
  } catch (...) {
    // Leave the previous report as it was and no half-built folder beside it.
    std::error_code ignored;
    std::filesystem::remove_all(staging, ignored);
    throw;
  }
}

}  // namespace emff::io
