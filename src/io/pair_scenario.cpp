#include "emff/io/pair_scenario.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <cctype>
#include <cmath>
#include <fstream>
#include <numbers>
#include <set>
#include <sstream>

#include "emff/io/embedded_scenario.hpp"
#include "emff/model/steady_spin.hpp"
#include "emff/sim/initial_deviation.hpp"
#include "scenario_keys.hpp"
#include "toml_reader.hpp"

namespace emff::io {

using detail::TableReader;

namespace {

// Physical ranges of every number, checked at load (docs/scenarios.md gives the same table and the reasons). They are
// generous around anything a formation could be, and tight enough that every derived quantity (the trim dipole of
// Eq. 49, the wheel rate of Eq. 56, the scales of the Riccati solve) stays a finite, representable double.
constexpr double kMinRadius_m = 0.1, kMaxRadius_m = 1e4;  // a coil's size to where the far-field force is negligible
constexpr double kMinSpinPeriod_s = 60.0, kMaxSpinPeriod_s = 1e8;  // a minute to three years per revolution
constexpr double kMinBodyMass_kg = 0.1, kMaxBodyMass_kg = 1e5;     // a small cubesat to a space-station module
constexpr double kMinBodyInertia_kg_m2 = 1e-4, kMaxBodyInertia_kg_m2 = 1e8;
constexpr double kMinWheelMass_kg = 1e-3, kMaxWheelMass_kg = 1e3;
constexpr double kMinWheelInertia_kg_m2 = 1e-7, kMaxWheelInertia_kg_m2 = 1e4;
constexpr double kMaxStateWeight = 1e15, kMinInputWeight = 1e-30, kMaxInputWeight = 1e15;  // Q, R entries

/// A [spacecraft] table: the craft's parameters, and its own actuator limits (per coil and per wheel motor).
model::CraftParameters read_craft(TableReader& t, sim::CraftActuatorLimits& limits) {
  model::CraftParameters c;
  limits = detail::read_craft_limits(t, false);
  c.body_mass_kg = t.number("body_mass_kg", detail::in_range(kMinBodyMass_kg, kMaxBodyMass_kg));
  c.body_inertia_kg_m2 = t.triple("body_inertia_kg_m2", detail::in_range(kMinBodyInertia_kg_m2, kMaxBodyInertia_kg_m2));
  c.wheel_mass_kg = t.number("wheel_mass_kg", detail::in_range(kMinWheelMass_kg, kMaxWheelMass_kg));
  c.wheel_inertia_kg_m2 =
      t.triple("wheel_inertia_kg_m2", detail::in_range(kMinWheelInertia_kg_m2, kMaxWheelInertia_kg_m2));
  t.reject_unknown_keys();
  return c;
}

/// Maps the model's rule violations (triangle inequality, axisymmetric wheel, identical craft) to scenario keys.
void check_model_rules(const model::TwoCraftParameters& p, TableReader& root, bool has_craft_b) {
  const auto violations = model::find_violations(p);
  if (violations.empty()) return;
  const auto& v = violations.front();
  std::string table = "spacecraft", key = v.key;
  if (key.rfind("craft_a", 0) == 0) {
    key = key.substr(key.find('.') + 1);
  } else if (key.rfind("craft_b", 0) == 0) {
    table = has_craft_b ? "spacecraft_b" : "spacecraft";
    key = key.find('.') == std::string::npos ? "" : key.substr(key.find('.') + 1);
  } else {
    table = "array";
  }
  const auto bracket = key.find('[');
  const std::string base_key = key.substr(0, bracket);
  auto sub = root.table(table);
  if (sub && !base_key.empty()) throw sub->error(base_key, v.message, v.allowed_range);
  throw root.error(table, v.message, v.allowed_range);
}

/// Q or R: `<name>s` (diagonal) or `<name>_matrix` (full), exactly one; entries checked by `rule`.
Eigen::MatrixXd read_weight(TableReader& t, const std::string& name, std::size_t size, const detail::NumberRule& rule,
                            const Eigen::MatrixXd& default_value) {
  const std::string diagonal_key = name + "s", matrix_key = name + "_matrix";
  if (t.has(diagonal_key) && t.has(matrix_key)) {
    throw t.error(matrix_key, fmt::format("give {} or {}, not both", diagonal_key, matrix_key), "one of the two keys");
  }
  if (t.has(diagonal_key)) {
    const auto v = t.numbers(diagonal_key, size, rule);
    return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(size)).asDiagonal();
  }
  if (t.has(matrix_key)) {
    const double largest = name == "state_weight" ? kMaxStateWeight : kMaxInputWeight;
    const auto rows = t.matrix(matrix_key, size, size, detail::in_range(-largest, largest));
    Eigen::MatrixXd m(size, size);
    for (std::size_t i = 0; i < size; ++i)
      for (std::size_t j = 0; j < size; ++j) m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = rows[i][j];
    if ((m - m.transpose()).cwiseAbs().maxCoeff() > 1e-12 * m.cwiseAbs().maxCoeff()) {
      throw t.error(matrix_key, "the weight matrix is not symmetric", "a symmetric matrix");
    }
    // The diagonal obeys the range of the diagonal key, and the whole matrix the sign LQR needs: Q positive
    // semidefinite, R positive definite (relative to its largest entry, so that the test is scale-free).
    for (std::size_t i = 0; i < size; ++i) {
      const double d = m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(i));
      if (!rule.accepts(d)) {
        throw t.error(matrix_key, fmt::format("diagonal entry [{}][{}] = {:g} is out of range", i, i, d),
                      fmt::format("diagonal entries {}", rule.allowed));
      }
    }
    const double largest_entry = m.cwiseAbs().maxCoeff();
    const double smallest_eigenvalue = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(m).eigenvalues().minCoeff();
    const bool definite = name == "input_weight";
    if (definite ? !(smallest_eigenvalue > 1e-12 * largest_entry) : !(smallest_eigenvalue >= -1e-12 * largest_entry)) {
      throw t.error(matrix_key,
                    fmt::format("the weight matrix is not positive {}definite (smallest eigenvalue {:.3g})",
                                definite ? "" : "semi", smallest_eigenvalue),
                    definite ? "a symmetric positive definite matrix" : "a symmetric positive semidefinite matrix");
    }
    return m;
  }
  return default_value;
}

