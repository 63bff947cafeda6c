#include "emff/reproduction/report_data.hpp"

#include <fmt/format.h>

#include "emff/io/atomic_file.hpp"
#include "emff/io/boundary_output.hpp"
#include "emff/io/json.hpp"
#include "emff/io/run_output.hpp"

namespace emff::reproduction {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

std::string run_csv_name(const RunRecord& r) {
  return fmt::format("data/simulation_{}_{:g}pct{}.csv", r.cost_level, r.offset_percent,
                     r.start == "attitude" ? "_attitude" : "");
}

}  // namespace

json initial_deviation_json(const sim::InitialDeviation& deviation) {
  json j = json::object();
  const auto& names = sim::initial_deviation_names();
  for (int i = 0; i < sim::kInitialDeviations; ++i) {
    j[std::string(names[static_cast<std::size_t>(i)])] = deviation.values(i);
  }
  return j;
}

json write_spectrum(const fs::path& folder, const SpectrumStep& step) {
  std::string csv = "re,im,class\n";
  for (const auto& m : step.open_loop.modes.modes) {
    csv += fmt::format("{:.17g},{:.17g},{}\n", m.eigenvalue.real(), m.eigenvalue.imag(),
                       linear::to_string(m.classification));
  }
  io::write_file_atomically(folder / "data" / "open_loop_eigenvalues.csv", csv);
  const json ol = io::open_loop_to_json(step.open_loop);
  return {{"trim", ol["nominal"]},
          {"open_loop", {{"eigenvalues", ol["eigenvalues"]}, {"modes", ol["modes"]}}},
          {"controllability", ol["controllability"]}};
}

json write_designs(const fs::path& folder, const DesignsStep& step) {
  std::string csv = "cost_level,re,im\n";
  json designs = json::object();
  for (const auto& [level, d] : step.designs) {
    for (Eigen::Index i = 0; i < d.lqr.closed_loop_eigenvalues.size(); ++i) {
      csv += fmt::format("{},{:.17g},{:.17g}\n", level, d.lqr.closed_loop_eigenvalues(i).real(),
                         d.lqr.closed_loop_eigenvalues(i).imag());
    }
    json dj = io::lqr_design_to_json(d);
    dj.erase("P");
    designs[level] = dj;
  }
  io::write_file_atomically(folder / "data" / "closed_loop_eigenvalues.csv", csv);
  return designs;
}

json write_runs(const fs::path& folder, const RunsStep& step, const io::PairScenario& scenario) {
  json runs = json::array();
  for (const RunRecord& r : step.runs) {
    const std::string name = run_csv_name(r);
    io::write_file_atomically(folder / name, io::run_csv(*r.plant, r.result));
    json s = io::run_summary_json(scenario, r.cost_level, *r.plant, r.result);
    s["csv"] = name;
    s["offset_percent"] = r.offset_percent;
    s["start"] = r.start;
    runs.push_back(s);
  }
  return runs;
}

json write_saturation(const fs::path& folder, const SaturationStep& step, const RunsStep* ideal,
                      const io::PairScenario& scenario) {
  const sim::ActuatorLimits& l = step.limits;
  json runs = json::array();
  for (const RunRecord& r : step.runs) {
    const std::string name = fmt::format("data/saturation_{}_{:g}pct.csv", r.cost_level, r.offset_percent);
    io::write_file_atomically(folder / name, io::run_csv(*r.plant, r.result));
    const RunRecord* free = ideal ? ideal->find(r.cost_level, r.offset_percent, r.start) : nullptr;
    // Each limited actuator: what the ideal loop asked of it (over the same dense output) and how long the limited
    // loop held it at its limit. The channels are the same plant's, so they match by index.
    const std::vector<sim::InputChannel>& channels = r.plant->input_channels();
    json actuators = json::array();
    for (const sim::LimitUse& use : r.result.limit_use) {
      json a = {{"actuator", use.actuator},
                {"unit", use.unit},
                {"limit", use.limit},
                {"saturated_s", use.time_beyond_s},
                {"first_saturated_s", io::optional_number_json(use.first_beyond_s)},
                {"ideal_peak_demand", nullptr},
                {"ideal_peak_at_s", nullptr}};
      for (std::size_t c = 0; free && c < channels.size(); ++c) {
        if (channels[c].name != use.actuator) continue;
        const sim::Peak& p = free->result.peaks.inputs[c];
        a["ideal_peak_demand"] = p.value;
        a["ideal_peak_at_s"] = p.time_s;
      }
      actuators.push_back(a);
    }
    json record = io::run_summary_json(scenario, r.cost_level, *r.plant, r.result);
    record["csv"] = name;
    record["offset_percent"] = r.offset_percent;
    record["start"] = r.start;
    runs.push_back(
        {{"cost_level", r.cost_level},
         {"offset_percent", r.offset_percent},
         {"outcome", sim::to_string(r.result.outcome.verdict)},
         {"ideal_outcome", free ? json(sim::to_string(free->result.outcome.verdict)) : json(nullptr)},
         {"cause_kind", r.result.outcome.cause ? json(sim::to_string(r.result.outcome.cause->kind)) : json(nullptr)},
         {"cause", r.result.outcome.cause ? json(r.result.outcome.cause->detail) : json(nullptr)},
         {"diverged_at_s", io::optional_number_json(r.result.outcome.diverged_at_s)},
         {"actuators", actuators},
         {"csv", name},
         {"record", record}});
  }
  return {{"hardware",
           {{"dipole_limit_Am2", *l.dipole_Am2},
            {"dipole_formula", step.dipole_formula},
            {"coil_radius_m", paper_hardware().coil.radius_m},
            {"torque_limit_Nm", *l.torque_Nm},
            {"clamped", "every coil (mu_A1..3, mu_B1..3) and every wheel motor (RW-1, RW-2 and RW-3 of A and B)"}}},
          {"runs", runs}};
}

