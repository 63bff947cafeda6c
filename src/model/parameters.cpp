#include "emff/model/parameters.hpp"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

namespace emff::model {
namespace {

void check_positive(std::vector<ParameterViolation>& out, const std::string& key, double value) {
  if (!std::isfinite(value) || value <= 0.0) {
    out.push_back({key, "finite and > 0", fmt::format("{} = {} must be finite and > 0", key, value)});
  }
}

void check_inertia(std::vector<ParameterViolation>& out, const std::string& key, const std::array<double, 3>& I) {
  bool all_positive = true;
  for (int i = 0; i < 3; ++i) {
    const std::string element = fmt::format("{}[{}]", key, i);
    if (!std::isfinite(I[i]) || I[i] <= 0.0) {
      out.push_back({element, "finite and > 0", fmt::format("{} = {} must be finite and > 0", element, I[i])});
      all_positive = false;
    }
  }
  if (!all_positive) return;
  for (int i = 0; i < 3; ++i) {
    const double others = I[(i + 1) % 3] + I[(i + 2) % 3];
    // A relative slack of 1e-12 admits the flat-plate limit I3 = I1 + I2 computed in floating point.
    if (I[i] > others * (1.0 + 1e-12)) {
      out.push_back({fmt::format("{}[{}]", key, i), fmt::format("<= {} (sum of the other two)", others),
                     fmt::format("{} = [{}, {}, {}] violates the triangle inequality: I{} = {} exceeds the sum "
                                 "of the other two principal inertias, {}; no rigid body has these inertias",
                                 key, I[0], I[1], I[2], i + 1, I[i], others)});
    }
  }
}

void check_craft(std::vector<ParameterViolation>& out, const std::string& prefix, const CraftParameters& c) {
  check_positive(out, prefix + ".body_mass_kg", c.body_mass_kg);
  check_positive(out, prefix + ".wheel_mass_kg", c.wheel_mass_kg);
  check_inertia(out, prefix + ".body_inertia_kg_m2", c.body_inertia_kg_m2);
  check_inertia(out, prefix + ".wheel_inertia_kg_m2", c.wheel_inertia_kg_m2);
  const auto& w = c.wheel_inertia_kg_m2;
  if (std::isfinite(w[0]) && std::isfinite(w[1]) && std::abs(w[0] - w[1]) > 1e-12 * std::abs(w[0] + w[1])) {
    out.push_back({prefix + ".wheel_inertia_kg_m2[1]", fmt::format("= I1D = {}", w[0]),
                   fmt::format("{}.wheel_inertia_kg_m2: the model needs an axisymmetric wheel (I1D = I2D); got "
                               "I1D = {}, I2D = {}",
                               prefix, w[0], w[1])});
  }
}

}  // namespace

std::vector<ParameterViolation> find_violations(const TwoCraftParameters& p) {
  std::vector<ParameterViolation> out;
  check_positive(out, "radius_m", p.radius_m);
  if (!std::isfinite(p.spin_rate_rad_s) || p.spin_rate_rad_s == 0.0) {
    out.push_back({"spin_rate_rad_s", "finite and != 0",
                   fmt::format("spin_rate_rad_s = {} must be finite and nonzero (a steady spin needs a rate)",
                               p.spin_rate_rad_s)});
  }
  check_craft(out, "craft_a", p.craft_a);
  check_craft(out, "craft_b", p.craft_b);
  if (!(p.craft_a == p.craft_b)) {
    out.push_back({"craft_b", "identical to craft_a",
                   "craft_b differs from craft_a: the paper's model (spacecraft B at (r, phi+pi, -psi), centre of "
                   "mass fixed at the origin) holds only for identical spacecraft; use the N-spacecraft model for "
                   "non-identical craft"});
  }
  return out;
}

const TwoCraftParameters& validated(const TwoCraftParameters& parameters) {
  const auto violations = find_violations(parameters);
  if (violations.empty()) return parameters;
  std::string message = "invalid two-craft parameters:";
  for (const auto& v : violations) message += "\n  " + v.message;
  throw std::invalid_argument(message);
}

}  // namespace emff::model
