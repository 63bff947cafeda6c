"""The Python module `emff` against independent routes: SciPy's Riccati solver, matrix exponential and ODE solver on
the module's own A, B and right-hand side; the CLI's JSON and CSV for the same runs; the paper's closed forms.

Every expected number here comes from SciPy, from the CLI (a second front end over the library, compared key by key),
or from the paper (Eq. 82, Table 2): none is pasted from the module's output.
"""
import ast
import json
import os
import pathlib
import re
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm, solve_continuous_are

import emff

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXE = os.environ.get("EMFF_EXE", str(ROOT / "build" / "release" / "bin" / "emff"))
PAPER = emff.paper_scenario()


@pytest.fixture(scope="module")
def reasonable():
    return emff.design(PAPER, "reasonable")


def cli(*args, cwd=None):
    result = subprocess.run([EXE, *map(str, args)], capture_output=True, text=True, timeout=300, cwd=cwd)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def without(value, keys=("wall_time_s", "files", "manifest")):
    """The JSON without what depends on the machine or on where the CLI wrote its files."""
    if isinstance(value, dict):
        return {k: without(v, keys) for k, v in value.items() if k not in keys}
    if isinstance(value, list):
        return [without(v, keys) for v in value]
    return value


# --- scenarios --------------------------------------------------------------------------------------------------

def test_paper_scenario_is_table_2():
    assert PAPER.kind == "paper" and PAPER.radius_m == 7.5
    assert PAPER.spin_rate_rad_s == pytest.approx(2 * np.pi / 7200, rel=1e-15)
    craft = PAPER.spacecraft
    assert craft["body_mass_kg"] == 600 and craft["wheel_mass_kg"] == 8.9
    assert list(craft["body_inertia_kg_m2"]) == [7, 7, 10]
    assert PAPER.cost_levels == {"cheap": 0.01, "reasonable": 1.0, "expensive": 100.0}
    assert emff.STATE_NAMES[:3] == ("r", "phi", "psi") and len(emff.STATE_NAMES) == 18
    assert len(emff.INPUT_NAMES) == 12 and len(emff.INITIAL_NAMES) == 20


