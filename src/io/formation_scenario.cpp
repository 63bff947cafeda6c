#include "emff/io/formation_scenario.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

#include "emff/physics/rotations.hpp"
#include "formation_control_reader.hpp"
#include "scenario_keys.hpp"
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
                    "position_m (the nominal place), an optional nominal attitude, trim_dipole_G_Am2, the initial_* "
                    "deviations and "
                    "[spacecraft.weights]");
    }
  }
}

/// A closed-loop craft's initial_* keys as named start values (sim::FormationPlant's start axes): its deviation from
/// its nominal place on the steady spin. Only the keys the file gives.
void read_start(TableReader& t, const std::string& craft, sim::NamedValues& start) {
  struct Key {
    const char* key;
    const char* stem;
    const char* suffix;
    double limit;
  };
  const Key keys[] = {{"initial_offset_m", "offset", "_m", kMaxPosition_m},
                      {"initial_velocity_offset_m_s", "velocity", "_m_s", kMaxVelocity_m_s},
                      {"initial_attitude_error_rad", "attitude", "_rad", 3.0},
                      {"initial_rate_offset_rad_s", "rate", "_rad_s", kMaxBodyRate_rad_s}};
  for (const Key& k : keys) {
    if (!t.has(k.key)) continue;
    const auto v = t.triple(k.key, symmetric(k.limit));
    if (std::string(k.stem) == "attitude" && !(vector3(v).norm() < 3.0)) {
      throw t.error(k.key, fmt::format("a rotation of {:g} rad", vector3(v).norm()),
                    "a rotation vector of norm below 3 rad (the chart of attitude errors ends at π)");
    }
    for (int c = 0; c < 3; ++c) {
      start.emplace_back(fmt::format("{}.{}_{}{}", craft, k.stem, "xyz"[c], k.suffix), v[static_cast<std::size_t>(c)]);
    }
  }
}

/// `control` is set for a closed-loop file: the craft's weights are read into `weights`.
FormationCraft read_craft(const toml::table& table, std::size_t index, const std::string& source,
                          const FormationControl* control, control::CraftLqrWeights* weights,
                          control::CraftWeightsGiven* given, sim::CraftActuatorLimits* limits, sim::NamedValues* start,
                          const detail::OverrideOrigins* origins) {
  TableReader t(table, fmt::format("spacecraft[{}]", index + 1), source, origins);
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
    if (t.has("trim_dipole_G_Am2")) {
      c.trim_dipole_G_Am2 = vector3(t.triple("trim_dipole_G_Am2", symmetric(kMaxDipole_Am2)));
    }
    read_start(t, c.name, *start);
    *limits = detail::read_craft_limits(t, true);
    *weights = control->weights.craft.front();
    *given = control->weights.given.front();
    if (auto w = t.table("weights")) *weights = detail::read_craft_weights(*w, *weights, *given);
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

void read_open_loop_simulation(TableReader& t, sim::FormationSimulationOptions& o) {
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
  static const std::set<std::string> known = {"formation", "simulation", "spacecraft", "spin",
                                              "control",   "coils",      "montecarlo"};
  for (const auto& [key, value] : document) {
    const std::string name(key.str());
    if (!known.count(name)) {
      throw ScenarioError(source, static_cast<int>(value.source().begin.line), name, "unknown key",
                          "one of: formation, simulation, spacecraft, spin, control, coils, montecarlo");
    }
    if ((name == "control" || name == "coils" || name == "montecarlo") && !document.contains("spin")) {
      throw ScenarioError(source, static_cast<int>(value.source().begin.line), name,
                          fmt::format("[{}] without [spin]: an open-loop formation has no closed loop", name),
                          fmt::format("a [spin] table (the steady spin to control about), or no [{}]", name));
    }
  }
}

/// What a formation's shared keys allow: attitudes to 3 rad (its chart of attitude errors ends at π), coils that do not
/// overlap at the closest nominal separation, offsets (expansions) below 100 %.
detail::SharedKeyRules formation_key_rules(const std::vector<FormationCraft>& craft) {
  double closest = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < craft.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) closest = std::min(closest, (craft[i].position_m - craft[j].position_m).norm());
  }
  detail::SharedKeyRules rules;
  rules.max_angle_rad = 3.0;
  rules.angle_reason = "below π: the chart of attitude errors ends there";
  rules.max_coil_radius_m = 0.5 * closest;
  rules.coil_radius_reason = "half the closest nominal separation: the craft's coils must not overlap";
  rules.offset_range_percent = [](const ScenarioCommon& s) {
    return std::pair{-100.0, 100.0 * s.simulation.bounds.escape_fraction};
  };
  rules.offset_reason = "the array's expansion about its centre of mass; a run refuses one beyond its bounds";
  return rules;
}