json write_stiffening(const fs::path& folder, const StiffeningStep& step) {
  json runs = json::array();
  for (const StiffeningRun& r : step.runs) {
    const std::string name = fmt::format("data/stiffening_{}_{}.csv", r.momentum, r.loop);
    io::write_file_atomically(folder / name, io::run_csv(*r.plant, r.result));
    runs.push_back({{"momentum", r.momentum},
                    {"loop", r.loop},
                    {"csv", name},
                    // With K = 0 the loop is the unstable open loop: a verdict would say nothing.
                    {"outcome", r.loop == "closed" ? json(sim::to_string(r.result.outcome.verdict)) : json(nullptr)},
                    {"horizon_s", r.result.options.horizon_s},
                    {"peak_alpha1_rad", r.result.peaks.deviations[model::kAlpha1].value},
                    {"peak_beta2_rad", r.result.peaks.deviations[model::kBeta2].value},
                    {"fastest_open_loop_frequency_rad_s", r.fastest_open_loop_frequency_rad_s},
                    {"fastest_closed_loop_eigenvalue",
                     {r.fastest_closed_loop_eigenvalue.real(), r.fastest_closed_loop_eigenvalue.imag()}}});
  }
  return {{"level", step.cost_level}, {"initial_deviation", initial_deviation_json(step.initial)}, {"runs", runs}};
}

json n_craft_json(const NCraftStep& step) {
  json eigenvalues = json::array();
  for (const auto& e : step.eigenvalues) eigenvalues.push_back({e.real(), e.imag()});
  json runs = json::array();
  for (const auto& r : step.runs) {
    runs.push_back({{"relative_tolerance", r.relative_tolerance},
                    {"ok", r.ok},
                    {"max_scaled_difference", r.max_scaled_difference},
                    {"max_dependent_b_offset_m", r.max_dependent_b_offset_m},
                    {"wall_time_s", r.wall_time_s},
                    {"steps", r.steps}});
  }
  return {{"states", step.states},
          {"eigenvalues", eigenvalues},
          {"equilibrium_residual", step.equilibrium_residual},
          {"run10", runs}};
}

json write_boundary(const fs::path& folder, const BoundaryStep& step, const io::PairScenario& scenario,
                    const sim::RunOptions& options) {
  json boundary = json::object();
  for (const auto& [level, scan] : step.scans) {
    const sim::PairPlant& plant = *step.plants.at(level);
    boundary[level] = io::boundary_json(scenario, level, plant, options, scan);
    io::write_file_atomically(folder / "data" / fmt::format("boundary_{}.csv", level), io::boundary_csv(plant, scan));
  }
  return boundary;
}

