#!/usr/bin/python3
"""What users wait for, whole process, measured side by side: start-up, one run, SciPy's BDF on the same run, the
design, and the paper's reproduction.

Every row runs the built CLI as a user would (a new process, its real outputs in a temporary folder). With
--baseline, a second build (another commit's build folder or install prefix, with bin/emff and share/emff/python)
is measured in the same run, the two interleaved trial by trial, so that the ratio is not a difference between two
sessions of the machine.

Usage: /usr/bin/python3 bench/whole_process.py [--build build/release] [--baseline DIR] [--repeats N]
                                              [--rows version,simulate,design,scipy,reproduce] [--json FILE]
"""
import argparse
import json
import os
import pathlib
import platform
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]


def wall(argv, env=None):
    """The wall time of one process, started from an argv array, its output discarded; a failure is fatal."""
    start = time.perf_counter()
    done = subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)
    elapsed = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f"whole_process: {' '.join(map(str, argv))} exited {done.returncode}: {done.stderr.decode()[-2000:]}")
    return elapsed


def interleaved(builds, argv_of, repeats):
    """Median and minimum wall time of each build's command, the builds taking turns within every repeat."""
    times = {name: [] for name in builds}
    for _ in range(repeats):
        for name, exe in builds.items():
            times[name].append(wall(argv_of(exe)))
    return {name: {"median_s": statistics.median(t), "min_s": min(t), "repeats": len(t)} for name, t in times.items()}


def scipy_reference_run(build):
    """SciPy's solve_ivp BDF on the same closed loop in plain NumPy (python/emff_reference), in-process wall time:
    the 10 % radial start, reasonable cost, 10 h, rtol 1e-10, emff's per-state absolute tolerances, outputs every
    20 s, SciPy's own finite-difference Jacobian."""
    import numpy as np
    from scipy.integrate import solve_ivp

    sys.path.insert(0, str(ROOT / "python"))
    from emff_reference import TwoCraft

    design = json.loads(subprocess.run([str(build / "bin" / "emff"), "design", "--json"], capture_output=True,
                                       text=True, check=True).stdout)
    K = np.array(design["K"])
    reference = TwoCraft()
    x0 = reference.nominal(0.0)
    x0[0] *= 1.10  # the 10 % radial start
    sys.path.insert(0, str(ROOT / "bench"))
    from paper_run import state_scales

    scale = state_scales(x0)
    t_eval = np.arange(0.0, 36000.0 + 10.0, 20.0)
    times = []
    for _ in range(3):
        start = time.perf_counter()
        run = solve_ivp(lambda t, x: reference.closed_loop_rhs(t, x, K), (0.0, 36000.0), x0, method="BDF",
                        rtol=1e-10, atol=1e-10 * scale, t_eval=t_eval)
        times.append(time.perf_counter() - start)
        if run.status != 0:
            sys.exit(f"whole_process: SciPy's run failed: {run.message}")
    return {"median_s": statistics.median(times), "min_s": min(times), "repeats": len(times),
            "rhs_evaluations": int(run.nfev), "jacobian_evaluations": int(run.njev)}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build", default="build/release", help="the build measured (default build/release)")
    parser.add_argument("--baseline", help="a second build measured beside it, e.g. an earlier commit's")
    parser.add_argument("--repeats", type=int, default=15, help="trials of each quick row (default 15)")
    parser.add_argument("--rows", default="version,simulate,design,scipy,reproduce")
    parser.add_argument("--json", help="also write the results to this file")
    args = parser.parse_args()
    builds = {"build": pathlib.Path(args.build).resolve()}
    if args.baseline:
        builds["baseline"] = pathlib.Path(args.baseline).resolve()
    exes = {name: path / "bin" / "emff" for name, path in builds.items()}
    for name, exe in exes.items():
        if not exe.is_file():
            sys.exit(f"whole_process: {exe} does not exist (build it first: cmake --build --preset release)")
    rows = args.rows.split(",")
    results = {"machine": {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                           "kernel": platform.release()},
               "builds": {name: str(path) for name, path in builds.items()}}
    with tempfile.TemporaryDirectory(prefix="emff_whole_process_") as scratch:
        out = pathlib.Path(scratch)
        if "version" in rows:
            results["floor_bin_true"] = interleaved({"true": "/bin/true"}, lambda exe: [exe], args.repeats)["true"]
            results["version"] = interleaved(exes, lambda exe: [exe, "--version"], args.repeats)
        if "simulate" in rows:
            results["simulate"] = interleaved(
                exes, lambda exe: [exe, "simulate", "--offset", "10", "--out", out / "simulate"], args.repeats)
        if "design" in rows:
            results["design"] = interleaved(exes, lambda exe: [exe, "design", "--json"], args.repeats)
        if "scipy" in rows:
            results["scipy_bdf_numpy_model"] = scipy_reference_run(builds["build"])
            if "simulate" in results:
                results["scipy_over_simulate"] = {
                    name: results["scipy_bdf_numpy_model"]["median_s"] / r["median_s"]
                    for name, r in results["simulate"].items()}
        if "reproduce" in rows:
            results["reproduce"] = interleaved(
                exes, lambda exe: [exe, "reproduce", "--quiet", "--out", out / "reproduce"], max(1, args.repeats // 5))
    if "baseline" in builds:
        results["baseline_over_build"] = {
            row: results[row]["baseline"]["median_s"] / results[row]["build"]["median_s"]
            for row in ("version", "simulate", "design", "reproduce") if row in results}
    text = json.dumps(results, indent=2)
    if args.json:
        pathlib.Path(args.json).write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
