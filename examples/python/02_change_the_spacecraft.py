#!/usr/bin/python3
"""Change the spacecraft and the spin, and see what the trim and the design do.

Overrides are the scenario's own dotted keys (docs/scenarios.md), checked exactly as a file is: a value outside its
documented range raises emff.ScenarioError naming the key and the range.
"""
import numpy as np

import emff

paper = emff.paper_scenario()
variants = {
    "paper (Table 2)": paper,
    "twice the mass": paper.with_overrides({"spacecraft.body_mass_kg": 1200.0,
                                            "spacecraft.body_inertia_kg_m2": [14.0, 14.0, 20.0]}),
    "twice as far apart": paper.with_overrides({"array.radius_m": 15.0}),
    "spin period 1 h": paper.with_overrides({"array.spin_period_s": 3600.0}),
    "no stored momentum": paper.with_overrides({"model.wheel_stores_momentum": False}),
}
print(f"{'':>20} {'dipole (A·m²)':>14} {'RW-3 (rpm)':>11} {'open-loop max Re λ':>19} {'closed-loop slowest':>20}")
for name, s in variants.items():
    t = emff.trim(s)
    lin = emff.linearize(s)
    d = emff.design(s, "reasonable")
    print(f"{name:>20} {t.dipole_Am2:14.1f} {t.wheel_rate_rpm:11.0f} {np.linalg.eigvals(lin.A).real.max():19.3e}"
          f" {d.E.real.max():20.3e}")

# Without stored momentum the 18-state linearization is the same (the wheels do not enter it, Eq. 70): the stored
# momentum's gyroscopic stiffening acts on tilts at second order (docs/gyroscopic-stiffening.md).
try:
    paper.with_overrides({"array.radius_m": -2.0})
except emff.ScenarioError as e:
    print(f"refused, as it should be: key {e.key}, allowed {e.allowed}")