json write_sizing(const fs::path& folder, const SizingStep& step) {
  std::string csv = "separation_m";
  for (double factor : step.technology_factors) {
    for (double mr : step.mass_radius_kg_m) csv += fmt::format(",force_N_tech{:g}_McRc{:g}", factor, mr);
  }
  csv += "\n";
  for (std::size_t i = 0; i < step.separations_m.size(); ++i) {
    csv += fmt::format("{:.10g}", step.separations_m[i]);
    for (Eigen::Index j = 0; j < step.force_N.cols(); ++j) {
      csv += fmt::format(",{:.10g}", step.force_N(static_cast<Eigen::Index>(i), j));
    }
    csv += "\n";
  }
  io::write_file_atomically(folder / "data" / "coil_force_vs_separation.csv", csv);
  const json example = {{"force_N", step.example_force_N},
                        {"McRc_kg_m", step.example_mass_radius_kg_m},
                        {"separation_today_m", step.separation_today_m},
                        {"separation_3x_m", step.separation_3x_m},
                        {"technology_A_m_per_kg", step.technology_A_m_per_kg}};
  io::write_file_atomically(folder / "data" / "coil_worked_example.json", example.dump(2) + "\n");
  json curves = json::array();
  for (double factor : step.technology_factors) {
    for (double mr : step.mass_radius_kg_m) {
      curves.push_back({{"technology_factor", factor},
                        {"McRc_kg_m", mr},
                        {"column", fmt::format("force_N_tech{:g}_McRc{:g}", factor, mr)}});
    }
  }
  json out = example;
  out["curves"] = curves;
  // The far field's error against the exact coils.
  std::string errors = "separation_over_radius,separation_m,axial_force_error,equatorial_force_error\n";
  const double radius = step.near_field_coil_radius_m;
  for (std::size_t i = 0; i < step.near_field_axial.size(); ++i) {
    const double s = step.near_field_axial[i].separation_over_radius;
    errors += fmt::format("{:.10g},{:.10g},{:.10g},{:.10g}\n", s, s * radius, step.near_field_axial[i].force_error,
                          step.near_field_equatorial[i].force_error);
  }
  io::write_file_atomically(folder / "data" / "near_field_error.csv", errors);
  json crossings = json::array();
  for (std::size_t k = 0; k < kFarFieldErrorFractions.size(); ++k) {
    crossings.push_back({{"fraction", kFarFieldErrorFractions[k]},
                         {"axial_separation_over_radius", step.axial_crossings_over_radius[k]},
                         {"equatorial_separation_over_radius", step.equatorial_crossings_over_radius[k]}});
  }
  out["near_field"] = {{"coil_radius_m", radius}, {"crossings", crossings}};
  return out;
}

json failure_json(const StepFailure& f) {
  return {{"step", f.step},
          {"cost_level", f.cost_level.empty() ? json(nullptr) : json(f.cost_level)},
          {"offset_percent", f.offset_percent ? json(*f.offset_percent) : json(nullptr)},
          {"start", f.start.empty() ? json(nullptr) : json(f.start)},
          {"cause", f.cause}};
}

json write_roa(const fs::path& folder, const RoaStep& step) {
  json roa = json::object();
  for (const RoaMap& map : step.maps) {
    const std::string a = map.attitude.name;
    std::string csv =
        "index,r_m," + a + "_rad,outcome,converged,settling_time_s,diverged_at_s,first_failing_dof,cause_kind\n";
    long converged = 0;
    for (const json& p : map.points) {
      auto cell = [&p](const char* key) {
        const json& v = p.at(key);
        return v.is_null()           ? std::string()
               : v.is_number_float() ? fmt::format("{:.10g}", v.get<double>())
               : v.is_string()       ? v.get<std::string>()
                                     : v.dump();
      };
      converged += p.at("converged").get<bool>() ? 1 : 0;
      const json& cause = p.at("cause");
      csv += fmt::format("{},{:.10g},{:.10g},{},{},{},{},{},{}\n", p.at("index").get<long>(), p.at("r").get<double>(),
                         p.at(a).get<double>(), cell("outcome"), cell("converged"), cell("settling_time_s"),
                         cell("diverged_at_s"), cell("first_failing_dof"),
                         cause.is_object() ? cause.at("kind").get<std::string>() : std::string());
    }
    const std::string name = fmt::format("roa_{}.csv", map.cost_level);
    io::write_file_atomically(folder / "data" / name, csv);
    auto axis = [](const ensemble::GridAxis& g, const char* unit) {
      return json{{"name", g.name}, {"low", g.low}, {"high", g.high}, {"points", g.points}, {"unit", unit}};
    };
    roa[map.cost_level] = {{"csv", "data/" + name},       {"r0_m", map.r0_m},
                           {"x", axis(map.r, "m")},       {"y", axis(map.attitude, "rad")},
                           {"points", map.points.size()}, {"converged", converged}};
  }
  return roa;
}

json write_robustness(const fs::path& folder, const RobustnessStep& step) {
  if (step.summary.is_null()) return nullptr;
  const std::string name = fmt::format("montecarlo_{}.json", step.cost_level);
  io::write_file_atomically(folder / "data" / name, step.summary.dump(2) + "\n");
  const json& s = step.summary;
  return {{"cost_level", step.cost_level},
          {"json", "data/" + name},
          {"gain", s.at("gain")},
          {"samples", s.at("sample_count")},
          {"seed", s.at("seed")},
          {"converged", s.at("converged_count")},
          {"converged_fraction", s.at("converged_fraction")},
          {"interval", {s.at("converged_fraction_interval").at("low"), s.at("converged_fraction_interval").at("high")}},
          {"outcome_counts", s.at("outcome_counts")},
          {"sensitivity_order", s.at("sensitivity").at("order")}};
}

