"""Closed-loop formations through the Python module against independent routes: SciPy's Riccati solver and matrix
exponential on the module's own A, B, Q and R; the CLI's JSON and CSV for the same design, run, boundary and map.
No expected number is pasted from the module's output.
"""
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest
from scipy.linalg import expm, solve_continuous_are

import emff

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXE = os.environ.get("EMFF_EXE", str(ROOT / "build" / "release" / "bin" / "emff"))
PAIR = ROOT / "scenarios" / "pair_closed_loop.toml"
THREE = ROOT / "scenarios" / "collinear_three.toml"


def cli(*args):
    result = subprocess.run([EXE, *map(str, args)], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
    return result.stdout


def without(value, keys=("wall_time_s", "files", "manifest")):
    if isinstance(value, dict):
        return {k: without(v, keys) for k, v in value.items() if k not in keys}
    if isinstance(value, list):
        return [without(v, keys) for v in value]
    return value


@pytest.fixture(scope="module")
def three():
    return emff.design_formation(emff.load_scenario(THREE), "reasonable")


def test_the_gain_is_scipys_riccati_solution_in_scaled_units(three):
    d = three
    sx, su = np.asarray(d.state_scale), np.asarray(d.input_scale)
    A = d.A * sx[None, :] / sx[:, None]
    B = d.B * su[None, :] / sx[:, None]
    Q = d.Q * np.outer(sx, sx)
    R = d.R * np.outer(su, su)
    # SciPy's own balancing fails here (its QZ reordering reports the pencil ill-conditioned): the test's scaling
    # is the balancing.
    S = solve_continuous_are(A, B, Q, R, balanced=False)
    K = np.linalg.solve(R, B.T @ S) * su[:, None] / sx[None, :]  # back to SI: u = S_u K̂ S_x⁻¹ y
    assert np.max(np.abs(K - d.K)) <= 1e-7 * np.max(np.abs(d.K))
    assert np.max(np.linalg.eigvals(d.A - d.B @ d.K).real) < 0
    assert len(d.state_names) == d.A.shape[0] == 30 and d.chart_names[0] == "west.drho_x"


def test_the_design_is_the_clis(three):
    direct = json.loads(cli("design", "--scenario", THREE, "--cost", "reasonable", "--json"))
    assert without(three.summary) == without(direct)
    assert three.trim == direct["trim"]


def test_the_linear_loop_is_scipys_matrix_exponential():
    d = emff.design_formation(emff.load_scenario(PAIR), "reasonable")
    run = emff.simulate(d, horizon_s=1200)  # a FormationDesign runs closed loop
    assert isinstance(run, emff.FormationClosedLoopRun) and run.converged is not None
    closed = d.A_chart - d.B_chart @ d.chart_gain
    z0 = np.asarray(run.initial_deviation)
    W, scale = np.asarray(d.readout), np.asarray(d.state_scale)
    worst = 0.0
    for j, t in enumerate(run.t):
        expected = W @ (expm(closed * t) @ z0)
        worst = max(worst, np.max(np.abs(W @ run.z_linear[:, j] - expected) / scale))
    assert worst < 1e-9, worst


def test_a_run_is_the_clis_run(tmp_path):
    s = emff.load_scenario(PAIR)
    assert s.closed_loop
    run = emff.simulate(s, "expensive", horizon_s=1800, seed=3)
    cli("simulate", "--scenario", PAIR, "--cost", "expensive", "--horizon", 1800, "--seed", 3, "--out", tmp_path)
    stem = tmp_path / "pair_closed_loop_expensive_closed_loop"
    direct = json.loads((stem.parent / (stem.name + "_summary.json")).read_text())
    assert without(run.summary) == without(direct)
    assert run.csv() == (stem.parent / (stem.name + ".csv")).read_text()


def test_the_boundary_and_the_map_are_the_clis(tmp_path):
    s = emff.load_scenario(PAIR)
    scan = dict(low_percent=20, high_percent=40, step_percent=20, precision_percent=20, horizon_s=1800)
    b = emff.boundary(s, "reasonable", **scan)
    assert emff.formation_boundary(s, "reasonable", **scan) == b  # the name of the release before
    direct = json.loads(cli("boundary", "--scenario", PAIR, "--cost", "reasonable", "--low", 20, "--high", 40,
                            "--step", 20, "--precision", 20, "--horizon", 1800, "--json"))
    assert b == without(direct)
    assert [t["verdict_class"] for t in b["trials"]] == ["pass", "fail"]
    m = emff.roa(s, ("expansion_percent", 20, 40, 2), cost="reasonable", threads=2, horizon_s=1800)
    direct = json.loads(cli("roa", "--scenario", PAIR, "--cost", "reasonable", "--x", "expansion_percent:20:40:2",
                            "--horizon", 1800, "--no-figures", "--quiet", "--out", tmp_path, "--json"))
    assert m.points == direct["points"]
    assert list(m.converged[0]) == [True, False]


def test_what_a_formation_cannot_do_is_refused():
    open_loop = emff.load_scenario(ROOT / "scenarios" / "formation_three.toml")
    assert not open_loop.closed_loop
    with pytest.raises(ValueError, match="nothing to design"):
        emff.design_formation(open_loop)
    with pytest.raises(ValueError, match='unknown name "alpha1".*e.g. A.offset_x_m'):
        emff.simulate(emff.load_scenario(PAIR), initial={"alpha1": 0.1})
    with pytest.raises(ValueError, match="along"):
        emff.boundary(emff.load_scenario(PAIR), along="sideways")
    with pytest.raises(ValueError, match="unknown start coordinate"):
        emff.roa(emff.load_scenario(PAIR), "A.spin_rad:0:1:2")


def test_sweep_and_montecarlo_of_a_formation_are_the_clis(tmp_path):
    """emff.sweep and emff.montecarlo take a formation as they take the pair, and give the CLI's records."""
    s = emff.load_scenario(THREE)
    sweep = emff.sweep(s, "spacecraft.west.mass_kg:600:620:2", "reasonable", low_percent=10, high_percent=30,
                       step_percent=20, precision_percent=20, horizon_s=1800, threads=2)
    direct = json.loads(cli("sweep", "--scenario", THREE, "--param", "spacecraft.west.mass_kg:600:620:2", "--low", 10,
                            "--high", 30, "--step", 20, "--precision", 20, "--horizon", 1800, "--threads", 2,
                            "--no-figures", "--quiet", "--out", tmp_path, "--json"))
    assert without(sweep.records) == without(direct["values"]) and list(sweep.values) == [600.0, 620.0]
    assert sweep.designed.all() and direct["scenario_kind"] == "formation"
    mc = emff.montecarlo(s, samples=4, horizon_s=1800, threads=2)
    direct = json.loads(cli("montecarlo", "--scenario", THREE, "--samples", 4, "--horizon", 1800, "--threads", 1,
                            "--no-figures", "--quiet", "--out", tmp_path, "--json"))
    assert without(mc.samples) == without(direct["samples"]) and mc.outcome_counts == direct["outcome_counts"]
    # Each sample's draws are the scenario's dispersions, by name: one craft's start axis and another's mass.
    assert set(mc.values) == {"simulation.initial.east.offset_x_m", "simulation.initial.centre.attitude_z_rad",
                              "spacecraft.west.mass_kg"}
    assert all(-1.0 <= v <= 1.0 for v in mc.values["simulation.initial.east.offset_x_m"])
