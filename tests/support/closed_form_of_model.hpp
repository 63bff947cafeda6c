#pragma once
// The hand derivation's parameters (closed_form_linearization.hpp) for a model's parameter set.
#include "emff/model/parameters.hpp"
#include "support/closed_form_linearization.hpp"

namespace emff::test_support {

inline ClosedFormParameters closed_form_parameters(const model::TwoCraftParameters& p) {
  ClosedFormParameters c;
  c.mass_kg = p.craft_a.total_mass_kg();
  c.radius_m = p.radius_m;
  c.spin_rate_rad_s = p.spin_rate_rad_s;
  c.I1A = p.craft_a.body_inertia_kg_m2[0];
  c.I2A = p.craft_a.body_inertia_kg_m2[1];
  c.I3A = p.craft_a.body_inertia_kg_m2[2];
  c.I1D = p.craft_a.wheel_inertia_kg_m2[0];
  c.I3D = p.craft_a.wheel_inertia_kg_m2[2];
  c.wheel_stores_momentum = p.wheel_stores_momentum;
  return c;
}

}  // namespace emff::test_support
