#include "formation_control_reader.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

namespace emff::io::detail {

namespace {

constexpr double kMinSpinPeriod_s = 60.0, kMaxSpinPeriod_s = 1e8;  // as the paper scenario: a minute to three years
constexpr double kMaxStateWeight = 1e30, kMinInputWeight = 1e-30, kMaxInputWeight = 1e30;

Eigen::Vector3d triple_or(TableReader& t, const std::string& key, const NumberRule& rule,
                          const Eigen::Vector3d& fallback) {
  if (!t.has(key)) return fallback;
  const auto v = t.triple(key, rule);
  return {v[0], v[1], v[2]};
}

}  // namespace

control::CraftLqrWeights read_craft_weights(TableReader& t, control::CraftLqrWeights w,
                                            control::CraftWeightsGiven& given) {
  const NumberRule state = in_range(0.0, kMaxStateWeight), input = in_range(kMinInputWeight, kMaxInputWeight);
  struct Family {
    const char* key;
    Eigen::Vector3d* value;
    const NumberRule* rule;
  };
  const Family families[] = {{"position_per_m2", &w.position_per_m2, &state},
                             {"velocity_s2_per_m2", &w.velocity_s2_per_m2, &state},
                             {"attitude_per_rad2", &w.attitude_per_rad2, &state},
                             {"attitude_rate_s2_per_rad2", &w.attitude_rate_s2_per_rad2, &state},
                             {"dipole_per_A2m4", &w.dipole_per_A2m4, &input},
                             {"motor_torque_per_N2m2", &w.motor_torque_per_N2m2, &input}};
  for (std::size_t k = 0; k < std::size(families); ++k) {
    if (!t.has(families[k].key)) continue;
    *families[k].value = triple_or(t, families[k].key, *families[k].rule, *families[k].value);
    given[k] = true;
  }
  t.reject_unknown_keys();
  return w;
}

FormationControl read_formation_control(TableReader& root) {
  FormationControl c;
  auto spin = root.table("spin");
  const std::string period_key = "period_s", rate_key = "rate_rad_s";
  const std::string allowed = fmt::format(
      "exactly one of {} (in [{:g}, {:g}] s, counterclockwise) and {} (nonzero, "
      "|value| in [{:.3g}, {:.3g}] rad/s; negative is clockwise)",
      period_key, kMinSpinPeriod_s, kMaxSpinPeriod_s, rate_key, 2 * std::numbers::pi / kMaxSpinPeriod_s,
      2 * std::numbers::pi / kMinSpinPeriod_s);
  if (spin->has(period_key) == spin->has(rate_key)) {
    throw spin->error(spin->has(period_key) ? rate_key : period_key,
                      spin->has(period_key) ? "the spin is given twice" : "the spin is missing", allowed);
  }
  if (spin->has(period_key)) {
    c.spin_rate_rad_s = 2 * std::numbers::pi / spin->number(period_key, in_range(kMinSpinPeriod_s, kMaxSpinPeriod_s));
  } else {
    const double low = 2 * std::numbers::pi / kMaxSpinPeriod_s, high = 2 * std::numbers::pi / kMinSpinPeriod_s;
    c.spin_rate_rad_s = spin->number(rate_key, {allowed, [low, high](double v) {
                                                  return std::isfinite(v) && std::abs(v) >= low && std::abs(v) <= high;
                                                }});
  }
  c.wheel_momentum = spin->string("wheel_momentum", {"cancel_own_share", "rest_relative_to_body"},
                                  "cancel_own_share") == "cancel_own_share"
                         ? model::WheelMomentumRule::kCancelOwnShare
                         : model::WheelMomentumRule::kRestRelativeToBody;
  c.trim_choice = spin->string("trim", {"least_norm", "most_controllable"}, "least_norm") == "least_norm"
                      ? model::TrimChoice::kLeastNorm
                      : model::TrimChoice::kMostControllable;
  spin->reject_unknown_keys();

  // [control] is optional: without it the array is designed at the default cost levels with Bryson's weights.
  c.weights.cost_levels = {{"cheap", 1e-2}, {"reasonable", 1.0}, {"expensive", 1e2}};
  auto control = root.table("control");
  if (!control) {
    c.default_cost_level = "reasonable";
    c.weights.craft.emplace_back();
    c.weights.given.emplace_back();
    return c;
  }
  read_cost_levels(*control, c.weights.cost_levels);
  std::set<std::string> names;
  for (const auto& [name, factor] : c.weights.cost_levels) names.insert(name);
  c.default_cost_level =
      control->string("default_cost_level", names, names.count("reasonable") ? "reasonable" : *names.begin());
  // [control.weights] is optional: a family no table gives follows from the array (Bryson's rule,
  // control/formation_default_weights.hpp), decided once the trim is known.
  control::CraftWeightsGiven given{};
  control::CraftLqrWeights defaults;
  if (auto weights = control->table("weights")) defaults = read_craft_weights(*weights, defaults, given);
  c.weights.craft.push_back(defaults);
  c.weights.given.push_back(given);
  control->reject_unknown_keys();
  return c;
}

}  // namespace emff::io::detail