void read_lqr(TableReader& t, PairScenario& scenario) {
  control::LqrWeights& w = scenario.lqr;
  w.state_weight = read_weight(t, "state_weight", 18, detail::in_range(0.0, kMaxStateWeight), w.state_weight);
  w.input_weight =
      read_weight(t, "input_weight", 12, detail::in_range(kMinInputWeight, kMaxInputWeight), w.input_weight);
  detail::read_cost_levels(t, w.cost_levels);
  std::set<std::string> names;
  for (const auto& [name, factor] : w.cost_levels) names.insert(name);
  scenario.default_cost_level =
      t.string("default_cost_level", names, names.count("reasonable") ? "reasonable" : *names.begin());
  t.reject_unknown_keys();
}

/// [simulation.initial]: NAME = deviation in SI units (or expansion_percent = Δr in % of r0), each inside the
/// divergence bounds just read.
sim::NamedValues read_initial(TableReader& t, const sim::DivergenceBounds& bounds, double r0) {
  sim::NamedValues start;
  const auto limit = sim::initial_deviation_bounds(bounds.separation_fraction, bounds.angle_rad, bounds.rate_per_s, r0);
  const sim::RadialRange radial = sim::radial_start_range(bounds, r0);
  for (const auto& key : t.all_keys()) {
    if (key == "expansion_percent" || key == "r") {
      const double scale = key == "r" ? 1.0 : 100.0 / r0, low = radial.low_m * scale, high = radial.high_m * scale;
      const detail::NumberRule rule{fmt::format("finite, {:g} < value < {:g} {} (the collision and escape bounds)", low,
                                                high, key == "r" ? "m" : "%"),
                                    [low, high](double v) { return std::isfinite(v) && v > low && v < high; }};
      start.emplace_back(key, t.optional_number(key, rule).value());
      continue;
    }
    const std::optional<int> index = sim::initial_deviation_index(key);
    if (!index) {
      throw t.error(key, "unknown initial deviation",
                    "one of " + sim::initial_deviation_name_list() + ", expansion_percent");
    }
    const int i = *index;
    const double bound = limit(i);
    const detail::NumberRule rule{
        fmt::format("finite, |value| < {:g} {} ({})", bound, sim::initial_deviation_unit(i),
                    i < sim::kWheelRateA ? "the divergence bound" : "faster than any reaction wheel beyond"),
        [bound](double v) { return std::isfinite(v) && std::abs(v) < bound; }};
    start.emplace_back(key, t.optional_number(key, rule).value());
  }
  if (t.has("expansion_percent") && t.has("r")) {
    throw t.error("expansion_percent", "expansion_percent and r both set the radial offset", "one of the two");
  }
  return start;
}

