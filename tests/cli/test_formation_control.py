"""Closed-loop formations through the CLI, as a user runs them, checked against independent routes:

- the pair's N-craft design against the paper path's `emff design --json` (two formulations of one array);
- the trim's dipoles against the centripetal forces, with the far-field force written out again here in NumPy;
- the least-norm claim against SciPy's SLSQP (scipy.optimize.minimize) from many random starts: no start may find
  dipoles of smaller total norm that meet the same forces;
- the shipped arrays' closed loops converge, and their CSV names every coordinate by the scenario's craft names;
- bad closed-loop files are refused with the key, and an array that cannot be held exits 2 with the reason.
"""
import json
import math
import os
import pathlib
import subprocess
import tomllib

import numpy as np
import pytest
from scipy.optimize import minimize

EXE = os.environ.get("EMFF_EXE", "emff")
SOURCE_DIR = pathlib.Path(os.environ.get("EMFF_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
SCENARIOS = SOURCE_DIR / "scenarios"
MU0_OVER_4PI = 1e-7


def run(*args):
    return subprocess.run([EXE, *map(str, args)], capture_output=True, text=True, timeout=600)


def design_json(*args):
    r = run("design", *args, "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def far_field_force(mu_a, mu_b, offset):
    """Force on dipole a from dipole b, offset = r_a - r_b (the textbook point-dipole formula)."""
    d = np.linalg.norm(offset)
    n = offset / d
    return 3 * MU0_OVER_4PI / d**4 * (np.dot(mu_a, mu_b) * n + np.dot(mu_a, n) * mu_b + np.dot(mu_b, n) * mu_a
                                      - 5 * np.dot(mu_a, n) * np.dot(mu_b, n) * n)


def forces(dipoles, positions):
    return np.array([sum(far_field_force(dipoles[i], dipoles[j], positions[i] - positions[j])
                         for j in range(len(positions)) if j != i) for i in range(len(positions))])


def test_the_pairs_design_contains_the_paper_designs_spectrum():
    for level in ("cheap", "reasonable", "expensive"):
        paper = design_json("--cost", level)
        pair = design_json("--scenario", SCENARIOS / "pair_closed_loop.toml", "--cost", level)
        theirs = [complex(*v) for v in paper["closed_loop_eigenvalues"]]
        mine = [complex(*v) for v in pair["closed_loop_eigenvalues"]]
        assert len(mine) == 26 and pair["eigenvalue_origins"] == {"designed": 18, "centre_of_mass": 6,
                                                                  "dropped_coordinates": 2}
        unused = list(mine)
        for value in theirs:
            nearest = min(unused, key=lambda m: abs(m - value))
            assert abs(nearest - value) <= 1e-9 * abs(value), (level, value, nearest)
            unused.remove(nearest)
        spin = 2 * math.pi / 7200
        rest = sorted(unused, key=lambda v: (v.imag, v.real))
        assert all(abs(v - e) <= 1e-12 * spin for v, e in zip(rest, [-1j * spin] * 2 + [0] * 4 + [1j * spin] * 2))
        assert pair["linearization"]["dropped_coordinates"] == [
            "A.dwheel_3", "B.dwheel_3"]
        assert pair["controllability"]["controllable"] and pair["accounting_error"] < 1e-12


def trim_of(path):
    d = design_json("--scenario", path)
    craft = d["trim"]["spacecraft"]
    return (d, np.array([c["position_m"] for c in craft]), np.array([c["dipole_G_Am2"] for c in craft]),
            np.array([c["required_force_N"] for c in craft]))


def triangle_scenario(tmp_path, wheels="[0.0, 0.0, 0.1]", count=3):
    """An irregular polygon of `count` craft (different masses, rotated), named sc1, sc2, ..."""
    text = (SCENARIOS / "collinear_three.toml").read_text()
    head = text[:text.index("[[spacecraft]]")]
    craft = ""
    for k in range(count):
        a = 2 * math.pi * k / count + 0.3 + 0.1 * k * k
        craft += (f"[[spacecraft]]\nmass_kg = {600 + 40 * k}\ninertia_kg_m2 = [7.08, 7.08, 10.0]\n"
                  f"wheel_axial_inertia_kg_m2 = {wheels}\nposition_m = [{12 * math.cos(a)}, {12 * math.sin(a)}, 0.0]\n\n")
    path = tmp_path / ("triangle.toml" if count == 3 else f"polygon{count}.toml")
    path.write_text(head + craft)
    return path


@pytest.mark.parametrize("name", ["collinear_three", "collinear_five", "triangle"])
def test_the_trim_meets_the_forces_with_the_least_norm(name, tmp_path):
    # An irregular triangle's least-norm coils exert torques about the spin axis, which a momentum-storing RW-3 cannot
    # hold (the last test): its craft here have torque sources on every axis.
    path = triangle_scenario(tmp_path, "[0.0, 0.0, 0.0]") if name == "triangle" else SCENARIOS / f"{name}.toml"
    scenario = tomllib.loads(path.read_text())
    masses = np.array([c["mass_kg"] for c in scenario["spacecraft"]])
    spin = 2 * math.pi / scenario["spin"]["period_s"]
    d, positions, dipoles, required = trim_of(path)
    # The spin is about the centre of mass, and the forces are the centripetal ones, recomputed here.
    assert np.linalg.norm(masses @ positions) <= 1e-9 * masses.sum() * np.abs(positions).max()
    expected = -masses[:, None] * spin**2 * positions * np.array([1, 1, 0])
    scale = np.abs(expected).max()
    assert np.abs(required - expected).max() <= 1e-12 * scale
    assert np.abs(forces(dipoles, positions) - expected).max() <= 1e-10 * scale
    # No feasible point of smaller norm: SLSQP on min Σ|μ|² subject to the forces of craft 1..N-1, scaled.
    mu_scale = np.abs(dipoles).max()
    best = np.linalg.norm(dipoles)
    n = len(masses)
    rng = np.random.default_rng(3)
    feasible = 0
    for _ in range(12):
        start = rng.normal(size=3 * n)
        result = minimize(lambda x: x @ x, start, jac=lambda x: 2 * x, method="SLSQP",
                          constraints=[{"type": "eq", "fun": lambda x: (forces(
                              mu_scale * x.reshape(n, 3), positions)[:-1] - expected[:-1]).ravel() / scale}],
                          options={"maxiter": 500, "ftol": 1e-14})
        x = result.x.reshape(n, 3) * mu_scale
        if np.abs(forces(x, positions) - expected).max() <= 1e-8 * scale:
            feasible += 1
            assert np.linalg.norm(x) >= best * (1 - 1e-6), (np.linalg.norm(x), best)
    assert feasible >= 3  # the comparison saw several of SciPy's minima
    assert d["trim"]["starts_at_minimum"] >= 1


@pytest.mark.parametrize("name", ["collinear_three", "collinear_five", "triangle", "triangle_tilted", "square",
                                  "pentagon", "hexagon"])
def test_the_shipped_arrays_converge(name, tmp_path):
    r = run("simulate", "--scenario", SCENARIOS / f"{name}.toml", "--out", tmp_path, "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    assert summary["converged"] is True and summary["outcome"] == "converged" and summary["verdict_class"] == "pass"
    assert summary["final_equilibrium"]["stable"]
    h, p = summary["angular_momentum_Nms"], summary["linear_momentum_Ns"]
    assert h["residual"] <= summary["statistics"]["steps"] * summary["relative_tolerance"] * h["scale"]
    assert p["change"] <= 1e-10 * p["scale"]
    # The names of the release before, still written beside the schema's own.
    assert summary["momentum"]["residual_Nms"] == h["residual"] and summary["integrator"]["method"] == "bdf"
    csv = pathlib.Path(summary["files"]["csv"])
    header = csv.read_text().splitlines()[0].split(",")
    names = [c["name"] for c in tomllib.loads((SCENARIOS / f"{name}.toml").read_text())["spacecraft"]]
    assert header[0] == "time_s" and f"d_{names[0]}.drho_x" in header and f"lin_d_{names[-1]}.theta_3" in header
    assert f"u_{names[1]}.mu_1_Am2" in header and f"u_{names[1]}.motor_3_Nm" in header
    assert f"h_{names[1]}.wheel_3" in header


@pytest.mark.parametrize("name", ["triangle", "triangle_tilted"])
def test_arrays_without_weights_are_designed_with_weights_from_the_array(name):
    # Bryson's rule, recomputed here from the trim `emff design` reports: 1/(10 % of the nearest craft's distance)²,
    # 1/(that × Ω)², 1/(0.1 rad)², 1/|μ_trim|² on each coil, 1/(0.14 N·m)² on each motor.
    text = (SCENARIOS / f"{name}.toml").read_text()
    assert "\n[control.weights]" not in text  # (the comments name it)
    d = design_json("--scenario", SCENARIOS / f"{name}.toml")
    spin = 2 * math.pi / tomllib.loads(text)["spin"]["period_s"]
    craft = d["trim"]["spacecraft"]
    positions = np.array([c["position_m"] for c in craft])
    for i, (c, w) in enumerate(zip(craft, d["weights"])):
        assert w["name"] == c["name"] and len(w["from_array"]) == 6
        nearest = min(np.linalg.norm(positions[i] - positions[j]) for j in range(len(craft)) if j != i)
        assert w["position_per_m2"] == pytest.approx([1 / (0.1 * nearest) ** 2] * 3, rel=1e-12)
        assert w["velocity_s2_per_m2"] == pytest.approx([1 / (0.1 * nearest * spin) ** 2] * 3, rel=1e-12)
        assert w["attitude_per_rad2"] == pytest.approx([100.0] * 3, rel=1e-12)
        assert w["dipole_per_A2m4"] == pytest.approx([1 / c["dipole_magnitude_Am2"] ** 2] * 3, rel=1e-9)
        assert w["motor_torque_per_N2m2"] == pytest.approx([1 / 0.14**2] * 3, rel=1e-12)
    # A given family is the scenario's, and only the others are derived.
    r = run("design", "--scenario", SCENARIOS / f"{name}.toml", "--json",
            "--set", "control.weights.attitude_per_rad2=[5.0, 25.0, 8.0]")
    assert r.returncode == 0, r.stderr
    w = json.loads(r.stdout)["weights"][0]
    assert w["attitude_per_rad2"] == [5.0, 25.0, 8.0] and "attitude_per_rad2" not in w["from_array"]
    assert len(w["from_array"]) == 5


def test_an_unreachable_mode_is_named_with_its_shape_and_what_was_checked():
    # The square's least-norm coils circulate in the spin plane; a pair of out-of-plane modes (the craft moving across
    # the plane) at ±1.727 Ω is reached by no input. The refusal names it in the scenario's craft names, says what
    # was checked and what else could reach it; the shipped file's `trim = "most_controllable"` designs it.
    r = run("design", "--scenario", SCENARIOS / "square.toml", "--set", 'spin.trim="least_norm"')
    assert r.returncode == 2, r.stderr
    assert "not stabilizable" in r.stderr and "(1.727 Ω)" in r.stderr and "p1.drho_dot_z" in r.stderr, r.stderr
    assert "every trim dipole lies in the spin plane" in r.stderr and 'trim = "most_controllable"' in r.stderr, r.stderr
    d = design_json("--scenario", SCENARIOS / "square.toml")
    assert d["trim"]["dipole_solution"].startswith("most controllable of "), d["trim"]["dipole_solution"]
    assert d["controllability"]["stabilizable"] and d["riccati_relative_residual"] <= 1e-10
    least = 4 * 6789.0**2  # the least-norm trim's, four coils of 6,789 A·m²
    assert d["trim"]["dipole_norm_Am2"] ** 2 > least
    r = run("design", "--scenario", SCENARIOS / "square.toml", "--set", 'spin.trim="best"')
    assert r.returncode == 2 and "spin.trim" in r.stderr and '"most_controllable"' in r.stderr, r.stderr


def polygon_out_of_plane_stiffness(count, side_m=10.0, mass_kg=608.9):
    """The second derivation of docs/n-craft-control.md §5, in NumPy: a regular polygon held by coils circulating in
    the plane (tangential, equal), its z-force's derivatives by the craft's z offsets (K_zz) and by their coils'
    out-of-plane components (K_zmu), by central differences of the textbook far-field force."""
    radius = side_m / (2 * math.sin(math.pi / count))
    spin = 2 * math.pi / 7200
    places = np.array([[radius * math.cos(2 * math.pi * k / count), radius * math.sin(2 * math.pi * k / count), 0.0]
                       for k in range(count)])
    tangents = np.array([np.cross([0, 0, 1], p / radius) for p in places])
    inward = forces(tangents, places)[0] @ (-places[0] / radius)
    dipoles = math.sqrt(mass_kg * spin**2 * radius / inward) * tangents  # Ω² m R inward from each craft's neighbours
    assert np.abs(forces(dipoles, places) + mass_kg * spin**2 * places).max() < 1e-12 * mass_kg * spin**2 * radius
    h, k_zz, k_zmu = 1e-4, np.zeros((count, count)), np.zeros((count, count))
    for j in range(count):
        up, down = places.copy(), places.copy()
        up[j, 2] += h
        down[j, 2] -= h
        k_zz[:, j] = (forces(dipoles, up)[:, 2] - forces(dipoles, down)[:, 2]) / (2 * h)
        tilt_up, tilt_down = dipoles.copy(), dipoles.copy()
        tilt_up[j, 2] += 1.0
        tilt_down[j, 2] -= 1.0
        k_zmu[:, j] = (forces(tilt_up, places)[:, 2] - forces(tilt_down, places)[:, 2]) / 2.0
    return k_zz / mass_kg, k_zmu, spin


@pytest.mark.parametrize("count", [4, 8])
def test_an_even_polygons_unreachable_mode_is_its_alternating_out_of_plane_motion(count, tmp_path):
    # With every coil in the plane, out-of-plane motion is forced only through the coils' out-of-plane components (a
    # tilt adds one, (θ × μ)_z). For the circulating coils K_zmu is an antisymmetric circulant, so its Fourier modes
    # k = 0 (the centre of mass) and k = N/2 (the alternating pattern (−1)^i) get no force: on an even polygon the
    # alternating motion, an eigenvector of K_zz/m with eigenvalue −ω², is unreachable at ±iω. emff's refusal must name
    # that frequency.
    k_zz, k_zmu, spin = polygon_out_of_plane_stiffness(count)
    assert np.abs(k_zmu + k_zmu.T).max() < 1e-12 * np.abs(k_zmu).max()
    alternating = np.array([(-1.0) ** i for i in range(count)])
    assert np.abs(k_zmu.T @ alternating).max() < 1e-12 * np.abs(k_zmu).max()
    eigenvalue = (alternating @ k_zz @ alternating) / count
    assert np.abs(k_zz @ alternating - eigenvalue * alternating).max() < 1e-9 * np.abs(k_zz).max()
    omega_over_spin = math.sqrt(-eigenvalue) / spin
    if count == 4:
        path = SCENARIOS / "square.toml"
    else:
        text = (SCENARIOS / "hexagon.toml").read_text()
        head = text[:text.index("[[spacecraft]]")].replace('trim = "most_controllable"', "")
        radius = 10.0 / (2 * math.sin(math.pi / count))
        craft = "".join(
            f'[[spacecraft]]\nname = "p{k + 1}"\nmass_kg = 608.9\ninertia_kg_m2 = [7.08, 7.08, 10.0]\n'
            f"wheel_axial_inertia_kg_m2 = [0.0, 0.0, 0.1]\n"
            f"position_m = [{radius * math.cos(2 * math.pi * k / count)!r}, "
            f"{radius * math.sin(2 * math.pi * k / count)!r}, 0.0]\n"
            for k in range(count))
        path = tmp_path / "octagon.toml"
        path.write_text(head + craft)
    r = run("design", "--scenario", path, "--set", 'spin.trim="least_norm"')
    assert r.returncode == 2 and "not stabilizable" in r.stderr, r.stderr
    named = float(r.stderr.split(" Ω)")[0].rsplit("(", 1)[1])
    assert abs(named - omega_over_spin) < 1e-3, (named, omega_over_spin)
    # The cause checked is said with the pattern itself: every craft, signs alternating.
    pattern = r.stderr.split("along the pattern of z-motions (")[1].split(")")[0].split(", ")
    signs = [float(entry.split()[1]) for entry in pattern]
    assert len(signs) == count and all(abs(abs(v) - 1) < 1e-6 for v in signs), pattern
    assert all(signs[i] == -signs[i + 1] for i in range(count - 1)), pattern


def test_the_most_controllable_trim_designs_the_hexagon_that_least_norm_cannot():
    # The hexagon's least-norm trim leaves a mode with a PBH margin of 2.2e-10 and the Riccati solve misses its bar;
    # another local minimum reaches every mode with a margin of 1.5e-6 and is designed.
    d = design_json("--scenario", SCENARIOS / "hexagon.toml")
    assert d["trim"]["dipole_solution"].startswith("most controllable of "), d["trim"]["dipole_solution"]
    assert d["controllability"]["stabilizable"] and d["riccati_relative_residual"] <= 1e-10
    assert d["controllability"]["smallest_pbh_margin"] > 1e-7
    r = run("design", "--scenario", SCENARIOS / "hexagon.toml", "--set", 'spin.trim="least_norm"')
    assert r.returncode == 3 and "residual_bar" in r.stderr, (r.returncode, r.stderr)


def closed_loop_text(extra_craft_key="", extra_root=""):
    text = (SCENARIOS / "pair_closed_loop.toml").read_text()
    first = text.index("[[spacecraft]]")
    return extra_root + text[:first] + text[first:].replace('name = "A"\n', 'name = "A"\n' + extra_craft_key, 1)


@pytest.mark.parametrize("edit, key", [
    (dict(extra_craft_key="dipole_Am2 = [1.0, 0.0, 0.0]\n"), "dipole_Am2"),
    (dict(extra_craft_key="initial_attitude_error_rad = [3.0, 0.0, 0.5]\n"), "initial_attitude_error_rad"),
    (dict(extra_craft_key="color = 1\n"), "color"),
])
def test_bad_closed_loop_files_are_refused_with_the_key(edit, key, tmp_path):
    path = tmp_path / "bad.toml"
    text = closed_loop_text(**edit)
    if key == "initial_attitude_error_rad":  # replace the file's own value instead of repeating the key
        text = text.replace("initial_attitude_error_rad = [0.0, 0.0, 0.0]\n", "", 1)
    path.write_text(text)
    r = run("design", "--scenario", path)
    assert r.returncode == 2 and key in r.stderr and str(path) in r.stderr, r.stderr


def test_control_needs_a_spin_and_weights(tmp_path):
    text = (SCENARIOS / "pair_closed_loop.toml").read_text()
    no_spin = tmp_path / "no_spin.toml"
    no_spin.write_text(text.replace("[spin]\nperiod_s = 7200.0", "[unused]\nperiod_s = 7200.0")
                       .replace('wheel_momentum = "cancel_own_share"', ""))
    r = run("design", "--scenario", no_spin)
    assert r.returncode == 2, r.stderr
    no_weights = tmp_path / "no_weights.toml"
    no_weights.write_text(text.replace("[control.weights]", "[control.other]"))
    r = run("design", "--scenario", no_weights)
    assert r.returncode == 2 and "weights" in r.stderr, r.stderr


def test_a_formation_without_a_control_table_is_designed_at_the_default_level(tmp_path):
    text = (SCENARIOS / "triangle.toml").read_text()
    start, end = text.index("[control]"), text.index("[simulation]")
    bare = tmp_path / "bare.toml"
    bare.write_text(text[:start] + text[end:])
    mine, shipped = design_json("--scenario", bare), design_json("--scenario", SCENARIOS / "triangle.toml")
    assert mine["cost_level"] == "reasonable"
    assert np.allclose(mine["gain"], shipped["gain"], rtol=0, atol=1e-12 * np.abs(shipped["gain"]).max())


def with_given_dipoles(text, dipoles, skip=None):
    """The scenario text with trim_dipole_G_Am2 after each craft's position_m line (but the craft `skip`)."""
    lines, craft, out = text.splitlines(), -1, []
    for line in lines:
        out.append(line)
        if line.startswith("[[spacecraft]]"):
            craft += 1
        if line.startswith("position_m") and craft != skip:
            out.append("trim_dipole_G_Am2 = [" + ", ".join(repr(float(v)) for v in dipoles[craft]) + "]")
    return "\n".join(out) + "\n"


def test_given_trim_dipoles_are_checked_not_searched(tmp_path):
    # The square's most controllable trim, given back as every craft's trim_dipole_G_Am2 with the least-norm choice:
    # the same trim and the same gain; a dipole 0.1 % off no longer holds the forces; a craft without the key and a
    # choice among searched trims are refused with the key.
    searched = design_json("--scenario", SCENARIOS / "square.toml")
    dipoles = [c["dipole_G_Am2"] for c in searched["trim"]["spacecraft"]]
    text = (SCENARIOS / "square.toml").read_text().replace('trim = "most_controllable"', "")
    given = tmp_path / "given.toml"
    given.write_text(with_given_dipoles(text, dipoles))
    mine = design_json("--scenario", given)
    assert mine["trim"]["dipole_solution"] == "given"
    assert mine["trim"]["force_residual"] <= 1e-12
    K, K0 = np.array(mine["gain"]), np.array(searched["gain"])
    assert np.abs(K - K0).max() <= 1e-8 * np.abs(K0).max()
    off = [list(d) for d in dipoles]
    off[1] = [1.001 * v for v in off[1]]
    given.write_text(with_given_dipoles(text, off))
    r = run("design", "--scenario", given)
    assert r.returncode == 2 and "do not hold this array" in r.stderr, r.stderr
    given.write_text(with_given_dipoles(text, dipoles, skip=2))
    r = run("design", "--scenario", given)
    assert r.returncode == 2 and "trim_dipole_G_Am2" in r.stderr and '"p3"' in r.stderr, r.stderr
    given.write_text(with_given_dipoles((SCENARIOS / "square.toml").read_text(), dipoles))
    r = run("design", "--scenario", given)
    assert r.returncode == 2 and "most_controllable" in r.stderr and "trim" in r.stderr, r.stderr


def test_an_array_that_cannot_be_held_exits_2_with_the_reason(tmp_path):
    # The paper's craft (RW-3 storing momentum on the spin axis): nothing balances a dipole torque about that axis.
    # An irregular triangle (9 dipole components; 6 force equations and 2 independent spin-axis torques) is held by
    # dipoles of its family whose spin-axis torques vanish. Five craft (15 components; 12 + 4 equations) are not.
    r = run("design", "--scenario", triangle_scenario(tmp_path))
    assert r.returncode == 0, r.stderr
    r = run("design", "--scenario", triangle_scenario(tmp_path, count=5))
    assert r.returncode == 2 and "cannot hold its attitude" in r.stderr, (r.returncode, r.stderr)
    assert 'spacecraft "sc' in r.stderr, "the craft is named as in the scenario"


# --- boundary and roa on formation scenarios --------------------------------------------------------------------------

def test_boundary_of_the_pair_through_the_n_craft_path_is_the_papers_sec_v():
    """Sec. V: at the expensive level the loop converges from 35 % and not from 40 %. Two hours tell them apart."""
    r = run("boundary", "--scenario", SCENARIOS / "pair_closed_loop.toml", "--cost", "expensive", "--low", 35,
            "--high", 40, "--step", 5, "--precision", 5, "--horizon", 7200, "--json")
    assert r.returncode == 0, r.stderr
    b = json.loads(r.stdout)
    assert b["kind"] == "boundary" and b["scenario_kind"] == "formation" and b["direction"] == "expansion"
    assert b["reach_percent"] == pytest.approx(300.0, abs=1e-9)  # r = 4 r0: the paper scan's escape bound
    assert [t["offset_percent"] for t in b["trials"]] == [35.0, 40.0]
    assert b["trials"][0]["outcome"] == "converged"
    assert b["trials"][1]["verdict_class"] == "fail"
    assert b["critical_offset_percent"] == 37.5 and b["critical_bracket_percent"] == [35.0, 40.0]


def test_roa_of_the_pair_through_the_n_craft_path_agrees_with_the_paper_paths(tmp_path):
    """The expansion is the paper's Δr: away from either path's boundary (30.5 % and 31.7 % at this level) the two
    formulations of the pair give the same verdicts."""
    offsets = [10.0, 25.0, 40.0]
    r = run("roa", "--scenario", SCENARIOS / "pair_closed_loop.toml", "--cost", "reasonable",
            "--x", "expansion_percent:10:40:3", "--horizon", 3600, "--threads", 2, "--no-figures", "--quiet",
            "--out", tmp_path / "f", "--json")
    assert r.returncode == 0, r.stderr
    formation = json.loads(r.stdout)
    assert formation["formation"] == "pair_closed_loop" and formation["x"]["unit"] == "%"
    assert [p["expansion_percent"] for p in formation["points"]] == offsets
    r0 = 7.5
    r = run("roa", "--cost", "reasonable", "--x", f"r:{0.10 * r0}:{0.40 * r0}:3", "--horizon", 3600, "--threads", 2,
            "--no-figures", "--quiet", "--out", tmp_path / "p", "--json")
    assert r.returncode == 0, r.stderr
    paper = json.loads(r.stdout)
    assert [p["class"] for p in formation["points"]] == [p["class"] for p in paper["points"]] == ["pass", "pass", "fail"]
    csv = (tmp_path / "f" / "roa_pair_closed_loop_reasonable_expansion_percent.csv").read_text().splitlines()
    assert csv[0].startswith("index,expansion_percent,converged,outcome,class,cause_kind,diverged_at_s,first_failing_bound")
    assert len(csv) == 4


@pytest.mark.parametrize("args, words", [
    (["roa", "--x", "A.spin_x_rad:0:1:3"], ["unknown start coordinate", "expansion_percent", "A.offset_x_m"]),
    (["roa", "--x", "C.offset_x_m:0:1:3"], ["unknown start coordinate"]),
    (["roa", "--x", "expansion_percent:0:10:3", "--y", "A.offset_y_m:0:1:3"], ["sets A.offset_y_m too",
                                                                             "cannot be mapped together"]),
    # A 50 m out puts the craft 65 m apart, beyond the escape bound (1 + 3) × 15 m.
    (["roa", "--x", "A.offset_x_m:0:50:3"], ["beyond the divergence bound on A-B"]),
    (["roa", "--x", "A.offset_x_m:0:1:3", "--initial", "alpha1=0.1"], ["--initial alpha1=0.1", 'unknown name "alpha1"']),
    (["boundary", "--high", 300], ["strictly inside [-90, 300] %", "A-B outward"]),
    (["boundary", "--initial", "alpha1=0.1"], ["--initial alpha1=0.1", "A.offset_x_m"]),
])
def test_formation_maps_and_scans_refuse_what_they_cannot_run(args, words, tmp_path):
    out = ["--out", tmp_path] if args[0] == "roa" else []
    r = run(*args, "--scenario", SCENARIOS / "pair_closed_loop.toml", *out)
    assert r.returncode == 2, (r.returncode, r.stderr)
    for word in words:
        assert word in r.stderr, r.stderr


def test_boundary_along_start_needs_a_start_of_either_kind(tmp_path):
    r = run("boundary", "--along", "start")  # the paper's file gives no start
    assert r.returncode == 2 and "are all zero" in r.stderr, r.stderr
    # The pair scans along a start too: 100 % of it is that start's own run.
    start = ["--initial", "r=0.75", "--initial", "alpha1=0.01", "--horizon", 600]
    r = run("boundary", "--along", "start", *start, "--low", 50, "--high", 100, "--step", 50, "--precision", 50,
            "--json")
    assert r.returncode == 0, r.stderr
    b = json.loads(r.stdout)
    assert b["direction"] == "start" and [t["offset_percent"] for t in b["trials"]] == [50.0, 100.0]
    r = run("simulate", *start, "--out", tmp_path / "run", "--json")
    assert r.returncode == 0, r.stderr
    direct = json.loads(r.stdout)
    assert b["trials"][1]["outcome"] == direct["outcome"]
    assert b["trials"][1]["final_scaled_deviation"] == direct["final_scaled_deviation"]
    assert b["trials"][1]["steps"] == direct["statistics"]["steps"]
    text = (SCENARIOS / "pair_closed_loop.toml").read_text()
    still = tmp_path / "still.toml"
    still.write_text(text.replace("initial_offset_m = [0.75, 0.0, 0.0]", "initial_offset_m = [0.0, 0.0, 0.0]")
                     .replace("initial_offset_m = [-0.75, 0.0, 0.0]", "initial_offset_m = [0.0, 0.0, 0.0]"))
    r = run("boundary", "--scenario", still, "--along", "start")
    assert r.returncode == 2 and "are all zero" in r.stderr, r.stderr


# --- emff reproduce --scenario <formation> ----------------------------------------------------------------------------

def test_the_report_of_the_pair_holds_the_trim_designs_runs_and_a_boundary_like_the_paper_paths(tmp_path):
    out = tmp_path / "report"
    r = run("reproduce", "--scenario", SCENARIOS / "pair_closed_loop.toml", "--horizon", 7200, "--out", out,
            "--quiet")
    assert r.returncode == 0, r.stderr
    for name in ("report.md", "report.html", "summary.json", "scenario.toml", "figures/layout.png",
                 "figures/spectrum.svg", "figures/boundary.png", "figures/run_reasonable.png", "data/run_cheap.csv"):
        assert (out / name).is_file(), name
    s = json.loads((out / "summary.json").read_text())
    assert s["kind"] == "formation_report" and s["spacecraft"] == ["A", "B"] and not s["partial"]
    assert [e["level"] for e in s["levels"]] == ["cheap", "reasonable", "expensive"]  # by their factor
    assert all(e["run"]["converged"] for e in s["levels"])
    # Each level's design is `emff design --json`'s (without the gain).
    reasonable = next(e for e in s["levels"] if e["level"] == "reasonable")["design"]
    direct = design_json("--scenario", SCENARIOS / "pair_closed_loop.toml", "--cost", "reasonable")
    assert reasonable["closed_loop_eigenvalues"] == direct["closed_loop_eigenvalues"]
    # The boundary along the expansion against the paper path's along Δr, over the whole range: the same sequence of
    # verdict changes (measured over 10 h runs: the two inward brackets identical, the outward edge 1.25 % apart, where
    # the two feedback laws' second-order difference shows).
    b = s["boundary"]
    paper = run("boundary", "--cost", "reasonable", "--horizon", 7200, "--json")
    assert paper.returncode == 0, paper.stderr
    p = json.loads(paper.stdout)
    assert [(t["below"], t["above"]) for t in b["transitions"]] == [(t["below"], t["above"]) for t in p["transitions"]]
    for ours, theirs in zip(b["transitions"], p["transitions"]):
        assert abs(ours["at_percent"] - theirs["at_percent"]) <= 6.0, (ours, theirs)
    assert 25.0 < b["critical_offset_percent"] < 40.0
    assert "Stability boundary" in (out / "report.md").read_text()


def test_the_formation_report_refuses_what_it_cannot_do(tmp_path):
    r = run("reproduce", "--scenario", SCENARIOS / "pair_closed_loop.toml", "--roa-grid", "5x5", "--out", tmp_path / "a")
    assert r.returncode == 2 and "--roa-grid" in r.stderr, r.stderr
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("a user's file")
    r = run("reproduce", "--scenario", SCENARIOS / "pair_closed_loop.toml", "--out", mine, "--no-render")
    assert r.returncode == 2, r.stderr
    assert (mine / "notes.txt").read_text() == "a user's file"
    open_loop = next(p for p in SCENARIOS.glob("*.toml") if "[formation]" in p.read_text() and "[spin]" not in p.read_text())
    r = run("reproduce", "--scenario", open_loop, "--out", tmp_path / "b", "--no-render")
    assert r.returncode == 2 and "no closed loop to report" in r.stderr, r.stderr
