#!/usr/bin/python3
"""The paper's analysis in ten lines: trim, open loop, the three LQR designs, and the runs of Sec. V."""
import numpy as np

import emff

s = emff.paper_scenario()                                                   # Table 2, Tables 3-4
print(emff.trim(s))                                                         # Eqs. 49, 56-57: μ0 and the RW-3 rate
lin = emff.linearize(s)                                                     # Eqs. 67-68, exact (AutoDiff)
print(f"open loop: max Re λ = {np.linalg.eigvals(lin.A).real.max():.3e} 1/s (unstable, Sec. IV.A)")
for cost in ("cheap", "reasonable", "expensive"):                           # Sec. IV.D
    d = emff.design(s, cost)                                                # Eq. 79-81 (SLICOT SB02OD)
    runs = {p: emff.simulate(d, offset_percent=p, linear=False) for p in (10, 35, 40)}  # Figs. 6-11
    print(f"{cost:>10}: slowest Re λ {d.E.real.max():.2e} 1/s;",
          ", ".join(f"{p} % {r.outcome}" for p, r in runs.items()))
