#!/usr/bin/python3
"""Speed of emff's closed-loop run against SciPy's solve_ivp on the same model, measured side by side.

Both integrate the paper's nonlinear closed loop (reasonable cost, 10 % radial offset, 10 h, BDF, rtol 1e-10,
the same per-component absolute tolerances) with the *same* C++ right-hand side and exact Jacobian (through the
pybind11 module), so the ratio measures the integrators and their call overhead, not two different models.
Usage: /usr/bin/python3 bench/scipy_baseline.py [BUILD_DIR]   (default build/release)
"""
import json
import pathlib
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

build = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else "build/release")
sys.path.insert(0, str(build / "python"))
import emff  # noqa: E402

RTOL, HORIZON, OFFSET, INTERVAL = 1e-10, 36000.0, 0.10, 20.0
design = emff.design(emff.paper_scenario(), "reasonable")
loop = design.closed_loop
x0 = loop.initial_state(offset_percent=100 * OFFSET)

# The absolute tolerances emff uses (sim::simulate_closed_loop): rtol × each state's physical scale.
from paper_run import R0_M as r0, SPIN_RAD_S as spin, state_scales  # noqa: E402

atol = RTOL * state_scales(x0)

t_eval = np.arange(0.0, HORIZON + INTERVAL / 2, INTERVAL)
calls = {"rhs": 0, "jac": 0}


def rhs(t, x):
    calls["rhs"] += 1
    return loop.rhs(t, x)


def jac(t, x):
    calls["jac"] += 1
    return loop.jacobian(t, x)


start = time.perf_counter()
scipy_run = solve_ivp(rhs, (0.0, HORIZON), x0, method="BDF", rtol=RTOL, atol=atol, jac=jac, t_eval=t_eval)
scipy_wall = time.perf_counter() - start

# The same equations in plain NumPy (python/emff_reference, checked against the C++ model by
# python/tests/test_reference_model.py), with SciPy's own finite-difference Jacobian: what a SciPy user would run.
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "python"))
from emff_reference import TwoCraft  # noqa: E402
import subprocess  # noqa: E402

K = np.array(json.loads(subprocess.run([str(build / "bin" / "emff"), "design", "--json"], capture_output=True,
                                       text=True, check=True).stdout)["K"])
reference = TwoCraft()
start = time.perf_counter()
numpy_run = solve_ivp(lambda t, x: reference.closed_loop_rhs(t, x, K), (0.0, HORIZON), x0, method="BDF", rtol=RTOL,
                      atol=atol, t_eval=t_eval)
numpy_wall = time.perf_counter() - start

# emff's own run from the same start on the same output times (no perturbation, no linear response).
emff_runs = [emff.simulate(design, offset_percent=100 * OFFSET, t_eval=t_eval, rtol=RTOL, perturbation=0.0,
                           linear=False) for _ in range(5)]
emff_wall = min(r.wall_time_s for r in emff_runs)
emff_statistics = emff_runs[0].summary["statistics"]
emff_final = emff_runs[0].state[:, -1]

final_difference = np.max(np.abs(loop.deviation(HORIZON, scipy_run.y[:, -1]) - loop.deviation(HORIZON, emff_final)) / np.r_[r0, np.ones(8), r0 * spin, np.full(8, spin)])
report = {
    "problem": "paper closed loop, reasonable cost, 10 % radial offset, 10 h, BDF, rtol 1e-10",
    "scipy_solve_ivp_bdf": {"wall_time_s": scipy_wall, "rhs_evaluations": calls["rhs"], "jacobian_evaluations": calls["jac"],
                            "steps": int(scipy_run.t.size), "status": scipy_run.status},
    "scipy_solve_ivp_bdf_numpy_model": {"wall_time_s": numpy_wall, "rhs_evaluations": int(numpy_run.nfev),
                                        "jacobian_evaluations": int(numpy_run.njev), 
                                        "status": numpy_run.status},
    "emff_cvode_bdf": {"wall_time_s": emff_wall, "rhs_evaluations": emff_statistics["rhs_evaluations"],
                       "jacobian_evaluations": emff_statistics["jacobian_evaluations"],
                       "steps": emff_statistics["steps"]},
    "speedup_vs_scipy_with_cpp_model": scipy_wall / emff_wall,
    "speedup_vs_scipy_with_numpy_model": numpy_wall / emff_wall,
    "final_scaled_difference": float(final_difference),
}
# Ensembles, whole process: 16 ROA points of the same 10 h run (Δr from 5 % to 15 % of r0, all converging), on one
# thread, against the SciPy run above as the cost of one point; and a Monte Carlo batch on 1 and on 2 threads.
def timed(*args):
    start = time.perf_counter()
    subprocess.run([str(build / "bin" / "emff"), *map(str, args), "--no-figures", "--quiet", "--fresh"], check=True,
                   capture_output=True)
    return time.perf_counter() - start


import tempfile  # noqa: E402

with tempfile.TemporaryDirectory() as out:
    roa_wall = min(timed("roa", "--x", f"r:{0.05 * r0}:{0.15 * r0}:16", "--threads", 1, "--out", out) for _ in range(3))
    mc1 = min(timed("montecarlo", "--samples", 32, "--threads", 1, "--out", out) for _ in range(3))
    mc2 = min(timed("montecarlo", "--samples", 32, "--threads", 2, "--out", out) for _ in range(3))
report["ensembles"] = {
    "roa_16_points_one_thread_wall_s": roa_wall,
    "roa_per_point_s": roa_wall / 16,
    "speedup_per_point_vs_scipy_with_numpy_model": numpy_wall / (roa_wall / 16),
    "montecarlo_32_samples_wall_s": {"threads_1": mc1, "threads_2": mc2},
    "throughput_2_threads_over_1": mc1 / mc2,
}
print(json.dumps(report, indent=2))