/// The open-loop keys of [simulation], refused in a closed-loop file with the reason.
void refuse_open_loop_keys(const TableReader& t) {
  for (const char* open_loop_only :
       {"absolute_tolerance_position_m", "absolute_tolerance_velocity_m_s", "absolute_tolerance_quaternion",
        "absolute_tolerance_body_rate_rad_s", "absolute_tolerance_wheel_rate_rad_s", "close_approach_m"}) {
    if (t.has(open_loop_only)) {
      throw t.error(open_loop_only, "an open-loop key in a closed-loop formation",
                    "the closed loop's absolute tolerances are rtol × each state's natural size, and its divergence "
                    "bounds keep the craft apart (divergence_separation_fraction)");
    }
  }
}

/// [simulation.initial] of a closed-loop formation: `expansion_percent`, and per craft a table of its start axes
/// (`<craft>.offset_x_m = ...`, TOML's dotted keys), merged with the craft's own initial_* keys (`start`).
sim::NamedValues merged_start(TableReader& t, const std::vector<FormationCraft>& craft, sim::NamedValues start) {
  auto given = [&start](const std::string& name) {
    return std::any_of(start.begin(), start.end(), [&name](const auto& v) { return v.first == name; });
  };
  const std::string craft_names = fmt::format("{}", fmt::join(
                                                        [&craft] {
                                                          std::vector<std::string> names;
                                                          for (const auto& c : craft) names.push_back(c.name);
                                                          return names;
                                                        }(),
                                                        ", "));
  const std::string axes =
      "offset_{x,y,z}_m, velocity_{x,y,z}_m_s, attitude_{x,y,z}_rad, rate_{x,y,z}_rad_s, wheel_rate_<k>_rad_s";
  for (const std::string& key : t.all_keys()) {
    if (key == "expansion_percent") {
      start.emplace_back(key, t.optional_number(key, detail::in_range(-100.0, 100.0)).value());
      continue;
    }
    const auto who =
        std::find_if(craft.begin(), craft.end(), [&key](const FormationCraft& c) { return c.name == key; });
    if (who == craft.end()) {
      throw t.error(key, "neither expansion_percent nor a spacecraft's name",
                    fmt::format("expansion_percent, or a table per craft ({}) of its {}", craft_names, axes));
    }
    auto axes_table = t.table(key);
    if (!axes_table) throw t.error(key, "expected a table of the craft's start axes", axes);
    Eigen::Vector3d rotation = Eigen::Vector3d::Zero();
    for (const std::string& axis : axes_table->all_keys()) {
      const std::string name = key + "." + axis;
      bool known = false;
      double limit = kMaxPosition_m;
      for (const auto& [stem, suffix, bound] :
           {std::tuple{"offset", "_m", kMaxPosition_m}, std::tuple{"velocity", "_m_s", kMaxVelocity_m_s},
            std::tuple{"attitude", "_rad", 3.0}, std::tuple{"rate", "_rad_s", kMaxBodyRate_rad_s}}) {
        for (int c = 0; c < 3; ++c) {
          if (axis == fmt::format("{}_{}{}", stem, "xyz"[c], suffix)) {
            known = true;
            limit = bound;
          }
        }
      }
      for (int k = 0; k < 3; ++k) {
        if (axis == fmt::format("wheel_rate_{}_rad_s", k + 1) && who->parameters.wheel_stores_momentum(k)) {
          known = true;
          limit = kMaxWheelRate_rad_s;
        }
      }
      if (!known) throw axes_table->error(axis, "unknown start axis", axes + " (a wheel's only if it stores momentum)");
      if (given(name)) {
        throw axes_table->error(axis, fmt::format("{} is also set by the craft's initial_* keys", name),
                                "one of the two");
      }
      const double value = axes_table->optional_number(axis, symmetric(limit)).value();
      if (axis.rfind("attitude_", 0) == 0) rotation(axis[9] - 'x') = value;
      start.emplace_back(name, value);
    }
    if (!(rotation.norm() < 3.0)) {
      throw t.error(key, fmt::format("the attitude start turns {} by {:g} rad", key, rotation.norm()),
                    "a rotation vector of norm below 3 rad (the chart of attitude errors ends at π)");
    }
    axes_table->reject_unknown_keys();
  }
  return start;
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
    r.names.push_back(c.name);
  }
  r.spin_rate_rad_s = control->spin_rate_rad_s;
  r.wheel_momentum = control->wheel_momentum;
  r.choice = control->trim_choice;
  if (!craft.empty() && craft.front().trim_dipole_G_Am2) {
    for (const auto& c : craft) r.dipoles_G_Am2.push_back(*c.trim_dipole_G_Am2);
  }
  return r;
}

