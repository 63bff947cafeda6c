#!/usr/bin/python3
"""Simulate the closed loop from an attitude error and plot it: nonlinear (CVODE) beside linear (matrix exponential).

Usage: 03_attitude_error.py [OUT_DIR]   (writes attitude_error.png there; default the current folder)
"""
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import emff  # noqa: E402

out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")
d = emff.design(emff.paper_scenario(), "reasonable")
# The wheels right the tilt within seconds (RW-1/2 torque is cheap, Table 4); the array settles over minutes. Output
# times: every 10 ms for 5 s, then every 5 s.
t_eval = np.concatenate([np.linspace(0.0, 5.0, 501), np.arange(10.0, 1200.0 + 1.0, 5.0)])
run = emff.simulate(d, initial={"alpha1": 0.05, "beta2": -0.02}, t_eval=t_eval)
print(run, f"settling time {run.settling_time_s:.1f} s, peak RW-1 torque {run.peaks['input']['T_Am1'][0]:.3g} N·m")

t = np.asarray(run.t)
fig, axes = plt.subplots(3, 1, figsize=(7, 8))
for name in ("alpha1", "beta2", "alpha3"):
    i = emff.STATE_NAMES.index(name)
    line, = axes[0].plot(t, np.degrees(run.x[i]), label=f"Δ{name}")
    axes[0].plot(t, np.degrees(run.x_linear[i]), "--", color=line.get_color())
axes[0].set(xlim=(0, 5), xlabel="time (s)", ylabel="angle (deg)")
axes[0].legend(title="solid nonlinear, dashed linear")
for name in ("T_Am1", "T_Am2", "T_Bm1", "T_Bm2"):
    axes[1].plot(t, run.u[emff.INPUT_NAMES.index(name)], label=name)
axes[1].set(xlim=(0, 5), xlabel="time (s)", ylabel="wheel motor torque (N·m)")
axes[1].legend()
scale = d.linearization.state_scale[:, None]  # r0, 1 rad, r0 φ̇0, φ̇0: the states' natural sizes
axes[2].semilogy(t, np.abs(run.x / scale).max(axis=0), label="nonlinear")
axes[2].semilogy(t, np.abs(run.x_linear / scale).max(axis=0), "--", label="linear")
axes[2].set(xlabel="time (s)", ylabel="largest scaled |Δx|")
axes[2].legend()
fig.tight_layout()
fig.savefig(out / "attitude_error.png", dpi=100)
print(f"wrote {out / 'attitude_error.png'}")
