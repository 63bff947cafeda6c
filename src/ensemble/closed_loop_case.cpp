#include "emff/ensemble/closed_loop_case.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "emff/sim/formation_plant.hpp"
#include "emff/sim/pair_plant.hpp"

namespace emff::ensemble {
namespace {

/// The pair's plant: the design's law on the scenario's spacecraft (the design's own unless they differ).
std::shared_ptr<const sim::ClosedLoopPlant> pair_plant(const PairDesign& d, const io::PairScenario& s,
                                                       const std::optional<model::CoilGeometry>& coils) {
  std::optional<model::TwoCraftParameters> plant;
  if (!(s.parameters == d.model.parameters())) plant = s.parameters;
  return std::make_shared<sim::PairPlant>(d.model, d.linearization, d.design.lqr.K, s.limits, coils, plant);
}

/// A formation's plant: the design's law on the scenario's craft (the design's own unless they differ).
std::shared_ptr<const sim::ClosedLoopPlant> formation_plant(const std::shared_ptr<const sim::DesignedFormation>& f,
                                                            const io::FormationScenario& s,
                                                            const std::optional<model::CoilGeometry>& coils) {
  std::vector<model::FreeCraftParameters> craft;
  for (const io::FormationCraft& c : s.craft) craft.push_back(c.parameters);
  std::optional<std::vector<model::FreeCraftParameters>> plant;
  if (craft != f->model.craft()) plant = std::move(craft);
  return std::make_shared<sim::FormationPlant>(f, s.craft_names(), s.limits, coils, plant);
}

/// What the design fixed and `plant` must share with `design`: the operating point (the pair's radius and spin; a
/// formation's craft, names, places, attitudes, spin and trim), and which wheels store momentum. Empty when nothing
/// differs, else what does.
std::string operating_point_difference(const io::Scenario& design, const io::Scenario& plant) {
  if (design.is_pair() != plant.is_pair()) return "a scenario of another kind";
  if (const io::PairScenario* p = plant.pair()) {
    const model::TwoCraftParameters &a = design.pair()->parameters, &b = p->parameters;
    if (a.radius_m != b.radius_m)
      return fmt::format("another radius ({:.9g} m, designed for {:.9g} m)", b.radius_m, a.radius_m);
    if (a.spin_rate_rad_s != b.spin_rate_rad_s) {
      return fmt::format("another spin rate ({:.9g} rad/s, designed for {:.9g} rad/s)", b.spin_rate_rad_s,
                         a.spin_rate_rad_s);
    }
    if (a.wheel_stores_momentum != b.wheel_stores_momentum) return "another [model] wheel_stores_momentum";
    return {};
  }
  const model::FormationTrimRequest a = design.formation()->trim_request(), b = plant.formation()->trim_request();
  if (a.craft.size() != b.craft.size())
    return fmt::format("{} craft (designed for {})", b.craft.size(), a.craft.size());
  if (a.names != b.names) return "other craft names";
  for (std::size_t i = 0; i < a.craft.size(); ++i) {
    if (a.positions_m[i] != b.positions_m[i]) return fmt::format("another place of {}", a.names[i]);
    if (!a.attitudes_GB.empty() && a.attitudes_GB[i] != b.attitudes_GB[i]) {
      return fmt::format("another attitude of {}", a.names[i]);
    }
    for (int k = 0; k < 3; ++k) {
      if (a.craft[i].wheel_stores_momentum(k) != b.craft[i].wheel_stores_momentum(k)) {
        return fmt::format("another kind of wheel {} on {} (storing momentum or a torque source)", k + 1, a.names[i]);
      }
    }
  }
  if (a.spin_rate_rad_s != b.spin_rate_rad_s) return "another spin rate";
  if (a.dipoles_G_Am2 != b.dipoles_G_Am2 || a.choice != b.choice || a.wheel_momentum != b.wheel_momentum) {
    return "another trim ([spin] trim, wheel_momentum or the craft's trim_dipole_G_Am2)";
  }
  return {};
}

/// A formation's trim must be within its hardware: every coil's dipole within its limit, every torque-source motor's
/// steady torque within its limit, every momentum wheel's rate within its speed limit (as the pair's reader checks
/// its trim at load).
void require_trim_within_limits(const io::FormationScenario& s, const sim::DesignedFormation& f) {
  const sim::ActuatorLimits& limits = s.limits;
  // The key the limit came from: the craft's own, else the array's ([simulation], or the coil design's current).
  auto key = [&limits, &s](std::size_t craft, int axis, const char* own, const char* array) {
    const auto member = std::string(own) == "dipole_limit_Am2"  ? &sim::CraftActuatorLimits::dipole_Am2
                        : std::string(own) == "torque_limit_Nm" ? &sim::CraftActuatorLimits::torque_Nm
                                                                : &sim::CraftActuatorLimits::wheel_speed_rad_s;
    if (craft < limits.craft.size() && (limits.craft[craft].*member)[static_cast<std::size_t>(axis)]) {
      return fmt::format("spacecraft[{}].{}", craft + 1, own);
    }
    if (member == &sim::CraftActuatorLimits::dipole_Am2 && limits.dipole_limit_origin.rfind("[coils]", 0) == 0) {
      return std::string(s.coil_design && s.coil_design->turns ? "coils.max_current_A" : "coils.mass_kg");
    }
    return std::string(array);
  };
  for (std::size_t i = 0; i < s.craft.size(); ++i) {
    const int craft = static_cast<int>(i);
    const std::string& name = s.craft[i].name;
    const auto& p = s.craft[i].parameters;
    for (int a = 0; a < 3; ++a) {
      const double dipole = std::abs(f.trim.dipole_B_Am2[i](a));
      if (const auto limit = limits.dipole(craft, a); limit && dipole > *limit) {
        throw io::ScenarioError(
            s.source, 0, key(i, a, "dipole_limit_Am2", "simulation.dipole_limit_Am2"),
            fmt::format("the steady spin needs {:.4g} A·m² from {}'s coil {}, more than its limit {:.4g} A·m² ({})",
                        dipole, name, a + 1, *limit,
                        limits.dipole_limit_origin.empty() ? "its own" : limits.dipole_limit_origin),
            fmt::format("a limit of at least {:.4g} A·m² (per craft, or [simulation] dipole_limit_Am2 or [coils])",
                        dipole));
      }
      const double torque = std::abs(f.trim.motor_torque_Nm[i](a));
      if (const auto limit = limits.torque(craft, a); limit && torque > *limit) {
        throw io::ScenarioError(
            s.source, 0, key(i, a, "torque_limit_Nm", "simulation.torque_limit_Nm"),
            fmt::format("the steady spin needs {:.4g} N·m from {}'s wheel motor {}, more than its limit {:.4g} N·m",
                        torque, name, a + 1, *limit),
            fmt::format("a limit of at least {:.4g} N·m", torque));
      }
      const double rate = std::abs(f.trim.wheel_rate_rad_s[i](a));
      if (const auto limit = limits.wheel_speed(craft, a); p.wheel_stores_momentum(a) && limit && rate > *limit) {
        const double rpm = 60.0 / (2.0 * std::numbers::pi);
        throw io::ScenarioError(
            s.source, 0, key(i, a, "wheel_speed_limit_rpm", "simulation.wheel_speed_limit_rpm"),
            fmt::format("the steady spin runs {}'s wheel {} at {:.6g} rpm relative to its body, beyond its speed limit "
                        "{:.6g} rpm",
                        name, a + 1, rate * rpm, *limit * rpm),
            fmt::format("a limit of at least {:.6g} rpm", rate * rpm));
      }
    }
  }
}

}  // namespace

Eigen::VectorXd ClosedLoopCase::scenario_start() const {
  const auto& start = scenario.common().start;
  return start ? plant->start(*start) : Eigen::VectorXd::Zero(plant->start_size());
}

Eigen::VectorXd ClosedLoopCase::default_start() const {
  if (scenario.common().start || !scenario.is_pair()) return scenario_start();
  return plant->start({{"r", 0.10 * pair->linearization.trim.radius_m}});
}

ClosedLoopCase prepare_case(io::Scenario scenario, const std::string& level) {
  const std::string chosen = scenario.checked_cost_level(level);
  ClosedLoopCase c{std::move(scenario), chosen, nullptr, nullptr, nullptr};
  if (const io::PairScenario* s = c.scenario.pair()) {
    model::TwoCraftModel model(s->parameters);
    linear::Linearization lin = linear::linearize_about_steady_spin(model, 0.0);
    control::SteadySpinLqr design = control::design_steady_spin_lqr(lin, s->lqr, chosen);
    auto pair = std::make_shared<PairDesign>(PairDesign{std::move(model), std::move(lin), std::move(design)});
    c.plant = pair_plant(*pair, *s, s->near_field_coils);
    c.pair = std::move(pair);
    return c;
  }
  const io::FormationScenario& s = *c.scenario.formation();
  // The refusals name the file: which array could not be held or designed.
  try {
    c.formation = sim::design_formation(s.trim_request(), s.control->weights, chosen, s.limits);
  } catch (const model::FormationTrimError& e) {
    throw model::FormationTrimError(fmt::format("{}: {}", s.source, e.what()));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(fmt::format("{}: {}", s.source, e.what()));
  }
  require_trim_within_limits(s, *c.formation);
  c.plant = formation_plant(c.formation, s, s.near_field_coils);
  return c;
}

std::shared_ptr<const sim::ClosedLoopPlant> plant_with_force_model(const ClosedLoopCase& c,
                                                                   const std::optional<model::CoilGeometry>& coils) {
  if (const io::PairScenario* s = c.scenario.pair()) return pair_plant(*c.pair, *s, coils);
  return formation_plant(c.formation, *c.scenario.formation(), coils);
}

ClosedLoopCase with_scenario(const ClosedLoopCase& nominal, io::Scenario scenario) {
  if (const std::string difference = operating_point_difference(nominal.scenario, scenario); !difference.empty()) {
    throw std::invalid_argument(fmt::format(
        "{} cannot run the design of {}: it has {}, and the design's trim, reference and gain are for the design's "
        "operating point (design it on its own, or run a Monte Carlo with --redesign)",
        scenario.common().source, nominal.scenario.common().source, difference));
  }
  ClosedLoopCase c{std::move(scenario), nominal.level, nullptr, nominal.pair, nominal.formation};
  if (const io::PairScenario* s = c.scenario.pair()) {
    c.plant = pair_plant(*c.pair, *s, s->near_field_coils);
  } else {
    require_trim_within_limits(*c.scenario.formation(), *c.formation);
    c.plant = formation_plant(c.formation, *c.scenario.formation(), c.scenario.formation()->near_field_coils);
  }
  return c;
}

}  // namespace emff::ensemble