std::vector<std::string> FormationScenario::craft_names() const {
  std::vector<std::string> names;
  for (const auto& c : craft) names.push_back(c.name);
  return names;
}

bool is_formation_scenario_text(std::string_view text) {
  try {
    const toml::table document = toml::parse(text);
    return document.contains("formation");
  } catch (const toml::parse_error&) {
    return false;
  }
}

FormationScenario parse_formation_scenario(std::string_view text, const std::string& source,
                                           std::span<const Override> overrides) {
  FormationScenario scenario;
  const auto [document, origins] = detail::open_document(text, source, overrides, scenario);
  TableReader root(document, "", source, &origins);
  reject_unknown_root_keys(document, source);

  auto formation = root.table("formation");
  if (!formation) throw root.error("formation", "required table [formation] is missing", "a [formation] table");
  const toml::table& formation_table = *document.get("formation")->as_table();
  scenario.name = optional_name(*formation, formation_table, "name").value_or(name_from_source(source));
  formation->reject_unknown_keys();

  const bool closed_loop = document.contains("spin");
  if (closed_loop) scenario.control = detail::read_formation_control(root);
  const std::vector<const toml::table*> tables = craft_tables(document, root);
  std::vector<control::CraftLqrWeights> weights(tables.size());
  std::vector<control::CraftWeightsGiven> given(tables.size());
  sim::NamedValues craft_start;
  scenario.limits.craft.resize(tables.size());
  for (std::size_t i = 0; i < tables.size(); ++i) {
    scenario.craft.push_back(read_craft(*tables[i], i, source, scenario.control ? &*scenario.control : nullptr,
                                        &weights[i], &given[i], &scenario.limits.craft[i], &craft_start, &origins));
  }
  if (scenario.control) {
    // Given trim dipoles: on every craft or on none, and not with a choice among searched ones.
    const auto given_dipoles = std::count_if(scenario.craft.begin(), scenario.craft.end(),
                                             [](const FormationCraft& c) { return c.trim_dipole_G_Am2.has_value(); });
    if (given_dipoles > 0 && given_dipoles < static_cast<std::ptrdiff_t>(scenario.craft.size())) {
      const auto missing = std::find_if(scenario.craft.begin(), scenario.craft.end(),
                                        [](const FormationCraft& c) { return !c.trim_dipole_G_Am2.has_value(); });
      const auto index = static_cast<std::size_t>(missing - scenario.craft.begin());
      TableReader t(*tables[index], fmt::format("spacecraft[{}]", index + 1), source, &origins);
      throw t.error("trim_dipole_G_Am2",
                    fmt::format("given on {} of the {} craft, not on \"{}\"", given_dipoles, scenario.craft.size(),
                                missing->name),
                    "on every craft (the trim is then checked, not searched) or on none");
    }
    if (given_dipoles > 0 && scenario.control->trim_choice == model::TrimChoice::kMostControllable) {
      throw root.table("spin")->error("trim",
                                      "\"most_controllable\" chooses among searched trims, but every craft gives "
                                      "trim_dipole_G_Am2",
                                      "\"least_norm\" (the default) with given dipoles, or no trim_dipole_G_Am2");
    }
    scenario.control->weights.craft = std::move(weights);
    // Every family given for every craft: the scenario's weights are complete, nothing is derived.
    const bool all_given = std::all_of(given.begin(), given.end(), [](const control::CraftWeightsGiven& g) {
      return std::all_of(g.begin(), g.end(), [](bool b) { return b; });
    });
    if (all_given) {
      scenario.control->weights.given.clear();
    } else {
      scenario.control->weights.given = std::move(given);
    }
  }
  check_names_and_separations(scenario.craft, tables, source);

  auto simulation = root.table("simulation");
  if (!closed_loop) {
    if (!simulation) {
      throw root.error("simulation", "required table [simulation] is missing",
                       "a [simulation] table with horizon_s and output_interval_s");
    }
    read_open_loop_simulation(*simulation, scenario.open_loop);
    scenario.limits.craft.clear();
    return scenario;
  }
  const detail::SharedKeyRules rules = formation_key_rules(scenario.craft);
  if (simulation) {
    refuse_open_loop_keys(*simulation);
    detail::read_run_keys(*simulation, rules, scenario);
    if (auto initial = simulation->table("initial")) {
      craft_start = merged_start(*initial, scenario.craft, std::move(craft_start));
      initial->reject_unknown_keys();
    }
    simulation->reject_unknown_keys();
  }
  if (!craft_start.empty()) scenario.start = std::move(craft_start);
  if (auto coils = root.table("coils")) detail::read_coils(*coils, rules, scenario);
  if (auto montecarlo = root.table("montecarlo")) detail::read_montecarlo(*montecarlo, document, scenario.montecarlo);
  return scenario;
}

}  // namespace emff::io
