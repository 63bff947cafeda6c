#pragma once
// A trimmed, linearized and designed formation for tests: craft like the paper's (RW-1/2 torque sources, RW-3
// storing momentum), on a line or anywhere, with the paper's weights written per craft.
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

#include "emff/control/formation_lqr.hpp"
#include "emff/linear/formation_linearization.hpp"
#include "emff/model/formation_trim.hpp"
#include "emff/model/two_craft_mapping.hpp"
#include "emff/sim/designed_formation.hpp"
#include "emff/sim/formation_plant.hpp"
#include "support/parameter_sets.hpp"

namespace emff::test_support {

/// Table 3 and 4 written per craft for an array whose craft sit about r0 from the centre (the pair's mapping,
/// docs/n-craft-control.md §3: w = q/2 on δρ_x, q/(2 r0²) on δρ_y and δρ_z, Δα's weights on θ).
inline control::CraftLqrWeights paper_weights_for_one_craft(double r0) {
  control::CraftLqrWeights w;
  w.position_per_m2 = Eigen::Vector3d(5.0 / 2, 45.0 / (2 * r0 * r0), 45.0 / (2 * r0 * r0));
  w.velocity_s2_per_m2 = Eigen::Vector3d(1e-2 / 2, 5.0 / (2 * r0 * r0), 1e-2 / (2 * r0 * r0));
  w.attitude_per_rad2 = Eigen::Vector3d(5, 25, 8);
  w.attitude_rate_s2_per_rad2 = Eigen::Vector3d::Constant(1e-2);
  w.dipole_per_A2m4 = Eigen::Vector3d(1e-10, 1e-12, 1e-12);
  w.motor_torque_per_N2m2 = Eigen::Vector3d(1e-4, 1e-4, 3);
  return w;
}

inline control::FormationLqrWeights paper_weights_per_craft(int craft, double r0) {
  control::FormationLqrWeights w;
  w.craft.assign(static_cast<std::size_t>(craft), paper_weights_for_one_craft(r0));
  w.cost_levels = {{"cheap", 1e-2}, {"reasonable", 1.0}, {"expensive", 1e2}};
  return w;
}

inline std::unique_ptr<sim::DesignedFormation> designed_formation(const model::FormationTrimRequest& request,
                                                                  const control::FormationLqrWeights& weights,
                                                                  const std::string& level) {
  return sim::design_formation(request, weights, level);
}

/// Craft names "sc1", "sc2", ... for `count` craft.
inline std::vector<std::string> numbered_craft(int count) {
  std::vector<std::string> names;
  for (int i = 0; i < count; ++i) names.push_back("sc" + std::to_string(i + 1));
  return names;
}

/// The designed formation behind the closed-loop engine, its craft named sc1, sc2, ...
inline sim::FormationPlant formation_plant(const model::FormationTrimRequest& request,
                                           const control::FormationLqrWeights& weights, const std::string& level,
                                           const sim::ActuatorLimits& limits = {},
                                           const std::optional<model::CoilGeometry>& near_field_coils = {}) {
  std::shared_ptr<const sim::DesignedFormation> design = sim::design_formation(request, weights, level);
  return {design, numbered_craft(static_cast<int>(request.craft.size())), limits, near_field_coils};
}

/// `count` paper craft on the x axis, `spacing_m` apart, centred, spinning once in 2 h (Table 2).
inline model::FormationTrimRequest paper_craft_on_a_line(int count, double spacing_m) {
  model::FormationTrimRequest r;
  for (int i = 0; i < count; ++i) {
    r.craft.push_back(model::n_craft_parameters(paper_table2()).front());
    r.positions_m.emplace_back((i - 0.5 * (count - 1)) * spacing_m, 0.0, 0.0);
  }
  r.spin_rate_rad_s = paper_table2().spin_rate_rad_s;
  return r;
}

/// `count` of the paper's craft on a regular polygon of `side_m` sides about the origin (the first on the x axis),
/// spinning as the paper's pair; each coordinate rounded to `decimals` when given (as a user types them).
inline model::FormationTrimRequest paper_craft_on_a_polygon(int count, double side_m, int decimals = -1) {
  model::FormationTrimRequest r = paper_craft_on_a_line(count, side_m);
  const double circumradius = side_m / (2 * std::sin(std::numbers::pi / count));
  for (int k = 0; k < count; ++k) {
    const double angle = 2 * std::numbers::pi * k / count;
    Eigen::Vector3d p(circumradius * std::cos(angle), circumradius * std::sin(angle), 0.0);
    if (decimals >= 0) {
      const double unit = std::pow(10.0, decimals);
      for (int a = 0; a < 3; ++a) p(a) = std::round(p(a) * unit) / unit;
    }
    r.positions_m[static_cast<std::size_t>(k)] = p;
  }
  return r;
}

}  // namespace emff::test_support
