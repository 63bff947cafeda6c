#!/usr/bin/python3
"""Where does the loop hold? A region-of-attraction map over the radial offset and a tilt, the stability boundary in
the radial offset, and a small Monte Carlo over the scenario's dispersions, all on every core."""
import emff

s = emff.paper_scenario()
d = emff.design(s, "reasonable")
r0 = s.radius_m
roa = emff.roa(d, ("r", -0.4 * r0, 0.4 * r0, 9), ("alpha1", -0.2, 0.2, 3))
print(f"region of attraction ({roa.x_name} across, {roa.y_name} up): {roa.converged_fraction:.0%} converge")
for j in reversed(range(len(roa.y_values))):
    print(f"  {roa.y_values[j]:+.2f} rad |" + "".join("#" if c else "." for c in roa.converged[j]) + "|")

b = emff.boundary(d, low_percent=0, high_percent=50, step_percent=5, precision_percent=1)
print(f"boundary: the loop fails outward from {b['critical_offset_percent']:.2f} % of r0")

mc = emff.montecarlo(s, "reasonable", samples=16, seed=7)
print(f"Monte Carlo: {mc.converged_fraction:.0%} converge, 95 % interval [{mc.interval[0]:.2f}, {mc.interval[1]:.2f}]")