detail::SharedKeyRules pair_key_rules(double r0) {
  detail::SharedKeyRules rules;
  rules.max_angle_rad = 1.5;
  rules.angle_reason = "below π/2: α2 = ±π/2 is the Euler angles' gimbal lock";
  rules.max_coil_radius_m = r0;
  rules.coil_radius_reason = "r0: the craft's coils must not overlap";
  rules.offset_range_percent = [](const ScenarioCommon& s) {
    return std::pair{-100.0 * s.simulation.bounds.separation_fraction, 100.0 * s.simulation.bounds.escape_fraction};
  };
  rules.offset_reason =
      "the collision and escape bounds, −100 × divergence_separation_fraction and 100 × divergence_escape_fraction";
  return rules;
}

void read_simulation(TableReader& t, PairScenario& scenario) {
  const double r0 = scenario.parameters.radius_m;
  detail::read_run_keys(t, pair_key_rules(r0), scenario);
  if (auto initial = t.table("initial")) {
    scenario.start = read_initial(*initial, scenario.simulation.bounds, r0);
    initial->reject_unknown_keys();
  }
  t.reject_unknown_keys();
}

/// The trim must be within the hardware: the nominal dipole (Eq. 49) within the dipole limit, and RW-3's nominal
/// rate (Eqs. 56-57) within its speed limit.
void check_trim_within_limits(const PairScenario& scenario, TableReader& root) {
  const auto& limits = scenario.limits;
  if (!limits.any()) return;
  const model::SteadySpin trim = model::steady_spin(scenario.parameters);
  for (int craft = 0; craft < 2; ++craft) {
    // A craft's own limit is in its table ([spacecraft_b] for B when there is one), the array's in [simulation] or
    // [coils].
    const bool own_table = craft < static_cast<int>(limits.craft.size());
    const std::string craft_table = craft == 1 && root.has("spacecraft_b") ? "spacecraft_b" : "spacecraft";
    const char* name = craft == 0 ? "A" : "B";
    const std::optional<double> dipole = limits.dipole(craft, 0);
    if (dipole && std::abs(trim.dipole_Am2) > *dipole) {
      const bool from_craft = own_table && limits.craft[static_cast<std::size_t>(craft)].dipole_Am2[0].has_value();
      const bool from_coils =
          !from_craft && scenario.coil_design && limits.dipole_limit_origin.rfind("[coils]", 0) == 0;
      auto table = root.table(from_craft ? craft_table : from_coils ? "coils" : "simulation");
      const std::string key = !from_coils                   ? "dipole_limit_Am2"
                              : scenario.coil_design->turns ? "max_current_A"
                                                            : "mass_kg";
      throw table->error(
          key,
          fmt::format("the steady spin needs {:.4g} A·m² from coil 1 of {} (Eq. 49), more than the limit {:.4g} A·m² "
                      "({})",
                      std::abs(trim.dipole_Am2), name, *dipole,
                      from_craft ? "[" + craft_table + "] dipole_limit_Am2" : limits.dipole_limit_origin),
          fmt::format("a limit of at least {:.4g} A·m²", std::abs(trim.dipole_Am2)));
    }
    const std::optional<double> speed = limits.wheel_speed(craft, 2);
    if (speed && std::abs(trim.wheel_rate_rad_s) > *speed) {
      const bool from_craft =
          own_table && limits.craft[static_cast<std::size_t>(craft)].wheel_speed_rad_s[2].has_value();
      auto table = root.table(from_craft ? craft_table : "simulation");
      throw table->error("wheel_speed_limit_rpm",
                         fmt::format("the steady spin runs RW-3 of {} at {:.6g} rpm relative to its body (Eqs. "
                                     "56-57), beyond the speed limit {:.6g} rpm",
                                     name, trim.wheel_rate_rpm(), *speed * 60.0 / (2.0 * std::numbers::pi)),
                         fmt::format("a limit of at least {:.6g} rpm", std::abs(trim.wheel_rate_rpm())));
    }
  }
}

}  // namespace

