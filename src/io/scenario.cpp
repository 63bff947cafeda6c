#include "emff/io/scenario.hpp"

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
#include "toml_reader.hpp"

namespace emff::io {

using detail::TableReader;

namespace {

/// Control characters from a hostile file (newlines, terminal escapes) shown as \n, \x1b, ...: an error message is
/// one line and never drives the user's terminal.
std::string printable(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (c == '\n') {
      out += "\\n";
    } else if (c == '\t') {
      out += "\\t";
    } else if (byte < 0x20 || byte == 0x7f) {
      out += fmt::format("\\x{:02x}", byte);
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace

ScenarioError::ScenarioError(std::string source, int line, std::string key, std::string problem, std::string allowed)
    : std::runtime_error(fmt::format("{}{}: {}: {} (allowed: {})", printable(source),
                                     line > 0 ? fmt::format(":{}", line) : "", printable(key), printable(problem),
                                     allowed)),
      source_(std::move(source)),
      key_(std::move(key)),
      allowed_(std::move(allowed)),
      line_(line) {}

namespace {

constexpr const char* kEmbeddedName = "<embedded paper scenario>";

// Physical ranges of every number, checked at load (docs/scenarios.md gives the same table and the reasons). They are
// generous around anything a formation could be, and tight enough that every derived quantity (the trim dipole of
// Eq. 49, the wheel rate of Eq. 56, the scales of the Riccati solve) stays a finite, representable double.
constexpr double kMinRadius_m = 0.1, kMaxRadius_m = 1e4;  // a coil's size to where the far-field force is negligible
constexpr double kMinSpinPeriod_s = 60.0, kMaxSpinPeriod_s = 1e8;  // a minute to three years per revolution
constexpr double kMinBodyMass_kg = 0.1, kMaxBodyMass_kg = 1e5;     // a small cubesat to a space-station module
constexpr double kMinBodyInertia_kg_m2 = 1e-4, kMaxBodyInertia_kg_m2 = 1e8;
constexpr double kMinWheelMass_kg = 1e-3, kMaxWheelMass_kg = 1e3;
constexpr double kMinWheelInertia_kg_m2 = 1e-7, kMaxWheelInertia_kg_m2 = 1e4;
constexpr std::size_t kMaxOffsets = 16;        // emff reproduce runs levels × offsets × 2 starts
constexpr double kMaxMonteCarloSamples = 1e7;  // a day of 10 h runs on a thousand cores; the journal's size
constexpr std::size_t kMaxDispersions = 64;
constexpr double kMaxStateWeight = 1e15, kMinInputWeight = 1e-30, kMaxInputWeight = 1e15;  // Q, R entries

model::CraftParameters read_craft(TableReader& t) {
  model::CraftParameters c;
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

void read_lqr(TableReader& t, Scenario& scenario) {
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

/// [simulation.initial]: NAME = deviation in SI units, each inside the divergence bounds just read.
sim::InitialDeviation read_initial(TableReader& t, const sim::DivergenceBounds& bounds, double r0) {
  sim::InitialDeviation d;
  const auto limit = sim::initial_deviation_bounds(bounds, r0);
  for (const auto& key : t.all_keys()) {
    const std::optional<int> index = sim::initial_deviation_index(key);
    if (!index) throw t.error(key, "unknown initial deviation", "one of " + sim::initial_deviation_name_list());
    const int i = *index;
    const double bound = limit(i);
    const detail::NumberRule rule{
        fmt::format("finite, |value| < {:g} {} ({})", bound, sim::initial_deviation_unit(i),
                    i < sim::kWheelRateA ? "the divergence bound" : "faster than any reaction wheel beyond"),
        [bound](double v) { return std::isfinite(v) && std::abs(v) < bound; }};
    d.values(i) = t.optional_number(key, rule).value();
  }
  return d;
}

void read_simulation(TableReader& t, Scenario& scenario) {
  sim::SimulationOptions& o = scenario.simulation;
  if (auto v = t.optional_number("horizon_s", detail::in_range(1e-3, 1e8))) o.horizon_s = *v;
  if (auto v = t.optional_number("output_interval_s", detail::in_range(1e-3, 1e8))) o.output_interval_s = *v;
  if (auto v = t.optional_number("relative_tolerance", detail::in_range(1e-14, 1e-2))) {
    o.integrator.relative_tolerance = *v;
  }
  if (auto v = t.optional_number("max_steps_per_output", detail::whole_number(1, 1e9))) {
    o.integrator.max_steps = static_cast<long>(*v);
  }
  if (auto v = t.optional_number("max_wall_time_s", detail::in_range(0.0, 1e6))) o.integrator.max_wall_time_s = *v;
  if (auto v = t.optional_number("dipole_limit_Am2", detail::in_range(1e-3, 1e12))) {
    o.limits.dipole_Am2 = *v;
    o.limits.dipole_limit_origin = "[simulation] dipole_limit_Am2";
  }
  if (auto v = t.optional_number("torque_limit_Nm", detail::in_range(1e-9, 1e6))) o.limits.torque_Nm = *v;
  if (auto v = t.optional_number("wheel_speed_limit_rpm", detail::in_range(1.0, 1e6))) {
    o.limits.wheel_speed_rad_s = *v * 2.0 * std::numbers::pi / 60.0;
  }
  if (auto v = t.optional_number("divergence_radius_fraction", detail::in_range(1e-3, 0.99)))
    o.bounds.radius_fraction = *v;
  if (auto v = t.optional_number("divergence_angle_rad", detail::in_range(1e-3, 1.5))) o.bounds.angle_rad = *v;
  if (auto v = t.optional_number("divergence_rate_per_s", detail::in_range(1e-3, 1e3))) o.bounds.rate_per_s = *v;
  if (auto v = t.optional_number("convergence_fraction", detail::in_range(1e-12, 1.0))) o.convergence_fraction = *v;
  if (auto v = t.optional_number("perturbation_size", detail::in_range(0.0, 1e-3))) o.perturbation.size = *v;
  if (auto v = t.optional_number("perturbation_seed", detail::whole_number(0, 9007199254740992.0))) {
    o.perturbation.seed = static_cast<std::uint64_t>(*v);
  }
  const std::string method = t.string("method", {"bdf", "adams"}, "bdf");
  o.integrator.method = method == "bdf" ? sim::Method::kBdf : sim::Method::kAdams;
  const std::string jacobian = t.string("jacobian", {"exact", "difference-quotient"}, "exact");
  o.integrator.jacobian = jacobian == "exact" ? sim::JacobianSource::kExact : sim::JacobianSource::kDifferenceQuotient;
  const double r0 = scenario.parameters.radius_m;
  const double bound_percent = 100.0 * o.bounds.radius_fraction;
  if (t.has("offsets_percent")) {
    const detail::NumberRule inside{
        fmt::format("finite, |value| < {:g} (the divergence bound, 100 × divergence_radius_fraction)", bound_percent),
        [bound_percent](double v) { return std::isfinite(v) && std::abs(v) < bound_percent; }};
    scenario.offsets_percent = t.number_list("offsets_percent", 1, kMaxOffsets, inside);
    // Each offset names the report's files and figures with 6 significant digits: two that print alike would
    // overwrite each other's runs.
    std::set<std::string> printed;
    for (double offset : scenario.offsets_percent) {
      if (!printed.insert(fmt::format("{:g}", offset)).second) {
        throw t.error("offsets_percent", fmt::format("{:g} is given twice (to 6 significant digits)", offset),
                      "distinct offsets (they name the report's files)");
      }
    }
  }
  if (auto initial = t.table("initial")) {
    scenario.initial_deviation = read_initial(*initial, o.bounds, r0);
    initial->reject_unknown_keys();
  }
  t.reject_unknown_keys();
}

/// [coils]: the coils as built. Their radius must leave the two craft's coils apart at the nominal separation.
void read_coils(TableReader& t, Scenario& scenario) {
  sizing::CoilDesign d;
  const double r0 = scenario.parameters.radius_m;
  d.radius_m = t.number("radius_m", {fmt::format("0.01 <= value < {:g} (r0: the craft's coils must not overlap)", r0),
                                     [r0](double v) { return std::isfinite(v) && v >= 0.01 && v < r0; }});
  d.turns = t.optional_number("turns", detail::whole_number(1, 1e7));
  d.max_current_A = t.optional_number("max_current_A", detail::in_range(1e-3, 1e6));
  d.mass_kg = t.optional_number("mass_kg", detail::in_range(1e-3, 1e4));
  d.wire_technology_A_m_per_kg = t.optional_number("wire_technology_A_m_per_kg", detail::in_range(1.0, 1e9));
  const std::string model = t.string("force_model", {"far_field", "near_field"}, "far_field");
  model::CoilGeometry geometry;
  geometry.radius_m = d.radius_m;
  if (auto v = t.optional_number("quadrature_nodes", detail::whole_number(2, 512))) {
    geometry.quadrature_nodes = static_cast<int>(*v);
  }
  geometry.rule = t.string("quadrature", {"gauss-legendre", "trapezoid"}, "gauss-legendre") == "trapezoid"
                      ? model::CoilQuadratureRule::kTrapezoid
                      : model::CoilQuadratureRule::kGaussLegendre;
  scenario.force_model = model == "near_field" ? model::ForceModel::kNearField : model::ForceModel::kFarField;
  if (scenario.force_model == model::ForceModel::kNearField) scenario.simulation.near_field_coils = geometry;
  std::optional<sizing::DipoleCapability> capability;
  try {
    capability = sizing::dipole_capability(d);
  } catch (const std::invalid_argument& e) {
    const char* key = !d.turns && d.max_current_A                              ? "max_current_A"
                      : d.turns && !d.max_current_A && !d.mass_kg              ? "turns"
                      : d.mass_kg && !d.wire_technology_A_m_per_kg && !d.turns ? "mass_kg"
                                                                               : "wire_technology_A_m_per_kg";
    throw t.error(key, e.what(),
                  "turns with max_current_A (Eq. 19), or mass_kg with wire_technology_A_m_per_kg (Eq. 82)");
  }
  if (capability) {
    auto& limits = scenario.simulation.limits;
    if (limits.dipole_Am2) {
      throw t.error(d.turns ? "turns" : "mass_kg",
                    "the coil design gives a dipole limit, and [simulation] dipole_limit_Am2 gives another",
                    "one of the two");
    }
    limits.dipole_Am2 = capability->max_dipole_Am2;
    limits.dipole_limit_origin = "[coils] " + capability->formula;
  }
  scenario.coil_design = d;
  t.reject_unknown_keys();
}

/// The trim must be within the hardware: the nominal dipole (Eq. 49) within the dipole limit, and RW-3's nominal
/// rate (Eqs. 56-57) within its speed limit.
void check_trim_within_limits(const Scenario& scenario, TableReader& root) {
  const auto& limits = scenario.simulation.limits;
  if (!limits.dipole_Am2 && !limits.wheel_speed_rad_s) return;
  const model::SteadySpin trim = model::steady_spin(scenario.parameters);
  if (limits.dipole_Am2 && std::abs(trim.dipole_Am2) > *limits.dipole_Am2) {
    const bool from_coils = scenario.coil_design && limits.dipole_limit_origin.rfind("[coils]", 0) == 0;
    auto table = root.table(from_coils ? "coils" : "simulation");
    const std::string key = !from_coils                   ? "dipole_limit_Am2"
                            : scenario.coil_design->turns ? "max_current_A"
                                                          : "mass_kg";
    throw table->error(
        key,
        fmt::format("the steady spin needs {:.4g} A·m² from coil 1 of each craft (Eq. 49), more than the "
                    "limit {:.4g} A·m² ({})",
                    std::abs(trim.dipole_Am2), *limits.dipole_Am2, limits.dipole_limit_origin),
        fmt::format("a limit of at least {:.4g} A·m²", std::abs(trim.dipole_Am2)));
  }
  if (limits.wheel_speed_rad_s && std::abs(trim.wheel_rate_rad_s) > *limits.wheel_speed_rad_s) {
    auto table = root.table("simulation");
    throw table->error("wheel_speed_limit_rpm",
                       fmt::format("the steady spin runs RW-3 at {:.6g} rpm relative to its body (Eqs. 56-57), beyond "
                                   "the speed limit {:.6g} rpm",
                                   trim.wheel_rate_rpm(), *limits.wheel_speed_rad_s * 60.0 / (2.0 * std::numbers::pi)),
                       fmt::format("a limit of at least {:.6g} rpm", std::abs(trim.wheel_rate_rpm())));
  }
}

/// [montecarlo]: samples, seed and [montecarlo.dispersions], one inline table per scenario key. The keys' own ranges
/// are checked when a Monte Carlo run starts (ensemble::check_dispersions), not at every load.
void read_montecarlo(TableReader& t, const toml::table& document, ensemble::MonteCarloSpec& spec) {
  if (auto v = t.optional_number("samples", detail::whole_number(1, kMaxMonteCarloSamples))) {
    spec.samples = static_cast<long>(*v);
  }
  if (auto v = t.optional_number("seed", detail::whole_number(0, 9007199254740992.0))) {
    spec.seed = static_cast<std::uint64_t>(*v);
  }
  if (auto dispersions = t.table("dispersions")) {
    const std::vector<std::string> keys = dispersions->all_keys();
    if (keys.size() > kMaxDispersions) {
      throw t.error("dispersions", fmt::format("{} dispersions", keys.size()),
                    fmt::format("at most {}", kMaxDispersions));
    }
    for (const std::string& key : keys) {
      auto d = dispersions->table(key);
      if (!d) throw dispersions->error(key, "expected an inline table { distribution = ..., ... }", "a table");
      try {
        (void)parse_override_path(key, dispersions->dotted("\"" + key + "\""));
      } catch (const ScenarioError&) {
        throw dispersions->error(key, "not a scenario key path", "a key as for --set, e.g. simulation.initial.r");
      }
      if (key.rfind("montecarlo", 0) == 0) {
        throw dispersions->error(key, "a dispersion cannot set the [montecarlo] table itself", "a scenario key");
      }
      ensemble::Dispersion dispersion;
      dispersion.key = key;
      const std::string kind = d->string("distribution", {"normal", "uniform"}, "");
      if (kind.empty()) throw d->error("distribution", "required key is missing", "\"normal\" or \"uniform\"");
      const detail::NumberRule finite{"finite", [](double v) { return std::isfinite(v); }};
      if (kind == "normal") {
        dispersion.distribution = ensemble::Distribution::kNormal;
        dispersion.sigma = d->number("sigma", detail::in_range(0.0, 1e12));
        dispersion.truncate_sigma = d->optional_number("truncate_sigma", detail::in_range(0.5, 10.0)).value_or(3.0);
        const std::optional<double> nominal = key.rfind("simulation.initial.", 0) == 0
                                                  ? detail::number_at(document, key).value_or(0.0)
                                                  : detail::number_at(document, key);
        const std::optional<double> mean = d->optional_number("mean", finite);
        if (!mean && !nominal) {
          throw d->error("mean", fmt::format("{} has no number in the scenario to disperse about", key),
                         "give mean, or set the key in the scenario");
        }
        dispersion.mean = mean ? *mean : *nominal;
      } else {
        dispersion.distribution = ensemble::Distribution::kUniform;
        dispersion.low = d->number("low", finite);
        dispersion.high = d->number("high", finite);
        if (!(dispersion.high >= dispersion.low)) {
          throw d->error("high", fmt::format("high {:g} is below low {:g}", dispersion.high, dispersion.low),
                         "high >= low");
        }
      }
      d->reject_unknown_keys();
      spec.dispersions.push_back(dispersion);
    }
  }
  t.reject_unknown_keys();
}

}  // namespace

Scenario parse_scenario(std::string_view text, const std::string& source, std::span<const Override> overrides) {
  toml::table document;
  try {
    document = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw detail::syntax_error(e, source);
  }
  detail::OverrideOrigins origins;
  detail::apply_overrides(document, overrides, origins);
  Scenario scenario;
  scenario.source = source;
  scenario.file_text = std::string(text);
  scenario.overrides.assign(overrides.begin(), overrides.end());
  scenario.text = overrides.empty() ? scenario.file_text : detail::effective_text(document, overrides);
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
  p.craft_a = read_craft(*craft);
  auto craft_b = root.table("spacecraft_b");
  p.craft_b = craft_b ? read_craft(*craft_b) : p.craft_a;

  scenario.lqr = control::paper_lqr_weights();
  if (auto lqr = root.table("lqr")) read_lqr(*lqr, scenario);

  if (auto simulation = root.table("simulation")) read_simulation(*simulation, scenario);

  if (auto m = root.table("model")) {
    p.wheel_stores_momentum = m->boolean("wheel_stores_momentum", true);
    m->reject_unknown_keys();
  }
  if (auto coils = root.table("coils")) read_coils(*coils, scenario);
  if (auto montecarlo = root.table("montecarlo")) read_montecarlo(*montecarlo, document, scenario.montecarlo);
  root.reject_unknown_keys();
  check_model_rules(p, root, craft_b.has_value());
  check_trim_within_limits(scenario, root);
  return scenario;
}

Scenario load_scenario(const std::filesystem::path& path, std::span<const Override> overrides) {
  return parse_scenario(detail::read_scenario_file(path), path.string(), overrides);
}

Scenario reparse_scenario(const Scenario& scenario, std::span<const Override> more) {
  std::vector<Override> all = scenario.overrides;
  all.insert(all.end(), more.begin(), more.end());
  return parse_scenario(scenario.file_text, scenario.source, all);
}

std::string read_scenario_text(const std::filesystem::path& path) { return detail::read_scenario_file(path); }

std::string_view paper_scenario_text() { return detail::kPaperScenarioToml; }

Scenario paper_scenario(std::span<const Override> overrides) {
  return parse_scenario(paper_scenario_text(), kEmbeddedName, overrides);
}

}  // namespace emff::io
