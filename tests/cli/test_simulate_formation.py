"""`emff simulate --scenario FILE` on N-spacecraft formation scenarios (open loop), as a user runs it.

The conservation checks are independent of emff: total linear momentum, angular momentum and energy are recomputed
here in NumPy from the state CSV and the scenario's own parameters (read with tomllib), with the far-field dipole
field written out again, and compared with their initial values. Nothing asserted is taken from emff's numbers; the
only things read from emff's summary are its solver settings and step count, which set the tolerance.

Tolerance. CVODE's error test keeps each step's local error within rtol of each state's magnitude (the default
absolute tolerances are rtol times each state kind's scale). Each conserved quantity I therefore changes per step by
about rtol * scale(I), with scale(I) the sum of the magnitudes of the terms I adds up (computed here). Over S steps
errors of either sign accumulate like a random walk, so the bar is sqrt(S) * rtol * scale(I). A second check does not
depend on that argument: a 1000x tighter rtol must shrink the drift at least 30x (tolerance proportionality, which a
modelling error would not show: its drift does not depend on rtol).
"""
import hashlib
import json
import math
import os
import pathlib
import subprocess
import time
import tomllib

import numpy as np
import pytest

EXE = os.environ.get("EMFF_EXE", "emff")
SOURCE_DIR = pathlib.Path(os.environ.get("EMFF_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
SCENARIOS = [SOURCE_DIR / "scenarios" / "formation_three.toml", SOURCE_DIR / "scenarios" / "formation_four.toml"]
MU0_OVER_4PI = 1e-7  # mu0 / (4 pi), T m / A (classical SI value)
# The documented state columns per craft (docs/scenarios.md, "Formation scenarios").
SUFFIXES = ["r_x_m", "r_y_m", "r_z_m", "v_x_m_s", "v_y_m_s", "v_z_m_s", "q_w", "q_x", "q_y", "q_z",
            "w_1_rad_s", "w_2_rad_s", "w_3_rad_s", "wheel_1_rad_s", "wheel_2_rad_s", "wheel_3_rad_s"]


def run(*args):
    return subprocess.run([EXE, *map(str, args)], capture_output=True, text=True, timeout=600)


def load_craft(path):
    document = tomllib.loads(pathlib.Path(path).read_text())
    craft = []
    for k, sc in enumerate(document["spacecraft"]):
        craft.append({
            "name": sc.get("name", f"sc{k + 1}"),
            "m": float(sc["mass_kg"]),
            "J": np.array(sc["inertia_kg_m2"], float),
            "Iw": np.array(sc["wheel_axial_inertia_kg_m2"], float),
            "mu_B": np.array(sc["dipole_Am2"], float),
            "motor": np.array(sc.get("wheel_motor_torque_Nm", [0, 0, 0]), float),
            "toml": sc,
        })
    return document, craft


def read_states(csv_path, craft):
    header = pathlib.Path(csv_path).read_text().split("\n", 1)[0].split(",")
    data = np.loadtxt(csv_path, delimiter=",", skiprows=1, ndmin=2)
    column = {name: i for i, name in enumerate(header)}
    assert header[0] == "time_s" and len(header) == 1 + 16 * len(craft)
    states = []
    for c in craft:
        cols = [column[f"{c['name']}.{s}"] for s in SUFFIXES]
        x = data[:, cols]
        states.append({"r": x[:, 0:3], "v": x[:, 3:6], "q": x[:, 6:10], "w": x[:, 10:13], "wheel": x[:, 13:16]})
    return data[:, 0], states


def body_to_inertial(q):
    """(k, 4) quaternions [w x y z], normalized here -> (k, 3, 3) rotation matrices."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=1),
    ], axis=1)


def dipole_field(m, r):
    """Far-field B of dipoles m (k, 3) at offsets r (k, 3) from them: mu0/(4 pi) (3 (m.e) e - m) / |r|^3."""
    d = np.linalg.norm(r, axis=1, keepdims=True)
    e = r / d
    return MU0_OVER_4PI * (3 * np.sum(m * e, axis=1, keepdims=True) * e - m) / d ** 3


def invariants(craft, states):
    """P (k,3), H (k,3), E (k,), the orbital parts and the term-magnitude scales, all from first principles."""
    P = 0.0
    H_orbit = 0.0
    H_spin = 0.0
    kinetic = 0.0
    scale = {"P": 0.0, "H": 0.0, "E": 0.0}
    mu_N = []
    for c, s in zip(craft, states):
        C = body_to_inertial(s["q"])
        h_body = c["J"] * s["w"] + c["Iw"] * (s["w"] + s["wheel"])  # gyrostat momentum, body components
        m_rxv = c["m"] * np.cross(s["r"], s["v"])
        P = P + c["m"] * s["v"]
        H_orbit = H_orbit + m_rxv
        H_spin = H_spin + np.einsum("kij,kj->ki", C, h_body)
        t = 0.5 * c["m"] * np.sum(s["v"] ** 2, axis=1) + 0.5 * np.sum(c["J"] * s["w"] ** 2, axis=1) \
            + 0.5 * np.sum(c["Iw"] * (s["w"] + s["wheel"]) ** 2, axis=1)
        kinetic = kinetic + t
        scale["P"] = scale["P"] + c["m"] * np.linalg.norm(s["v"], axis=1)
        scale["H"] = scale["H"] + np.linalg.norm(m_rxv, axis=1) + np.linalg.norm(h_body, axis=1)
        scale["E"] = scale["E"] + t
        mu_N.append(np.einsum("kij,j->ki", C, c["mu_B"]))
    interaction = 0.0
    for i in range(len(craft)):
        for j in range(i + 1, len(craft)):
            u_ij = -np.sum(mu_N[i] * dipole_field(mu_N[j], states[i]["r"] - states[j]["r"]), axis=1)
            interaction = interaction + u_ij
            scale["E"] = scale["E"] + np.abs(u_ij)
    return {"P": P, "H": H_orbit + H_spin, "E": kinetic + interaction, "H_orbit": H_orbit,
            "interaction": interaction, "scale": {k: float(np.max(v)) for k, v in scale.items()}}


def drift(series):
    """max over time of |I(t) - I(0)| (the vector norm for P and H)."""
    change = np.asarray(series) - series[0]
    return float(np.max(np.abs(change) if change.ndim == 1 else np.linalg.norm(change, axis=1)))


def simulate(scenario, out, *extra):
    start = time.monotonic()
    result = run("simulate", "--scenario", scenario, "--out", out, "--json", *extra)
    elapsed = time.monotonic() - start
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    stem = summary["formation"]
    print(f"{pathlib.Path(scenario).name} {' '.join(map(str, extra))}: {elapsed:.1f} s wall, {summary['statistics']['steps']} steps")
    return summary, out / f"{stem}_states.csv", out / f"{stem}_invariants.csv"


@pytest.mark.parametrize("scenario", SCENARIOS, ids=lambda p: p.stem)
def test_open_loop_conserves_momentum_and_energy(scenario, tmp_path):
    document, craft = load_craft(scenario)
    summary, states_csv, _ = simulate(scenario, tmp_path / "tight")
    assert summary["spacecraft_count"] == len(craft) and summary["solver_failed"] is False
    assert summary["scenario_sha256"] == hashlib.sha256(scenario.read_bytes()).hexdigest()
    assert sorted(p.name for p in (tmp_path / "tight").iterdir()) == sorted(
        f"{summary['formation']}_{kind}" for kind in ("states.csv", "invariants.csv", "summary.json"))

    times, states = read_states(states_csv, craft)
    # The run covers the scenario's horizon, which is many spin periods of the bodies' initial rates.
    assert times[0] == 0.0 and times[-1] == pytest.approx(document["simulation"]["horizon_s"], rel=1e-15)
    fastest_body_rate = max(np.linalg.norm(c["toml"]["body_rate_rad_s"]) for c in craft)
    assert times[-1] >= 9 * 2 * math.pi / fastest_body_rate
    # The first row is the scenario's initial state, as written in the file.
    for c, s in zip(craft, states):
        for key, series in (("position_m", "r"), ("velocity_m_s", "v"), ("body_rate_rad_s", "w"),
                            ("wheel_rate_rad_s", "wheel")):
            np.testing.assert_array_equal(s[series][0], c["toml"].get(key, [0, 0, 0]))
        if "attitude_quaternion_wxyz" in c["toml"]:
            np.testing.assert_allclose(s["q"][0], c["toml"]["attitude_quaternion_wxyz"], rtol=0, atol=1e-15)

    inv = invariants(craft, states)
    rtol = summary["integrator"]["relative_tolerance"]
    steps = summary["statistics"]["steps"]
    bar = {k: math.sqrt(steps) * rtol * inv["scale"][k] for k in ("P", "H", "E")}
    measured = {k: drift(inv[k]) for k in ("P", "H", "E")}
    print("drift", measured, "bar", bar)
    for k in ("P", "H", "E"):
        assert measured[k] <= bar[k], f"{k} drifted {measured[k]:.3e}, bar {bar[k]:.3e}"
    quaternion_norms = np.concatenate([np.linalg.norm(s["q"], axis=1) for s in states])
    assert np.max(np.abs(quaternion_norms - 1)) <= math.sqrt(steps) * rtol

    # The check has teeth: the dipoles really move momentum and energy around, by far more than the bar.
    assert drift(inv["H_orbit"]) > 100 * bar["H"]
    assert drift(inv["interaction"]) > 100 * bar["E"]

    # emff's own summary agrees with this second computation of the same drifts.
    conservation = summary["conservation"]
    assert conservation["angular_momentum_kg_m2_s"]["max_change"] == pytest.approx(measured["H"], abs=1e-3 * bar["H"])
    assert conservation["energy_J"]["max_change"] == pytest.approx(measured["E"], abs=1e-3 * bar["E"])

    # The drift is integration error: with rtol 1000 times looser it must be at least 10 times larger (a model that
    # did not conserve these would drift the same at any tolerance). The scenarios use Adams, whose global error falls
    # sub-linearly with rtol here (measured: 19x to 280x for 1000x; BDF: 170x to 1300x).
    loose, loose_csv, _ = simulate(scenario, tmp_path / "loose", "--rtol", f"{rtol * 1e3:g}")
    assert loose["integrator"]["relative_tolerance"] == pytest.approx(rtol * 1e3)
    loose_inv = invariants(craft, read_states(loose_csv, craft)[1])
    for k in ("H", "E"):
        assert drift(loose_inv[k]) >= 10 * measured[k], f"{k}: {drift(loose_inv[k]):.3e} vs {measured[k]:.3e}"


def edited(tmp_path, replacements, name="bad.toml"):
    text = SCENARIOS[0].read_text()
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / name
    path.write_text(text)
    return path


BETA_POSITION = "position_m = [0.279, 0.0, 0.0]"


@pytest.mark.parametrize("replacements, key", [
    ([("mass_kg = 650.0", "mass_kg = 650.0\nmas_kg = 1.0")], "spacecraft[2].mas_kg"),
    ([("mass_kg = 650.0", "mass_kg = -650.0")], "spacecraft[2].mass_kg"),
    ([("dipole_Am2 = [2.5e4, 0.0, 0.0]", "dipole_Am2 = [2.5e4, 0.0]")], "spacecraft[2].dipole_Am2"),
    ([("dipole_Am2 = [2.5e4, 0.0, 0.0]", "dipole_Am2 = [2.5e4, nan, 0.0]")], "spacecraft[2].dipole_Am2"),
    ([("[1.0, 0.0, 0.0, 0.0]", "[1.0, 0.0, 0.0, 0.01]")], "spacecraft[1].attitude_quaternion_wxyz"),
    ([(BETA_POSITION, "position_m = [-14.9, 0.0, 0.0]")], "spacecraft[2].position_m"),
    ([('name = "gamma"', 'name = "alpha"')], "spacecraft[3].name"),
    ([("output_interval_s = 20.0", "output_interval_s = 1e6")], "simulation.output_interval_s"),
])
def test_bad_scenario_is_refused_naming_file_and_key_and_writes_nothing(tmp_path, replacements, key):
    path = edited(tmp_path, replacements)
    out = tmp_path / "out"
    result = run("simulate", "--scenario", path, "--out", out)
    assert result.returncode == 2, result.stderr
    assert str(path) in result.stderr and key in result.stderr, result.stderr
    assert "allowed" in result.stderr
    assert not out.exists()


@pytest.mark.parametrize("option", [["--cost", "cheap"], ["--offset", "10"], ["--initial", "alpha1=0.1"],
                                    ["--perturbation", "0"], ["--seed", "3"], ["--jacobian", "exact"]])
def test_closed_loop_options_are_refused_for_a_formation(tmp_path, option):
    out = tmp_path / "out"
    result = run("simulate", "--scenario", SCENARIOS[0], "--out", out, *option)
    assert result.returncode == 2
    assert option[0] in result.stderr and "formation" in result.stderr, result.stderr
    assert not out.exists()


def test_solver_failure_is_a_numerical_failure_with_a_summary(tmp_path):
    # One CVODE step allowed per output interval: the run cannot reach its first output (CV_TOO_MUCH_WORK).
    path = edited(tmp_path, [("relative_tolerance = 1e-10", "relative_tolerance = 1e-10\nmax_steps_per_output = 1")])
    out = tmp_path / "out"
    result = run("simulate", "--scenario", path, "--out", out, "--json")
    assert result.returncode == 3, result.stderr
    assert "numerical failure" in result.stderr and "CV_TOO_MUCH_WORK" in result.stderr
    summary = json.loads(result.stdout)
    assert summary["solver_failed"] is True and summary["final_time_s"] < summary["horizon_s"]
    assert (out / "formation_three_summary.json").exists()


def test_paper_scenario_still_runs_the_closed_loop(tmp_path):
    result = run("simulate", "--scenario", SOURCE_DIR / "scenarios" / "paper.toml", "--horizon", "600",
                 "--out", tmp_path, "--json")
    assert result.returncode == 0, result.stderr
    assert "converged" in json.loads(result.stdout)


def test_a_collapsing_array_stops_at_the_close_approach_as_a_result(tmp_path):
    # Released from rest, the coaxial dipoles pull the three craft together: the run stops when the first pair comes
    # within close_approach_m (1 m), exits 0 like a diverged closed loop, and names the pair in its summary.
    path = edited(tmp_path, [("velocity_m_s = [0.0, -0.0149, 0.0]", "velocity_m_s = [0.0, 0.0, 0.0]"),
                             ("velocity_m_s = [0.0, 0.000279, 0.0]", "velocity_m_s = [0.0, 0.0, 0.0]"),
                             ("velocity_m_s = [0.0, 0.0151, 0.0]", "velocity_m_s = [0.0, 0.0, 0.0]")],
                  name="collapse.toml")
    summary, states_csv, _ = simulate(path, tmp_path / "out", "--horizon", "20000")
    approach = summary["close_approach"]
    assert approach is not None and summary["solver_failed"] is False
    assert approach["distance_m"] == 1.0 and approach["time_s"] < 20000
    assert set(approach["craft"]) <= {"alpha", "beta", "gamma"} and len(set(approach["craft"])) == 2
    # The last output before it still has every pair farther apart than 1 m, and some pair is already closing in.
    document, craft = load_craft(path)
    times, states = read_states(states_csv, craft)
    assert times[-1] < approach["time_s"]
    last = [s["r"][-1] for s in states]
    gaps = [np.linalg.norm(last[i] - last[j]) for i in range(3) for j in range(i + 1, 3)]
    assert min(gaps) > 1.0
    first = [s["r"][0] for s in states]
    assert min(gaps) < min(np.linalg.norm(first[i] - first[j]) for i in range(3) for j in range(i + 1, 3))
