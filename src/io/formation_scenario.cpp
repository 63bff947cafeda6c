#include "emff/io/formation_scenario.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "emff/physics/rotations.hpp"
#include "formation_control_reader.hpp"
#include "toml_reader.hpp"

namespace emff::io {

using detail::NumberRule;
using detail::TableReader;

namespace {

constexpr std::size_t kMaxCraft = 64;  // the dense Newton matrix is (16N)²; beyond this the run is impractical
constexpr double kQuaternionNormTolerance = 1e-6;
using detail::is_valid_name;
using detail::kNameRule;

NumberRule finite() {
  return {"finite", [](double v) { return std::isfinite(v); }};
}

// Physical ranges, checked at load (docs/scenarios.md): generous around any formation, tight enough that the forces
// (∝ μ²/d⁴), momenta and tolerances derived from them stay finite doubles.
constexpr double kMinMass_kg = 0.1, kMaxMass_kg = 1e5;
constexpr double kMinInertia_kg_m2 = 1e-4, kMaxInertia_kg_m2 = 1e8, kMaxFreeCraftWheelInertia_kg_m2 = 1e4;
constexpr double kMaxPosition_m = 1e6, kMaxVelocity_m_s = 1e3;          // 1000 km from the origin; 1 km/s relative
constexpr double kMaxBodyRate_rad_s = 10.0, kMaxWheelRate_rad_s = 1e4;  // ~1.6 rev/s body; ~95,000 rpm wheel
constexpr double kMaxDipole_Am2 = 1e12, kMaxTorque_Nm = 1e6, kMaxEulerAngle_rad = 1e3;

/// |value| <= limit.
NumberRule symmetric(double limit) { return detail::in_range(-limit, limit); }

std::string node_type_name(const toml::node& n) {
  if (n.is_table()) return "a table";
  if (n.is_array()) return "an array";
  if (n.is_string()) return "a string";
  if (n.is_integer()) return "an integer";
  if (n.is_floating_point()) return "a number";
  if (n.is_boolean()) return "a boolean";
  return "a date/time";
}

/// An optional name-like string. TableReader only reads strings from a fixed set, so the value is checked here and
/// then passed through TableReader::string with itself as the only choice, which marks the key as read.
std::optional<std::string> optional_name(TableReader& reader, const toml::table& table, const std::string& key) {
  const toml::node* n = table.get(key);
  if (!n) return std::nullopt;
  if (!n->is_string()) throw reader.error(key, fmt::format("expected a string, got {}", node_type_name(*n)), kNameRule);
  const std::string value = n->as_string()->get();
  if (!is_valid_name(value)) throw reader.error(key, fmt::format("\"{}\" is not a valid name", value), kNameRule);
  return reader.string(key, {value}, value);
}

/// The file's stem as a name: characters a name may not hold become '_' (the name is part of output file names).
std::string name_from_source(const std::string& source) {
  std::string stem = std::filesystem::path(source).stem().string().substr(0, 32);
  for (char& c : stem) {
    if (!is_valid_name(std::string(1, c))) c = '_';
  }
  return stem.empty() ? std::string("formation") : stem;
}

Eigen::Vector3d vector3(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

Eigen::Vector3d optional_vector3(TableReader& t, const std::string& key, const detail::NumberRule& rule) {
  return t.has(key) ? vector3(t.triple(key, rule)) : Eigen::Vector3d::Zero();
}

Eigen::Vector4d read_attitude(TableReader& t) {
  const std::string quaternion_key = "attitude_quaternion_wxyz", euler_key = "attitude_euler_321_rad";
  const std::string allowed = fmt::format("exactly one of {} (4 numbers, norm within {:g} of 1) and {} (3 numbers)",
                                          quaternion_key, kQuaternionNormTolerance, euler_key);
  if (t.has(quaternion_key) == t.has(euler_key)) {
    throw t.error(t.has(quaternion_key) ? euler_key : quaternion_key,
                  t.has(quaternion_key) ? "the attitude is given twice" : "the attitude is missing", allowed);
  }
  if (t.has(quaternion_key)) {
    const auto v = t.numbers(quaternion_key, 4, finite());
    Eigen::Vector4d q(v[0], v[1], v[2], v[3]);
    if (!(std::abs(q.norm() - 1.0) <= kQuaternionNormTolerance)) {
      throw t.error(quaternion_key, fmt::format("the norm {:.9g} is not 1", q.norm()),
                    fmt::format("a unit quaternion [w, x, y, z] (norm within {:g} of 1)", kQuaternionNormTolerance));
    }
    return q / q.norm();  // exactly unit: the file's rounding is not a physical initial condition
  }
  const auto a = t.triple(euler_key, detail::in_range(-kMaxEulerAngle_rad, kMaxEulerAngle_rad));
  const Eigen::Matrix3d body_to_inertial = physics::dcm_321<double>(vector3(a));
  const Eigen::Quaterniond q(body_to_inertial);
  const Eigen::Vector4d wxyz(q.w(), q.x(), q.y(), q.z());
  return q.w() < 0 ? Eigen::Vector4d(-wxyz) : wxyz;  // q and −q are one attitude; pick w ≥ 0
}

void check_triangle_inequality(TableReader& t, const std::array<double, 3>& J) {
  for (int k = 0; k < 3; ++k) {
    const double others = J[(k + 1) % 3] + J[(k + 2) % 3];
    if (J[k] > others) {
      throw t.error("inertia_kg_m2",
                    fmt::format("inertia_kg_m2[{}] = {:g} exceeds the sum of the other two ({:g})", k, J[k], others),
                    "3 numbers > 0, each <= the sum of the other two (triangle inequality of a rigid body)");
    }
  }
}

/// The keys of a closed-loop craft that the trim computes instead.
void refuse_trimmed_keys(const TableReader& t) {
  for (const char* key :
       {"velocity_m_s", "body_rate_rad_s", "wheel_rate_rad_s", "dipole_Am2", "wheel_motor_torque_Nm"}) {
    if (t.has(key)) {
      throw t.error(key, "set by the trim in a closed-loop formation ([spin] given)",
                    "position_m (the nominal place), an optional nominal attitude, the initial_* deviations and "
                    "[spacecraft.weights]");
    }
  }
}

FormationCraftStart read_start(TableReader& t) {
  FormationCraftStart s;
  s.offset_m = optional_vector3(t, "initial_offset_m", symmetric(kMaxPosition_m));
  s.velocity_offset_m_s = optional_vector3(t, "initial_velocity_offset_m_s", symmetric(kMaxVelocity_m_s));
  s.attitude_error_rad = optional_vector3(t, "initial_attitude_error_rad", symmetric(3.0));
  if (!(s.attitude_error_rad.norm() < 3.0)) {
    throw t.error("initial_attitude_error_rad", fmt::format("a rotation of {:g} rad", s.attitude_error_rad.norm()),
                  "a rotation vector of norm below 3 rad (the chart of attitude errors ends at π)");
  }
  s.rate_offset_rad_s = optional_vector3(t, "initial_rate_offset_rad_s", symmetric(kMaxBodyRate_rad_s));
  return s;
}

/// `control` is set for a closed-loop file: the craft's weights are read into `weights`.
FormationCraft read_craft(const toml::table& table, std::size_t index, const std::string& source,
                          const FormationControl* control, control::CraftLqrWeights* weights) {
  TableReader t(table, fmt::format("spacecraft[{}]", index + 1), source);
  FormationCraft c;
  c.name = optional_name(t, table, "name").value_or(fmt::format("sc{}", index + 1));
  model::FreeCraftParameters& p = c.parameters;
  p.mass_kg = t.number("mass_kg", detail::in_range(kMinMass_kg, kMaxMass_kg));
  p.inertia_kg_m2 = t.triple("inertia_kg_m2", detail::in_range(kMinInertia_kg_m2, kMaxInertia_kg_m2));
  check_triangle_inequality(t, p.inertia_kg_m2);
  p.wheel_axial_inertia_kg_m2 =
      t.triple("wheel_axial_inertia_kg_m2", detail::in_range(0.0, kMaxFreeCraftWheelInertia_kg_m2));
  c.position_m = vector3(t.triple("position_m", symmetric(kMaxPosition_m)));
  if (control) {
    refuse_trimmed_keys(t);
    const bool attitude_given = t.has("attitude_quaternion_wxyz") || t.has("attitude_euler_321_rad");
    c.attitude_quaternion_wxyz = attitude_given ? read_attitude(t) : Eigen::Vector4d(1, 0, 0, 0);
    c.start = read_start(t);
    *weights = control->weights.craft.front();
    if (auto w = t.table("weights")) *weights = detail::read_craft_weights(*w, *weights);
  } else {
    c.velocity_m_s = vector3(t.triple("velocity_m_s", symmetric(kMaxVelocity_m_s)));
    c.attitude_quaternion_wxyz = read_attitude(t);
    c.body_rate_rad_s = optional_vector3(t, "body_rate_rad_s", symmetric(kMaxBodyRate_rad_s));
    c.wheel_rate_rad_s = optional_vector3(t, "wheel_rate_rad_s", symmetric(kMaxWheelRate_rad_s));
    c.dipole_Am2 = vector3(t.triple("dipole_Am2", symmetric(kMaxDipole_Am2)));
    c.wheel_motor_torque_Nm = optional_vector3(t, "wheel_motor_torque_Nm", symmetric(kMaxTorque_Nm));
  }
  t.reject_unknown_keys();
  return c;
}

void read_simulation(TableReader& t, sim::FormationSimulationOptions& o) {
  o.horizon_s = t.number("horizon_s", detail::in_range(1e-3, 1e8));
  o.output_interval_s = t.number("output_interval_s", detail::in_range(1e-3, 1e8));
  if (o.output_interval_s > o.horizon_s) {
    throw t.error("output_interval_s",
                  fmt::format("{:g} s is longer than horizon_s = {:g} s", o.output_interval_s, o.horizon_s),
                  "finite, > 0 and <= horizon_s");
  }
  if (auto v = t.optional_number("relative_tolerance", detail::in_range(1e-14, 1e-2))) {
    o.integrator.relative_tolerance = *v;
  }
  o.integrator.method = t.string("method", {"bdf", "adams"}, "bdf") == "bdf" ? sim::Method::kBdf : sim::Method::kAdams;
  sim::FormationAbsoluteTolerances& a = o.absolute_tolerances;
  a.position_m = t.optional_number("absolute_tolerance_position_m", detail::in_range(1e-15, 1e6));
  a.velocity_m_s = t.optional_number("absolute_tolerance_velocity_m_s", detail::in_range(1e-15, 1e6));
  a.quaternion = t.optional_number("absolute_tolerance_quaternion", detail::in_range(1e-15, 1e6));
  a.body_rate_rad_s = t.optional_number("absolute_tolerance_body_rate_rad_s", detail::in_range(1e-15, 1e6));
  a.wheel_rate_rad_s = t.optional_number("absolute_tolerance_wheel_rate_rad_s", detail::in_range(1e-15, 1e6));
  if (auto v = t.optional_number("close_approach_m", detail::in_range(0.0, kMinimumInitialSeparation_m))) {
    o.close_approach_m = *v;
  }
  if (auto v = t.optional_number("max_steps_per_output", detail::whole_number(1, 1e9))) {
    o.integrator.max_steps = static_cast<long>(*v);
  }
  t.reject_unknown_keys();
}

/// The [[spacecraft]] array: each element a table, at least two.
std::vector<const toml::table*> craft_tables(const toml::table& document, const TableReader& root) {
  const std::string allowed = fmt::format("2 to {} [[spacecraft]] tables", kMaxCraft);
  const toml::node* n = document.get("spacecraft");
  if (!n) throw root.error("spacecraft", "required array of tables [[spacecraft]] is missing", allowed);
  const toml::array* array = n->as_array();
  if (!array || !array->is_array_of_tables()) {
    throw root.error("spacecraft",
                     fmt::format("expected an array of tables [[spacecraft]], got {}", node_type_name(*n)), allowed);
  }
  if (array->size() < 2 || array->size() > kMaxCraft) {
    throw root.error("spacecraft", fmt::format("{} spacecraft given", array->size()), allowed);
  }
  std::vector<const toml::table*> tables;
  for (const toml::node& element : *array) tables.push_back(element.as_table());
  return tables;
}

void check_names_and_separations(const std::vector<FormationCraft>& craft,
                                 const std::vector<const toml::table*>& tables, const std::string& source) {
  for (std::size_t j = 0; j < craft.size(); ++j) {
    const TableReader t(*tables[j], fmt::format("spacecraft[{}]", j + 1), source);
    for (std::size_t i = 0; i < j; ++i) {
      if (craft[i].name == craft[j].name) {
        throw t.error("name", fmt::format("\"{}\" is also the name of spacecraft[{}]", craft[j].name, i + 1),
                      "a name no other spacecraft has");
      }
      const double separation = (craft[j].position_m - craft[i].position_m).norm();
      if (!(separation > kMinimumInitialSeparation_m)) {
        throw t.error(
            "position_m",
            fmt::format("{} is {:g} m from {} (spacecraft[{}])", craft[j].name, separation, craft[i].name, i + 1),
            fmt::format("every pair more than {:g} m apart (the far-field dipole model needs separations of "
                        "several coil radii)",
                        kMinimumInitialSeparation_m));
      }
    }
  }
}

void reject_unknown_root_keys(const toml::table& document, const std::string& source) {
  static const std::set<std::string> known = {"formation", "simulation", "spacecraft", "spin", "control"};
  for (const auto& [key, value] : document) {
    const std::string name(key.str());
    if (!known.count(name)) {
      throw ScenarioError(source, static_cast<int>(value.source().begin.line), name, "unknown key",
                          "one of: formation, simulation, spacecraft, spin, control");
    }
    if (name == "control" && !document.contains("spin")) {
      throw ScenarioError(source, static_cast<int>(value.source().begin.line), name,
                          "[control] without [spin]: an open-loop formation has no controller",
                          "a [spin] table (the steady spin to control about), or no [control]");
    }
  }
}

}  // namespace

model::NCraftModel FormationScenario::model() const {
  std::vector<model::FreeCraftParameters> parameters;
  for (const auto& c : craft) parameters.push_back(c.parameters);
  return model::NCraftModel(std::move(parameters));
}

Eigen::VectorXd FormationScenario::initial_state() const {
  using L = model::CraftStateLayout;
  Eigen::VectorXd x(L::kSize * static_cast<Eigen::Index>(craft.size()));
  for (std::size_t i = 0; i < craft.size(); ++i) {
    const FormationCraft& c = craft[i];
    const int o = L::start(static_cast<int>(i));
    x.segment<3>(o + L::kPosition) = c.position_m;
    x.segment<3>(o + L::kVelocity) = c.velocity_m_s;
    x.segment<4>(o + L::kQuaternion) = c.attitude_quaternion_wxyz;
    x.segment<3>(o + L::kBodyRate) = c.body_rate_rad_s;
    x.segment<3>(o + L::kWheelRate) = c.wheel_rate_rad_s;
  }
  return x;
}

Eigen::VectorXd FormationScenario::inputs() const {
  using L = model::CraftInputLayout;
  Eigen::VectorXd u(L::kSize * static_cast<Eigen::Index>(craft.size()));
  for (std::size_t i = 0; i < craft.size(); ++i) {
    const int o = L::start(static_cast<int>(i));
    u.segment<3>(o + L::kDipole) = craft[i].dipole_Am2;
    u.segment<3>(o + L::kMotorTorque) = craft[i].wheel_motor_torque_Nm;
  }
  return u;
}

model::FormationTrimRequest FormationScenario::trim_request() const {
  if (!control) throw std::logic_error("trim_request: an open-loop formation scenario has no steady spin");
  model::FormationTrimRequest r;
  for (const auto& c : craft) {
    r.craft.push_back(c.parameters);
    r.positions_m.push_back(c.position_m);
    r.attitudes_GB.push_back(c.attitude_quaternion_wxyz);
  }
  r.spin_rate_rad_s = control->spin_rate_rad_s;
  r.wheel_momentum = control->wheel_momentum;
  return r;
}

Eigen::VectorXd FormationScenario::initial_deviation(const model::RotatingFrameChart& chart) const {
  Eigen::VectorXd z = Eigen::VectorXd::Zero(chart.size());
  for (std::size_t i = 0; i < craft.size(); ++i) {
    const FormationCraftStart& s = craft[i].start;
    const int o = chart.craft_offset(static_cast<int>(i));
    z.segment<3>(o) = s.offset_m;
    z.segment<3>(o + 3) = s.velocity_offset_m_s;
    const double angle = s.attitude_error_rad.norm();
    z.segment<3>(o + 6) = angle > 0 ? Eigen::Vector3d(2.0 * std::tan(0.5 * angle) / angle * s.attitude_error_rad)
                                    : Eigen::Vector3d::Zero();
    z.segment<3>(o + 9) = s.rate_offset_rad_s;
  }
  return z;
}

bool is_formation_scenario_text(std::string_view text) {
  try {
    const toml::table document = toml::parse(text);
    return document.contains("formation");
  } catch (const toml::parse_error&) {
    return false;
  }
}

bool is_formation_control_scenario_text(std::string_view text) {
  try {
    const toml::table document = toml::parse(text);
    return document.contains("formation") && document.contains("spin");
  } catch (const toml::parse_error&) {
    return false;
  }
}

FormationScenario parse_formation_scenario(std::string_view text, const std::string& source,
                                           std::span<const Override> overrides) {
  toml::table document;
  try {
    document = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw detail::syntax_error(e, source);
  }
  detail::OverrideOrigins origins;
  detail::apply_overrides(document, overrides, origins);
  FormationScenario scenario;
  scenario.source = source;
  scenario.text = overrides.empty() ? std::string(text) : detail::effective_text(document, overrides);
  TableReader root(document, "", source, &origins);
  reject_unknown_root_keys(document, source);

  auto formation = root.table("formation");
  if (!formation) throw root.error("formation", "required table [formation] is missing", "a [formation] table");
  const toml::table& formation_table = *document.get("formation")->as_table();
  scenario.name = optional_name(*formation, formation_table, "name").value_or(name_from_source(source));
  formation->reject_unknown_keys();

  auto simulation = root.table("simulation");
  if (!simulation) {
    throw root.error("simulation", "required table [simulation] is missing",
                     "a [simulation] table with horizon_s and output_interval_s");
  }
  if (document.contains("spin")) {
    scenario.control = detail::read_formation_control(root);
    detail::read_closed_loop_simulation(*simulation, scenario.control->closed_loop);
  } else {
    read_simulation(*simulation, scenario.simulation);
  }

  const std::vector<const toml::table*> tables = craft_tables(document, root);
  std::vector<control::CraftLqrWeights> weights(tables.size());
  for (std::size_t i = 0; i < tables.size(); ++i) {
    scenario.craft.push_back(
        read_craft(*tables[i], i, source, scenario.control ? &*scenario.control : nullptr, &weights[i]));
  }
  if (scenario.control) scenario.control->weights.craft = std::move(weights);
  check_names_and_separations(scenario.craft, tables, source);
  return scenario;
}

FormationScenario load_formation_scenario(const std::filesystem::path& path, std::span<const Override> overrides) {
  return parse_formation_scenario(detail::read_scenario_file(path), path.string(), overrides);
}

}  // namespace emff::io