json figure_specs(const RunsStep* runs, const std::string& paper_level, bool spectrum, bool boundary, bool roa,
                  bool stiffening, bool designs, bool sizing, bool robustness) {
  json figures = json::array();
  if (spectrum) {
    figures.push_back({{"name", "fig04_open_loop_poles"},
                       {"section", "open_loop"},
                       {"kind", "open_loop_poles"},
                       {"caption", "Fig. 4 — open-loop eigenvalues (pole map) with their classes."}});
  }
  if (designs) {
    figures.push_back({{"name", "fig05_closed_loop_poles"},
                       {"section", "lqr"},
                       {"kind", "closed_loop_poles"},
                       {"caption", "Fig. 5 — closed-loop eigenvalues of every design; open loop in grey."}});
  }
  if (runs) {
    // Figs. 6-11: states and inputs of the paper's level for the first three offsets; then the same with the
    // attitude error (6t-11t). Any further offsets get figures of their own without a paper number.
    std::vector<double> offsets;
    for (const RunRecord& r : runs->runs) {
      if (r.cost_level == paper_level && r.start == "radial" &&
          std::find(offsets.begin(), offsets.end(), r.offset_percent) == offsets.end()) {
        offsets.push_back(r.offset_percent);
      }
    }
    for (const std::string start : {"radial", "attitude"}) {
      for (std::size_t i = 0; i < offsets.size(); ++i) {
        const RunRecord* r = runs->find(paper_level, offsets[i], start);
        if (!r) continue;
        for (const std::string signals : {"states", "inputs"}) {
          const int number = static_cast<int>(6 + 2 * i + (signals == "inputs" ? 1 : 0));
          const std::string suffix = start == "attitude" ? "t" : "";
          const std::string name = i < 3 ? fmt::format("fig{:02d}{}_{}_{:g}pct", number, suffix, signals, offsets[i])
                                         : fmt::format("run_{}_{:g}pct_{}_{}", paper_level, offsets[i], start, signals);
          const std::string what = signals == "states" ? "state response" : "actuator response";
          const std::string label = i < 3 ? fmt::format("Fig. {}{} — ", number, suffix) : std::string();
          figures.push_back(
              {{"name", name},
               {"section", "runs"},
               {"kind", "response"},
               {"signals", signals},
               {"cost_level", paper_level},
               {"offset_percent", offsets[i]},
               {"start", start},
               {"csv", run_csv_name(*r)},
               {"number", i < 3 ? json(fmt::format("{}{}", number, suffix)) : json(nullptr)},
               {"caption", fmt::format("{}{:g} % initial Δr{}, “{}” design: {} (nonlinear solid, "
                                       "linear dashed).",
                                       label, offsets[i], start == "attitude" ? " with the attitude error" : "",
                                       paper_level, what)}});
        }
      }
    }
  }
  if (sizing) {
    figures.push_back({{"name", "fig12_coil_force"},
                       {"section", "coil"},
                       {"kind", "coil_force"},
                       {"caption",
                        "Fig. 12 — axial force vs separation for today's wire (a) and 3× better wire (b); "
                        "the worked example is circled."}});
    figures.push_back({{"name", "near_field_error"},
                       {"section", "coil"},
                       {"kind", "near_field_error"},
                       {"caption",
                        "The far field's error against the paper's coils (R = 0.75 m, three per craft, exact fields): "
                        "axial (the trim's arrangement) and side by side, with the separations where it reaches 1, 10 "
                        "and 50 % and the paper's 15 m (docs/near-field.md)."}});
  }
  if (boundary) {
    figures.push_back({{"name", "boundary"},
                       {"section", "boundary"},
                       {"kind", "boundary"},
                       {"caption",
                        "Stability boundary — every trial of each design's scan by verdict, the transitions "
                        "(dotted), the critical offset, and the offsets whose final equilibrium is "
                        "predicted stable (green band)."}});
  }
  if (roa) {
    figures.push_back({{"name", "roa"},
                       {"section", "roa"},
                       {"kind", "roa"},
                       {"caption",
                        "Region of attraction — the nonlinear closed loop's verdict over the initial Δr and "
                        "Δα1 (A's roll about the line of centres), one panel per design."}});
  }
  if (robustness) {
    figures.push_back({{"name", "robustness"},
                       {"section", "robustness"},
                       {"kind", "montecarlo"},
                       {"caption",
                        "Robustness — the paper's design on dispersed spacecraft: each dispersed value's histogram, "
                        "converged and not, and the settling times."}});
  }
  if (stiffening) {
    figures.push_back({{"name", "stiffening"},
                       {"section", "stiffening"},
                       {"kind", "stiffening"},
                       {"caption",
                        "Gyroscopic stiffening — the attitude-error start with and without the RW-3 "
                        "wheels' stored momentum, controller off and on."}});
  }
  return figures;
}

}  // namespace emff::reproduction