def test_scenario_errors_carry_file_line_key_and_range(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[array]\nradius_m = -3.0\n")
    with pytest.raises(emff.ScenarioError) as caught:
        emff.load_scenario(bad)
    e = caught.value
    assert isinstance(e, ValueError)
    assert e.file == str(bad) and e.line == 2 and e.key == "array.radius_m" and "[0.1, 10000]" in e.allowed
    assert str(bad) in str(e)
    with pytest.raises(emff.ScenarioError) as caught:
        emff.load_scenario("[array]\nradius_m = 7.5\nspin_period_s = 7200\nradius_mm = 3.0\n")  # TOML text: an unknown key
    assert caught.value.key == "array.radius_mm" and caught.value.source == "<string>" and caught.value.line == 4
    with pytest.raises(emff.ScenarioError) as caught:
        emff.paper_scenario(set={"spacecraft.body_mass_kg": float("1e30")})
    assert caught.value.key == "spacecraft.body_mass_kg" and "set spacecraft.body_mass_kg" in str(caught.value)
    with pytest.raises(emff.ScenarioError):
        emff.load_scenario(tmp_path / "missing.toml")


def test_overrides_are_checked_like_the_file_and_change_the_physics():
    heavy = PAPER.with_overrides({"spacecraft.body_mass_kg": 1200.0, "spacecraft.body_inertia_kg_m2": [14, 14, 20]})
    assert heavy.spacecraft["body_mass_kg"] == 1200 and list(heavy.spacecraft["body_inertia_kg_m2"]) == [14, 14, 20]
    # Eq. 48-49: the attraction m r0 φ̇0² grows with the mass, and μ0 with its square root.
    m0, m1 = PAPER.spacecraft["total_mass_kg"], heavy.spacecraft["total_mass_kg"]
    assert emff.trim(heavy).dipole_Am2 / emff.trim(PAPER).dipole_Am2 == pytest.approx(np.sqrt(m1 / m0), rel=1e-12)
    assert len(heavy.overrides) == 2


def test_load_scenario_reads_both_kinds():
    assert emff.load_scenario(ROOT / "scenarios" / "paper.toml").kind == "paper"
    formation = emff.load_scenario(str(ROOT / "scenarios" / "formation_three.toml"))
    assert formation.kind == "formation" and len(formation.craft) == 3
    assert formation.initial_state.shape == (48,) and formation.inputs.shape == (18,)
    assert emff.load_scenario(emff.PAPER_SCENARIO_TEXT).kind == "paper"


# --- trim, linearization, design -----------------------------------------------------------------------------------

def test_trim_follows_the_closed_forms():
    t = emff.trim(PAPER)
    m, r0, w = 608.9, 7.5, 2 * np.pi / 7200
    assert t.centripetal_force_N == pytest.approx(m * r0 * w**2, rel=1e-14)  # Eq. 48
    mu0 = np.sqrt(m * r0 * w**2 * 2 * np.pi * (2 * r0) ** 4 / (3 * 1e-7 * 4 * np.pi))  # Eq. 49, μ0 = 4π·1e-7
    assert t.dipole_Am2 == pytest.approx(mu0, rel=1e-6)
    assert t.state(0.0).shape == (22,) and t.input().shape == (12,)


def test_linearization_shapes_names_and_second_order_form():
    lin = emff.linearize(PAPER)
    assert lin.A.shape == (18, 18) and lin.B.shape == (18, 12)
    assert lin.state_names == list(emff.STATE_NAMES) and lin.input_names == list(emff.INPUT_NAMES)
    # Eq. 58 and Eq. 67: the lower half of A is −M⁻¹[K C] and of B is M⁻¹F.
    Minv = np.linalg.inv(lin.M)
    lower = np.hstack([-Minv @ lin.K, -Minv @ lin.C])
    assert np.allclose(lin.A[9:], lower, rtol=1e-12, atol=1e-12 * np.abs(lin.A).max())
    assert np.allclose(lin.B[9:], Minv @ lin.F, rtol=1e-12, atol=1e-12 * np.abs(lin.B).max())
    assert np.array_equal(lin.A[:9, 9:], np.eye(9))
    # Open loop unstable (Sec. IV.A), controllable (Eq. 76): rank 18 of the scaled Kalman matrix.
    assert np.linalg.eigvals(lin.A).real.max() > 0
    Sx, Su = np.diag(lin.state_scale), np.diag(lin.input_scale)
    Ahat, Bhat = np.linalg.solve(Sx, lin.A @ Sx), np.linalg.solve(Sx, lin.B @ Su)
    # PBH (Eq. 75's rank condition one eigenvalue at a time): rank [Â − λI, B̂] = 18 for every eigenvalue.
    for lam in np.linalg.eigvals(Ahat):
        sigma = np.linalg.svd(np.hstack([Ahat - lam * np.eye(18), Bhat]), compute_uv=False)
        assert sigma[-1] > 1e-8 * sigma[0], lam
    # The Kalman matrix [B AB …] itself, column by column normalised (its columns span 10 orders of magnitude).
    kalman = emff.ctrb(Ahat, Bhat)
    assert kalman.shape == (18, 18 * 12)
    assert np.allclose(kalman[:, 12:24], Ahat @ Bhat, rtol=1e-14, atol=0)
    normalised = kalman / np.linalg.norm(kalman, axis=0).clip(min=1e-300)
    assert np.linalg.matrix_rank(normalised, tol=1e-10 * np.linalg.norm(normalised, 2)) == 18


@pytest.mark.parametrize("level", ["cheap", "reasonable", "expensive"])
def test_design_gain_equals_scipys_riccati_solution(level):
    d = emff.design(PAPER, level)
    lin = d.linearization
    # SciPy on the same problem, scaled by the test itself (the raw problem spans 14 orders of magnitude).
    Sx, Su = np.diag(lin.state_scale), np.diag(lin.input_scale)
    Ahat, Bhat = np.linalg.solve(Sx, lin.A @ Sx), np.linalg.solve(Sx, lin.B @ Su)
    Qhat, Rhat = Sx @ d.Q @ Sx, Su @ d.R @ Su
    Phat = solve_continuous_are(Ahat, Bhat, Qhat, Rhat)
    K_scipy = Su @ np.linalg.solve(Rhat, Bhat.T @ Phat) @ np.linalg.inv(Sx)
    assert np.abs(d.K - K_scipy).max() <= 1e-7 * np.abs(K_scipy).max()
    P_scipy = np.linalg.inv(Sx) @ Phat @ np.linalg.inv(Sx)
    assert np.abs(d.S - P_scipy).max() <= 1e-7 * np.abs(P_scipy).max()
    assert np.allclose(np.sort_complex(d.E), np.sort_complex(np.linalg.eigvals(lin.A - lin.B @ K_scipy)), rtol=1e-6)
    # python-control's lqr on the raw matrices gives the same K (emff scales inside).
    K, S, E = emff.lqr(lin.A, lin.B, d.Q, d.R)
    assert np.abs(K - K_scipy).max() <= 1e-7 * np.abs(K_scipy).max()
    assert d.relative_residual < 1e-10


def test_lqr_refuses_what_has_no_solution():
    A = np.array([[1.0, 0.0], [0.0, 2.0]])
    B = np.array([[1.0], [0.0]])  # the second mode is unstable and unreachable
    with pytest.raises(ValueError, match="stabiliz"):
        emff.lqr(A, B, np.eye(2), np.eye(1))
    with pytest.raises(ValueError):
        emff.lqr(A, B, np.eye(2), -np.eye(1))


# --- runs ----------------------------------------------------------------------------------------------------------

def x0_of(run):
    return np.array([run.initial.get(name, 0.0) for name in emff.STATE_NAMES])


def test_linear_response_equals_scipys_matrix_exponential(reasonable):
    t = np.linspace(0.0, 3000.0, 31)
    run = emff.simulate(reasonable, initial={"alpha1": 0.05, "r": 0.5}, t_eval=t)
    assert np.array_equal(run.t, t) and run.x.shape == (18, 31) and run.u.shape == (12, 31)
    lin = reasonable.linearization
    Acl = lin.A - lin.B @ reasonable.K
    expected = np.column_stack([expm(Acl * tk) @ x0_of(run) for tk in t])
    scale = lin.state_scale[:, None]
    assert np.abs((run.x_linear - expected) / scale).max() < 1e-9
    u0 = reasonable.trim.input()
    assert np.abs(run.u_linear - (u0[:, None] - reasonable.K @ expected)).max() < 1e-9 * lin.input_scale.max()


def test_nonlinear_run_equals_scipys_solve_ivp_on_the_modules_right_hand_side(reasonable):
    loop = reasonable.closed_loop
    start = {"alpha1": 0.05, "beta2": -0.02, "r": 0.3}
    t = np.linspace(0.0, 2000.0, 21)
    run = emff.simulate(reasonable, initial=start, t_eval=t, perturbation=0.0, rtol=1e-11)
    x0 = loop.initial_state(start)
    atol = 1e-11 * loop.state_scale
    ref = solve_ivp(loop.rhs, (0.0, 2000.0), x0, method="Radau", jac=loop.jacobian, t_eval=t, rtol=1e-11, atol=atol)
    assert ref.success
    deviations = np.column_stack([loop.deviation(tk, ref.y[:, k]) for k, tk in enumerate(t)])
    scale = reasonable.linearization.state_scale[:, None]
    assert np.abs((run.x - deviations) / scale).max() < 1e-7
    # The whole state too; the wheel angles grow without bound (5e5 rad here), so their error is relative.
    size = np.maximum(loop.state_scale, np.abs(ref.y).max(axis=1))
    assert (np.abs(run.state - ref.y).max(axis=1) / size).max() < 1e-7


def test_simulate_equals_the_cli_json_and_csv(reasonable, tmp_path):
    summary = cli("simulate", "--initial", "alpha1=0.05", "--initial", "r_dot=1e-4", "--horizon", "3000", "--json",
                  "--out", tmp_path)
    run = emff.simulate(PAPER, "reasonable", initial={"alpha1": 0.05, "r_dot": 1e-4}, horizon_s=3000)
    assert without(run.summary) == without(summary)
    assert run.csv() == pathlib.Path(summary["files"]["csv"]).read_text()
    # The design object gives the same run as the scenario.
    again = emff.simulate(reasonable, initial={"alpha1": 0.05, "r_dot": 1e-4}, horizon_s=3000)
    assert np.array_equal(again.x, run.x) and again.converged == summary["converged"]
    # With no start the CLI's default: Δr = 10 % of r0.
    default = emff.simulate(reasonable, horizon_s=600, linear=False)
    assert default.initial["r"] == pytest.approx(0.75, rel=1e-5) and default.x_linear is None


def test_design_analyze_and_boundary_equal_the_cli(reasonable):
    assert reasonable.to_dict() == cli("design", "--cost", "reasonable", "--json")
    assert emff.analyze(PAPER) == cli("analyze", "--json")
    args = dict(low_percent=30, high_percent=42, step_percent=4, precision_percent=2, horizon_s=20000)
    expected = cli("boundary", "--low", 30, "--high", 42, "--step", 4, "--precision", 2, "--horizon", 20000, "--json")
    assert without(emff.boundary(reasonable, **args)) == without(expected)


def test_roa_and_montecarlo_records_equal_the_cli(reasonable, tmp_path):
    roa = emff.roa(reasonable, ("alpha1", -0.3, 0.3, 3), ("r", -1.5, 1.5, 2), horizon_s=3000, threads=2)
    expected = cli("roa", "--x", "alpha1:-0.3:0.3:3", "--y", "r:-1.5:1.5:2", "--horizon", 3000, "--json",
                   "--no-figures", "--quiet", "--out", tmp_path)
    assert roa.points == expected["points"]
    assert roa.converged.shape == (2, 3) and roa.converged.sum() == expected["converged_count"]
    mc = emff.montecarlo(PAPER, samples=6, seed=11, horizon_s=3000, threads=1)
    expected = cli("montecarlo", "--samples", 6, "--seed", 11, "--horizon", 3000, "--json", "--no-figures", "--quiet",
                   "--out", tmp_path)
    assert mc.samples == expected["samples"]
    assert mc.interval == (expected["converged_fraction_interval"]["low"],
                           expected["converged_fraction_interval"]["high"])
    # The same for any thread count: each sample draws from (seed, index) alone.
    assert emff.montecarlo(PAPER, samples=6, seed=11, horizon_s=3000, threads=2).samples == mc.samples
    # The statistics as NumPy arrays: the CLI's numbers, and NumPy's own of the per-sample metrics.
    assert mc.gain == expected["gain"] == "nominal"
    for name, st in expected["statistics"].items():
        assert mc.statistics[name]["mean"] == st["mean"] and mc.statistics[name]["unit"] == st["unit"]
        assert mc.statistics[name]["counts"].tolist() == st["histogram"]["counts"]
        # Of the converged samples; the time in saturation of every sample that ran.
        counted = ~np.isnan(mc.metrics[name]) & (mc.converged | (name == "time_in_saturation_s"))
        values = mc.metrics[name][counted]
        assert values.size == st["count"]
        assert abs(np.quantile(values, 0.95) - mc.statistics[name]["q95"]) <= 1e-12 * max(abs(values).max(), 1e-300)
    assert mc.sensitivity == expected["sensitivity"]
    redesigned = emff.montecarlo(PAPER, samples=2, seed=11, horizon_s=3000, threads=1, redesign=True)
    assert redesigned.gain == "redesigned"


def test_formation_run_equals_the_cli(tmp_path):
    path = ROOT / "scenarios" / "formation_three.toml"
    expected = cli("simulate", "--scenario", path, "--horizon", 600, "--json", "--out", tmp_path)
    run = emff.simulate(emff.load_scenario(path), horizon_s=600)
    assert without(run.summary) == without(expected)
    model = emff.formation_model(emff.load_scenario(path))
    x, u = run.states[:, -1], emff.load_scenario(path).inputs
    assert model.rhs(x, u).shape == (48,)
    # Internal forces: the total linear momentum at the end is the initial one (its recorded drift is tiny).
    assert np.abs(model.linear_momentum(x) - run.linear_momentum_Ns[:, 0]).max() < 1e-6


def test_bad_arguments_are_refused_with_their_name(reasonable):
    with pytest.raises(ValueError, match="unknown name \"alpha9\""):
        emff.simulate(reasonable, initial={"alpha9": 0.1})
    with pytest.raises(TypeError, match="expected a number"):
        emff.simulate(reasonable, initial={"alpha1": "0.1"})
    with pytest.raises(emff.ScenarioError, match="array.radius_m"):
        emff.paper_scenario(set={"array.radius_m": "far"})
    with pytest.raises(TypeError):
        emff.paper_scenario(set={"array.radius_m": object()})
    with pytest.raises(ValueError, match="t_eval must start at 0"):
        emff.simulate(reasonable, t_eval=[1.0, 2.0])
    with pytest.raises(ValueError, match="strictly increasing"):
        emff.simulate(reasonable, t_eval=[0.0, 5.0, 5.0, 10.0])
    with pytest.raises(ValueError, match="rtol"):
        emff.simulate(reasonable, rtol=0.5)
    with pytest.raises(ValueError, match="horizon_s"):
        emff.simulate(reasonable, horizon_s=float("nan"))
    with pytest.raises(ValueError, match="at or beyond its bound"):
        emff.simulate(reasonable, initial={"alpha1": 1.5})
    with pytest.raises(ValueError, match="unknown cost level|cost"):
        emff.design(PAPER, "lavish")
    with pytest.raises(ValueError, match="divergence bound"):
        emff.roa(reasonable, ("r", -7.0, 7.0, 3))
    with pytest.raises(ValueError, match="open loop"):
        emff.simulate(emff.load_scenario(ROOT / "scenarios" / "formation_three.toml"), initial={"r": 1.0})


def test_long_runs_release_the_gil(reasonable):
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    counter = threading.Thread(target=count)
    counter.start()
    time.sleep(0.02)
    begin = time.perf_counter()
    # Sixteen runs last about 0.2 s here; the verdict below needs only that the call outlasts a few ticks,
    # not any particular speed (a faster machine finished four runs in 48 ms and failed an absolute bound).
    run = emff.roa(reasonable, ("alpha1", -0.2, 0.2, 16), horizon_s=36000, threads=1)
    end = time.perf_counter()
    stop.set()
    counter.join()
    during = [t for t in ticks if begin < t < end]
    assert run.converged.size == 16
    # With the GIL held the counter could not run at all during the call (zero ticks); released, it ticks
    # about once a millisecond. A quarter of that rate, and at least five ticks, leaves room for a loaded machine.
    assert len(during) >= max(5, 0.25 * (end - begin) / 0.001), (len(during), end - begin)


def test_ctrl_c_stops_a_long_computation():
    child = subprocess.Popen(
        [sys.executable, "-c", "import emff, sys; print('ready', flush=True); "
         "emff.roa(emff.paper_scenario(), ('alpha1', -0.5, 0.5, 400), threads=1)"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=os.environ)
    assert child.stdout.readline().strip() == "ready"
    time.sleep(0.3)
    child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=30)
    assert child.returncode != 0 and "KeyboardInterrupt" in err, err


def test_coil_sizing_is_eq_82_and_83():
    mr = np.array([10.0, 20.0, 40.0])
    assert np.allclose(emff.coil_dipole_Am2(16250.0, mr), 16250.0 * mr / 2, rtol=1e-15)  # Eq. 82
    f = emff.axial_force_N(16250.0, 20.0, 20.0, 10.0)
    assert f == pytest.approx(3 * 4e-7 * np.pi / (8 * np.pi) * 16250.0**2 * 400 / 10.0**4, rel=1e-12)  # Eq. 83
    assert emff.separation_for_force_m(16250.0, 20.0, f) == pytest.approx(10.0, rel=1e-12)


# --- the stubs -----------------------------------------------------------------------------------------------------

def stub_tree():
    return ast.parse((pathlib.Path(emff.__file__).parent / "_core.pyi").read_text())


def test_stubs_name_exactly_the_modules_contents():
    tree = stub_tree()
    stubbed = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    stubbed |= {n.target.id for n in tree.body if isinstance(n, ast.AnnAssign)}
    aliases = {t.id for n in tree.body if isinstance(n, ast.Assign) for t in n.targets}
    public = {n for n in dir(emff._core) if not n.startswith("__")} | {"__version__"}
    assert stubbed == public, (stubbed - public, public - stubbed)
    assert not aliases & public
    for node in tree.body:
        cls = getattr(emff._core, node.name) if isinstance(node, ast.ClassDef) else None
        if cls is None or issubclass(cls, Exception):
            continue  # an exception's attributes are set on each instance
        members = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
        runtime = {n for n in dir(cls) if not n.startswith("_")}
        assert members == runtime, (node.name, members - runtime, runtime - members)


def test_stubbed_parameters_are_the_modules():
    for node in stub_tree().body:
        if not isinstance(node, ast.FunctionDef):
            continue
        signature = getattr(emff._core, node.name).__doc__.splitlines()[0]
        runtime = re.findall(r"[(,] ?(\w+):", signature)
        stubbed = [a.arg for a in node.args.args]
        assert runtime == stubbed, (node.name, runtime, stubbed)
