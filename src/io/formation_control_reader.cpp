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

control::CraftLqrWeights read_craft_weights(TableReader& t, control::CraftLqrWeights w) {
  const NumberRule state = in_range(0.0, kMaxStateWeight), input = in_range(kMinInputWeight, kMaxInputWeight);
  w.position_per_m2 = triple_or(t, "position_per_m2", state, w.position_per_m2);
  w.velocity_s2_per_m2 = triple_or(t, "velocity_s2_per_m2", state, w.velocity_s2_per_m2);
  w.attitude_per_rad2 = triple_or(t, "attitude_per_rad2", state, w.attitude_per_rad2);
  w.attitude_rate_s2_per_rad2 = triple_or(t, "attitude_rate_s2_per_rad2", state, w.attitude_rate_s2_per_rad2);
  w.dipole_per_A2m4 = triple_or(t, "dipole_per_A2m4", input, w.dipole_per_A2m4);
  w.motor_torque_per_N2m2 = triple_or(t, "motor_torque_per_N2m2", input, w.motor_torque_per_N2m2);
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
  spin->reject_unknown_keys();

  auto control = root.table("control");
  if (!control) {
    throw root.error("control", "a closed-loop formation ([spin] given) needs a [control] table",
                     "a [control] table with [control.weights] and optionally [control.cost_levels]");
  }
  c.weights.cost_levels = {{"cheap", 1e-2}, {"reasonable", 1.0}, {"expensive", 1e2}};
  read_cost_levels(*control, c.weights.cost_levels);
  std::set<std::string> names;
  for (const auto& [name, factor] : c.weights.cost_levels) names.insert(name);
  c.default_cost_level =
      control->string("default_cost_level", names, names.count("reasonable") ? "reasonable" : *names.begin());
  auto weights = control->table("weights");
  if (!weights) {
    throw control->error("weights", "required table [control.weights] is missing",
                         "position_per_m2, velocity_s2_per_m2, attitude_per_rad2, attitude_rate_s2_per_rad2, "
                         "dipole_per_A2m4, motor_torque_per_N2m2 (3 numbers each)");
  }
  c.weights.craft.push_back(read_craft_weights(*weights, control::CraftLqrWeights{}));  // the defaults, for now
  control->reject_unknown_keys();
  return c;
}

}  // namespace emff::io::detail