PairScenario parse_pair_scenario(std::string_view text, const std::string& source,
                                 std::span<const Override> overrides) {
  PairScenario scenario;
  scenario.offsets_percent = {10.0, 35.0, 40.0};  // the paper's runs (Sec. V)
  const auto [document, origins] = detail::open_document(text, source, overrides, scenario);
  TableReader root(document, "", source, &origins);
  model::TwoCraftParameters& p = scenario.parameters;

  auto array = root.table("array");
  if (!array) throw root.error("array", "required table [array] is missing", "a table with radius_m and a spin");
  p.radius_m = array->number("radius_m", detail::in_range(kMinRadius_m, kMaxRadius_m));
  const double fastest = 2.0 * std::numbers::pi / kMinSpinPeriod_s, slowest = 2.0 * std::numbers::pi / kMaxSpinPeriod_s;
  const detail::NumberRule rate_rule{
      fmt::format("{:.3g} <= |value| <= {:.3g} (one revolution in {:g} s to {:g} s; the sign is the sense)", slowest,
                  fastest, kMaxSpinPeriod_s, kMinSpinPeriod_s),
      [=](double v) { return std::isfinite(v) && std::abs(v) >= slowest && std::abs(v) <= fastest; }};
  const auto rate = array->optional_number("spin_rate_rad_s", rate_rule);
  const auto period = array->optional_number("spin_period_s", detail::in_range(kMinSpinPeriod_s, kMaxSpinPeriod_s));
  if (rate.has_value() == period.has_value()) {
    throw array->error(rate ? "spin_period_s" : "spin_rate_rad_s",
                       "give exactly one of spin_rate_rad_s and spin_period_s",
                       fmt::format("spin_rate_rad_s ({}) or spin_period_s in [{:g}, {:g}] (counterclockwise)",
                                   rate_rule.allowed, kMinSpinPeriod_s, kMaxSpinPeriod_s));
  }
  p.spin_rate_rad_s = rate ? *rate : 2.0 * std::numbers::pi / *period;
  array->reject_unknown_keys();

  auto craft = root.table("spacecraft");
  if (!craft) throw root.error("spacecraft", "required table [spacecraft] is missing", "a table of craft parameters");
  sim::CraftActuatorLimits limits_a, limits_b;
  p.craft_a = read_craft(*craft, limits_a);
  auto craft_b = root.table("spacecraft_b");
  p.craft_b = craft_b ? read_craft(*craft_b, limits_b) : p.craft_a;
  if (!craft_b) limits_b = limits_a;
  if (limits_a != sim::CraftActuatorLimits{} || limits_b != sim::CraftActuatorLimits{}) {
    scenario.limits.craft = {limits_a, limits_b};
  }

  scenario.lqr = control::paper_lqr_weights();
  if (auto lqr = root.table("lqr")) read_lqr(*lqr, scenario);

  if (auto simulation = root.table("simulation")) read_simulation(*simulation, scenario);

  if (auto m = root.table("model")) {
    p.wheel_stores_momentum = m->boolean("wheel_stores_momentum", true);
    m->reject_unknown_keys();
  }
  if (auto coils = root.table("coils")) detail::read_coils(*coils, pair_key_rules(p.radius_m), scenario);
  if (auto montecarlo = root.table("montecarlo")) detail::read_montecarlo(*montecarlo, document, scenario.montecarlo);
  root.reject_unknown_keys();
  check_model_rules(p, root, craft_b.has_value());
  check_trim_within_limits(scenario, root);
  return scenario;
}

std::string_view paper_scenario_text() { return detail::kPaperScenarioToml; }

PairScenario paper_scenario(std::span<const Override> overrides) {
  return parse_pair_scenario(paper_scenario_text(), kEmbeddedPaperScenarioName, overrides);
}

}  // namespace emff::io
