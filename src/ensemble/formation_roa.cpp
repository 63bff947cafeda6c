#include "emff/ensemble/formation_roa.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <stdexcept>

#include "emff/io/formation_control_output.hpp"
#include "emff/io/json.hpp"

namespace emff::ensemble {
namespace {

using Kind = FormationStartCoordinate::Kind;

struct QuantityName {
  Kind kind;
  const char* stem;  // "offset"
  const char* unit;  // "_m"
};
constexpr std::array<QuantityName, 4> kQuantities = {{{Kind::kOffset, "offset", "_m"},
                                                      {Kind::kVelocity, "velocity", "_m_s"},
                                                      {Kind::kAttitude, "attitude", "_rad"},
                                                      {Kind::kRate, "rate", "_rad_s"}}};
constexpr const char* kExpansionName = "expansion_percent";

Eigen::Vector3d& component_of(io::FormationCraftStart& s, Kind kind) {
  switch (kind) {
    case Kind::kOffset:
      return s.offset_m;
    case Kind::kVelocity:
      return s.velocity_offset_m_s;
    case Kind::kAttitude:
      return s.attitude_error_rad;
    default:
      return s.rate_offset_rad_s;
  }
}

/// The start with the coordinates set to the values, replacing the scenario's (an expansion replaces every craft's
/// position offset).
Eigen::VectorXd start_with(const FormationCase& c,
                           const std::vector<std::pair<FormationStartCoordinate, double>>& set) {
  io::FormationScenario s = c.scenario;
  double expansion = 0.0;
  for (const auto& [coordinate, value] : set) {
    if (coordinate.kind == Kind::kExpansion) {
      for (auto& craft : s.craft) craft.start.offset_m.setZero();
      expansion = value;
    } else {
      component_of(s.craft[static_cast<std::size_t>(coordinate.craft)].start, coordinate.kind)(coordinate.component) =
          value;
    }
  }
  for (const auto& craft : s.craft) {
    if (!(craft.start.attitude_error_rad.norm() < 3.0)) {
      throw std::invalid_argument(
          fmt::format("{}'s attitude error would be {:g} rad; a rotation vector must be "
                      "shorter than 3 rad",
                      craft.name, craft.start.attitude_error_rad.norm()));
    }
  }
  return s.initial_deviation(c.formation->chart) + sim::formation_expansion(c.formation->chart, expansion);
}

nlohmann::json record_number(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(); }
nlohmann::json record_text(const std::string& v) { return v.empty() ? nlohmann::json() : nlohmann::json(v); }

}  // namespace

const char* FormationStartCoordinate::unit() const {
  switch (kind) {
    case Kind::kExpansion:
      return "%";
    case Kind::kOffset:
      return "m";
    case Kind::kVelocity:
      return "m/s";
    case Kind::kAttitude:
      return "rad";
    default:
      return "rad/s";
  }
}

std::string formation_start_name_list(const io::FormationScenario& scenario) {
  const std::string& craft = scenario.craft.front().name;
  return fmt::format(
      "{}, or <craft>.offset_{{x,y,z}}_m, .velocity_{{x,y,z}}_m_s, .attitude_{{x,y,z}}_rad or "
      ".rate_{{x,y,z}}_rad_s with <craft> one of the scenario's spacecraft (e.g. {}.offset_x_m)",
      kExpansionName, craft);
}

std::optional<FormationStartCoordinate> formation_start_coordinate(const io::FormationScenario& scenario,
                                                                   const std::string& name) {
  if (name == kExpansionName) return FormationStartCoordinate{};
  const std::size_t dot = name.find('.');
  if (dot == std::string::npos) return std::nullopt;
  const std::string craft = name.substr(0, dot), quantity = name.substr(dot + 1);
  int index = -1;
  for (std::size_t i = 0; i < scenario.craft.size(); ++i) {
    if (scenario.craft[i].name == craft) index = static_cast<int>(i);
  }
  if (index < 0) return std::nullopt;
  for (const QuantityName& q : kQuantities) {
    for (int component = 0; component < 3; ++component) {
      if (quantity == fmt::format("{}_{}{}", q.stem, "xyz"[component], q.unit)) {
        return FormationStartCoordinate{q.kind, index, component};
      }
    }
  }
  return std::nullopt;
}

FormationRoaGrid formation_roa_grid(const FormationCase& c, const std::string& x_spec, const std::string& y_spec) {
  auto axis_of = [&](const std::string& spec, const std::string& option, FormationStartCoordinate& coordinate) {
    GridAxis axis = parse_grid_axis(spec, option);
    const auto parsed = formation_start_coordinate(c.scenario, axis.name);
    if (!parsed) {
      throw std::invalid_argument(fmt::format("{} {}: unknown start coordinate \"{}\"; use {}", option, spec, axis.name,
                                              formation_start_name_list(c.scenario)));
    }
    coordinate = *parsed;
    return axis;
  };
  FormationRoaGrid grid;
  grid.x = axis_of(x_spec, "--x", grid.x_coordinate);
  if (!y_spec.empty()) {
    grid.y = axis_of(y_spec, "--y", grid.y_coordinate);
    if (grid.y->name == grid.x.name) throw std::invalid_argument(fmt::format("--x and --y both map {}", grid.x.name));
    const Kind kx = grid.x_coordinate.kind, ky = grid.y_coordinate.kind;
    if ((kx == Kind::kExpansion && ky == Kind::kOffset) || (kx == Kind::kOffset && ky == Kind::kExpansion)) {
      throw std::invalid_argument(
          fmt::format("--x {} and --y {}: expansion_percent sets every craft's position offset, "
                      "so it cannot be mapped against one of them",
                      grid.x.name, grid.y->name));
    }
  }
  // The corners: every bound is convex in the axes, so inside at the corners is inside everywhere.
  const std::vector<double> ys = grid.y ? std::vector<double>{grid.y->low, grid.y->high} : std::vector<double>{0.0};
  for (const double xv : {grid.x.low, grid.x.high}) {
    for (const double yv : ys) {
      std::vector<std::pair<FormationStartCoordinate, double>> set = {{grid.x_coordinate, xv}};
      if (grid.y) set.emplace_back(grid.y_coordinate, yv);
      Eigen::VectorXd start;
      try {
        start = start_with(c, set);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(fmt::format("the map's corner {} = {:g}{}: {}", grid.x.name, xv,
                                                grid.y ? fmt::format(", {} = {:g}", grid.y->name, yv) : "", e.what()));
      }
      const sim::FormationBoundReach reach = sim::formation_bound_reach(c.formation->loop(), c.options, start);
      // The run adds a perturbation of 1e-6 of each scale: keep the corners a little inside.
      if (!(reach.factor > 1.0 + 1e-3)) {
        throw std::invalid_argument(
            fmt::format("the map's corner {} = {:g}{} starts {} the divergence bound on {}; narrow the range",
                        grid.x.name, xv, grid.y ? fmt::format(", {} = {:g}", grid.y->name, yv) : "",
                        reach.factor <= 1.0 ? "beyond" : "at", io::formation_bound_label(c.scenario, reach.bound)));
      }
    }
  }
  return grid;
}

Eigen::VectorXd formation_roa_start(const FormationCase& c, const FormationRoaGrid& grid, long index) {
  std::vector<std::pair<FormationStartCoordinate, double>> set = {
      {grid.x_coordinate, grid.x.values()[static_cast<std::size_t>(index % grid.x.points)]}};
  if (grid.y) set.emplace_back(grid.y_coordinate, grid.y->values()[static_cast<std::size_t>(index / grid.x.points)]);
  return start_with(c, set);
}

nlohmann::json formation_run_record(const FormationCase& c, const Eigen::VectorXd& start) {
  sim::FormationClosedLoopOptions options = c.options;
  options.initial_deviation = start;
  options.linear = false;
  const sim::FormationClosedLoopResult r = sim::simulate_formation_closed_loop(c.formation->loop(), options);
  const sim::Outcome& o = r.outcome;
  double peak_dipole = 0.0;
  const int craft = c.formation->model.craft_count();
  for (Eigen::Index j = 0; j < r.inputs.cols(); ++j) {
    for (int i = 0; i < craft; ++i) {
      peak_dipole = std::max(
          peak_dipole,
          r.inputs.col(j).segment<3>(model::CraftInputLayout::start(i) + model::CraftInputLayout::kDipole).norm());
    }
  }
  const bool reached_the_end = !o.diverged_at_s && !o.solver_failed();
  return {{"converged", o.converged()},
          {"outcome", sim::to_string(o.verdict)},
          {"class", sim::to_string(sim::classify(o.verdict))},
          {"diverged_at_s", record_number(o.diverged_at_s)},
          {"first_failing_bound", record_text(io::formation_bound_label(c.scenario, o.first_failing_dof))},
          {"initial_scaled_deviation", o.initial_scaled_deviation},
          {"final_scaled_deviation", io::finite_or_null(o.final_scaled_deviation)},
          {"final_spectral_abscissa", reached_the_end ? nlohmann::json(r.final_spectral_abscissa) : nlohmann::json()},
          {"final_time_s", r.final_time_s},
          {"peak_dipole_Am2", peak_dipole},
          {"steps", r.statistics.steps},
          {"solver_message", record_text(o.solver_message)}};
}

nlohmann::json formation_roa_point_record(const FormationCase& c, const FormationRoaGrid& grid, long index) {
  nlohmann::json record = formation_run_record(c, formation_roa_start(c, grid, index));
  record[grid.x.name] = grid.x.values()[static_cast<std::size_t>(index % grid.x.points)];
  if (grid.y) record[grid.y->name] = grid.y->values()[static_cast<std::size_t>(index / grid.x.points)];
  return record;
}

}  // namespace emff::ensemble
