#include "emff/ensemble/closed_loop_case.hpp"

#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "emff/sim/formation_plant.hpp"
#include "emff/sim/pair_plant.hpp"

namespace emff::ensemble {
namespace {

std::shared_ptr<const sim::ClosedLoopPlant> pair_plant(const PairDesign& d, const io::ScenarioCommon& s,
                                                       const std::optional<model::CoilGeometry>& coils) {
  return std::make_shared<sim::PairPlant>(d.model, d.linearization, d.design.lqr.K, s.limits, coils);
}

std::shared_ptr<const sim::ClosedLoopPlant> formation_plant(const std::shared_ptr<const sim::DesignedFormation>& f,
                                                            const io::FormationScenario& s,
                                                            const std::optional<model::CoilGeometry>& coils) {
  return std::make_shared<sim::FormationPlant>(f, s.craft_names(), s.limits, coils);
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
  ClosedLoopCase c{std::move(scenario), nominal.level, nullptr, nominal.pair, nominal.formation};
  if (c.scenario.is_pair() != nominal.scenario.is_pair()) {
    throw std::invalid_argument("with_scenario: a scenario of another kind than the nominal's");
  }
  if (const io::PairScenario* s = c.scenario.pair()) {
    c.plant = pair_plant(*c.pair, *s, s->near_field_coils);
  } else {
    require_trim_within_limits(*c.scenario.formation(), *c.formation);
    c.plant = formation_plant(c.formation, *c.scenario.formation(), c.scenario.formation()->near_field_coils);
  }
  return c;
}

}  // namespace emff::ensemble
