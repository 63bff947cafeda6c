"""`emff roa`, `emff sweep`, `emff montecarlo` and `--set` as a user runs them, on threads and under mpirun.

What is asserted comes from outside the ensemble code: the same numbers from `emff simulate` and `emff boundary`
(a second path through the CLI), SciPy's Wilson interval, the declared distributions' own moments, and the
determinism contract (the same bytes for any thread count, rank count, or after a kill and --resume).
"""
import csv
import json
import os
import pty
import shutil
import signal
import subprocess
import sys
import time

import pytest

EXE = os.environ.get("EMFF_EXE", "emff")
MPI_EXE = os.environ.get("EMFF_MPI_EXE", "")
SOURCE = os.environ.get("EMFF_SOURCE_DIR", ".")
R0 = 7.5


def run(*args, timeout=300):
    return subprocess.run([EXE, *map(str, args)], capture_output=True, text=True, timeout=timeout)


def load(path):
    with open(path) as f:
        return json.load(f)


def without_files(result):
    result = dict(result)
    result.pop("files")
    return result


# --- determinism -------------------------------------------------------------------------------------------------

def montecarlo(out, *extra, exe=None, prefix=()):
    args = [*prefix, exe or EXE, "montecarlo", "--samples", 12, "--horizon", 7200, "--out", out, "--no-figures",
            "--quiet", *extra]
    return subprocess.run(list(map(str, args)), capture_output=True, text=True, timeout=300)


def test_montecarlo_is_the_same_for_one_thread_two_threads_and_two_mpi_ranks(tmp_path):
    results = {}
    for name, threads in (("t1", 1), ("t2", 2)):
        r = montecarlo(tmp_path / name, "--threads", threads)
        assert r.returncode == 0, r.stderr
        results[name] = load(tmp_path / name / "montecarlo_reasonable.json")
    assert without_files(results["t1"]) == without_files(results["t2"])
    with open(tmp_path / "t1" / "montecarlo_reasonable.csv") as a, open(tmp_path / "t2" / "montecarlo_reasonable.csv") as b:
        assert a.read() == b.read()
    if not MPI_EXE:
        pytest.skip("emff-mpi was not built (no MPI found)")
    mpirun = shutil.which("mpirun")
    assert mpirun, "emff-mpi is built but mpirun is missing"
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1", OMPI_MCA_rmaps_base_oversubscribe="1")
    args = [mpirun, "-n", "2", MPI_EXE, "montecarlo", "--samples", "12", "--horizon", "7200", "--out",
            str(tmp_path / "mpi"), "--no-figures", "--quiet", "--threads", "1"]
    r = subprocess.run(args, capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "1 thread(s) × 2 process(es)" in r.stdout
    mpi = load(tmp_path / "mpi" / "montecarlo_reasonable.json")
    assert without_files(mpi) == without_files(results["t1"])
    # One rank failing before the run (a scenario missing on one machine) stops the job; nothing waits for ever.
    r = subprocess.run([mpirun, "-n", "1", MPI_EXE, "montecarlo", "--samples", "4", "--out", str(tmp_path / "m1"),
                        "--no-figures", ":", "-n", "1", MPI_EXE, "montecarlo", "--scenario", str(tmp_path / "none.toml"),
                        "--samples", "4", "--out", str(tmp_path / "m1"), "--no-figures"],
                       capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode != 0 and "(rank 1): scenario refused" in r.stderr, r.stderr
    # Under mpirun only the ensembles run: any other command is refused before it does anything.
    r = subprocess.run([mpirun, "-n", "2", MPI_EXE, "analyze"], capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode != 0 and "only roa, sweep and montecarlo" in r.stderr


def test_a_killed_run_resumed_gives_the_same_files_as_an_uninterrupted_one(tmp_path):
    full = montecarlo(tmp_path / "full", "--threads", 2)
    assert full.returncode == 0, full.stderr
    journal = tmp_path / "cut" / "montecarlo_reasonable.journal.jsonl"
    for sig in (signal.SIGKILL, signal.SIGINT):
        shutil.rmtree(tmp_path / "cut", ignore_errors=True)
        p = subprocess.Popen([EXE, "montecarlo", "--samples", "12", "--horizon", "7200", "--out", str(tmp_path / "cut"),
                              "--no-figures", "--quiet", "--threads", "1"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        deadline = time.time() + 60
        while time.time() < deadline and (not journal.exists() or len(journal.read_text().splitlines()) < 4):
            time.sleep(0.005)
        p.send_signal(sig)
        _, err = p.communicate(timeout=60)
        lines = journal.read_text().splitlines()
        assert 4 <= len(lines) < 13, f"the run was not cut mid-way ({len(lines)} journal lines)"
        if sig == signal.SIGINT:  # Ctrl-C: exit 130, what is finished stays
            assert p.returncode == 130, err
        # Without --resume the unfinished journal is kept, not overwritten.
        again = montecarlo(tmp_path / "cut", "--threads", 2)
        assert again.returncode == 2 and "--resume" in again.stderr
        assert journal.read_text().splitlines()[: len(lines)] == lines
        resumed = montecarlo(tmp_path / "cut", "--threads", 2, "--resume")
        assert resumed.returncode == 0, resumed.stderr
        for name in ("montecarlo_reasonable.csv", "montecarlo_reasonable.json"):
            cut, whole = (tmp_path / "cut" / name).read_text(), (tmp_path / "full" / name).read_text()
            assert cut.replace(str(tmp_path / "cut"), "X") == whole.replace(str(tmp_path / "full"), "X"), name
    # A journal of another run (other options) is refused by --resume, naming what differs.
    other = montecarlo(tmp_path / "cut", "--threads", 2, "--resume", "--seed", 99)
    assert other.returncode == 2 and "seed" in other.stderr


def test_outputs_emff_did_not_write_are_never_replaced(tmp_path):
    (tmp_path / "roa_reasonable_r.csv").write_text("my precious data\n")
    r = run("roa", "--x", "r:0:1:2", "--horizon", 600, "--out", tmp_path, "--no-figures")
    assert r.returncode == 2 and "not an output of an earlier emff roa" in r.stderr
    assert (tmp_path / "roa_reasonable_r.csv").read_text() == "my precious data\n"
    (tmp_path / "roa_reasonable_r.csv").unlink()
    for _ in range(2):  # its own outputs it replaces
        r = run("roa", "--x", "r:0:1:2", "--horizon", 600, "--out", tmp_path, "--no-figures")
        assert r.returncode == 0, r.stderr


def test_a_cost_level_never_becomes_a_path(tmp_path):
    inner = tmp_path / "inner" / "out"
    r = run("sweep", "--param", "array.radius_m:7:8:2", "--cost", "/../../escaped/x", "--out", inner, "--no-figures")
    assert r.returncode == 2 and "unknown cost level" in r.stderr
    assert not (tmp_path / "inner").exists() and not (tmp_path / "escaped").exists()


def test_sweep_refuses_a_value_in_range_ends_but_not_between_before_any_work(tmp_path):
    r = run("sweep", "--param", "simulation.max_steps_per_output:1000:2001:3", "--out", tmp_path, "--no-figures")
    assert r.returncode == 2 and "1500.5" in r.stderr
    assert not list(tmp_path.iterdir())
    r = run("sweep", "--param", "simulation.horizon_s:100:200:2", "--horizon", 50, "--out", tmp_path)
    assert r.returncode == 2 and "also set by a command-line option" in r.stderr


def test_roa_starts_from_the_scenarios_initial_deviation(tmp_path):
    plain = run("roa", "--x", "r:0:0.75:2", "--horizon", 600, "--out", tmp_path / "a", "--no-figures", "--json")
    tilted = run("roa", "--x", "r:0:0.75:2", "--horizon", 600, "--set", "simulation.initial.alpha1=0.05",
                 "--out", tmp_path / "b", "--no-figures", "--json")
    assert plain.returncode == 0 and tilted.returncode == 0, tilted.stderr
    a, b = json.loads(plain.stdout)["points"], json.loads(tilted.stdout)["points"]
    assert b[0]["initial_scaled_deviation"] == pytest.approx(0.05, rel=1e-3)  # alpha1 dominates at r = 0
    assert a[0]["initial_scaled_deviation"] < 1e-5


def test_a_file_emff_did_not_write_is_never_replaced(tmp_path):
    (tmp_path / "montecarlo_reasonable.journal.jsonl").write_text("my notes\n")
    for extra in ((), ("--fresh",), ("--resume",)):
        r = montecarlo(tmp_path, *extra)
        assert r.returncode == 2 and "not an emff journal" in r.stderr
    assert (tmp_path / "montecarlo_reasonable.journal.jsonl").read_text() == "my notes\n"


# --- roa -----------------------------------------------------------------------------------------------------------

def test_roa_along_r_agrees_with_boundary_and_with_simulate(tmp_path):
    # Offsets at multiples of boundary's 2.5 % grid (-20 % .. 40 % of r0), so both commands run the same starts.
    r = run("roa", "--x", f"r:{-0.2 * R0}:{0.4 * R0}:7", "--out", tmp_path, "--no-figures", "--json")
    assert r.returncode == 0, r.stderr
    roa = json.loads(r.stdout)
    assert roa == load(tmp_path / "roa_reasonable_r.json")
    b = run("boundary", "--json")
    assert b.returncode == 0, b.stderr
    trials = {round(t["offset_percent"], 6): t for t in json.loads(b.stdout)["trials"]}
    assert len(roa["points"]) == 7
    for p in roa["points"]:
        percent = round(100 * p["r"] / R0, 6)
        assert percent in trials, percent
        assert p["outcome"] == trials[percent]["outcome"], (percent, p, trials[percent])
    # The paper's own runs (Sec. V): 10 % converges and 40 % does not, for the reasonable design.
    by_percent = {round(100 * p["r"] / R0): p for p in roa["points"]}
    assert by_percent[10]["converged"] is True and by_percent[40]["converged"] is False
    # One point again through emff simulate: the same verdict and the same final deviation, to the bit.
    p = by_percent[10]
    s = subprocess.run([EXE, "simulate", "--initial", f"r={p['r']!r}", "--out", str(tmp_path / "sim"), "--json"],
                       capture_output=True, text=True, timeout=300)
    assert s.returncode == 0, s.stderr
    summary = json.loads(s.stdout)
    assert summary["outcome"] == p["outcome"]
    assert summary["final_scaled_deviation"] == p["final_scaled_deviation"]
    assert summary["settling_time_s"] == p["settling_time_s"]
    assert 0 < p["settling_time_s"] < 36000


def test_roa_map_files_and_figure(tmp_path):
    r = run("roa", "--x", "r:-1.5:1.5:3", "--y", "alpha1:-0.2:0.2:2", "--horizon", 3600, "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    assert "converged" in r.stdout and "map (#" in r.stdout
    stem = tmp_path / "roa_reasonable_r_alpha1"
    result = load(f"{stem}.json")
    assert result["kind"] == "roa" and len(result["points"]) == 6 and result["points_count"] == 6
    for i, p in enumerate(result["points"]):
        assert p["index"] == i and {"r", "alpha1", "converged", "outcome", "settling_time_s"} <= set(p)
        assert p["r"] == [-1.5, 0.0, 1.5][i % 3] and p["alpha1"] == [-0.2, 0.2][i // 3]
    with open(f"{stem}.csv") as f:
        table = list(csv.DictReader(f))
    assert [float(row["r"]) for row in table] == [p["r"] for p in result["points"]]
    for ext in ("png", "svg"):
        assert os.path.getsize(f"{stem}.{ext}") > 1000


def test_roa_refuses_bad_axes(tmp_path):
    for axis, message in (("q:0:1:3", "unknown start coordinate \"q\""), ("r:0:23:3", "divergence bound"),
                          ("r:1:0:3", "above"), ("r:0:1", "NAME:LO:HI:N")):
        r = run("roa", "--x", axis, "--out", tmp_path, "--no-figures")
        assert r.returncode == 2 and message in r.stderr, (axis, r.stderr)
    r = run("roa", "--x", "r:0:1:2", "--y", "r:0:1:2", "--out", tmp_path)
    assert r.returncode == 2 and "both map r" in r.stderr


# --- sweep ---------------------------------------------------------------------------------------------------------

def test_sweep_equals_boundary_with_the_same_override(tmp_path):
    coarse = ("--step", 10, "--precision", 5, "--horizon", 7200)
    # Both craft's RW-3 torque weights, tied to one value.
    r = run("sweep", "--param", "lqr.input_weights[8],lqr.input_weights[11]:1:3:2", *coarse, "--out", tmp_path, "--json")
    assert r.returncode == 0, r.stderr
    sweep = json.loads(r.stdout)
    assert [v["value"] for v in sweep["values"]] == [1.0, 3.0]
    for v in sweep["values"]:
        b = run("boundary", "--set", f"lqr.input_weights[8]={v['value']!r}", "--set",
                f"lqr.input_weights[11]={v['value']!r}", *coarse, "--json")
        assert b.returncode == 0, b.stderr
        boundary = json.loads(b.stdout)
        assert v["critical_offset_percent"] == boundary["critical_offset_percent"]
        assert [(t["below_percent"], t["above_percent"]) for t in v["transitions"]] == \
            [(t["below_percent"], t["above_percent"]) for t in boundary["transitions"]]
    for ext in ("png", "svg", "csv"):
        assert os.path.getsize(tmp_path / f"sweep_reasonable_lqr_input_weights_8_and_1_more.{ext}") > 100


def test_sweep_checks_its_parameter_like_the_file(tmp_path):
    r = run("sweep", "--param", "array.radius_m:-1:5:2", "--out", tmp_path, "--no-figures")
    assert r.returncode == 2 and "array.radius_m" in r.stderr and "allowed" in r.stderr
    r = run("sweep", "--param", "array.radius:1:5:2", "--out", tmp_path, "--no-figures")
    assert r.returncode == 2 and "unknown key" in r.stderr


# --- montecarlo ----------------------------------------------------------------------------------------------------

def test_montecarlo_runs_the_shipped_default_and_reports_its_statistics(tmp_path):
    from scipy.stats import binomtest

    r = run("montecarlo", "--samples", 24, "--horizon", 3600, "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    result = load(tmp_path / "montecarlo_reasonable.json")
    assert result["sample_count"] == 24 and len(result["samples"]) == 24
    assert [s["index"] for s in result["samples"]] == list(range(24))
    k = result["converged_count"]
    assert k == sum(s["converged"] for s in result["samples"])
    assert result["converged_fraction"] == k / 24
    ci = binomtest(k, 24).proportion_ci(method="wilson")
    assert result["converged_fraction_interval"]["low"] == pytest.approx(ci.low, abs=1e-12)
    assert result["converged_fraction_interval"]["high"] == pytest.approx(ci.high, abs=1e-12)
    keys = [d["key"] for d in result["dispersions"]]
    assert "simulation.initial.r" in keys and "spacecraft.body_inertia_kg_m2[2]" in keys
    for s in result["samples"]:
        assert set(s["values"]) == set(keys)
        assert -2.25 <= s["values"]["simulation.initial.r"] <= 2.25
    assert len(result["worst_samples"]) == 10
    # Per outcome and cause, counted from the records here.
    by_cause = {}
    for s in result["samples"]:
        kind = s["cause"]["kind"] if s["cause"] else "none"
        by_cause.setdefault(s["outcome"], {}).setdefault(kind, 0)
        by_cause[s["outcome"]][kind] += 1
    assert result["outcome_cause_counts"] == by_cause
    # The deciles' homogeneity test against SciPy's on the same table (non-empty deciles).
    from scipy.stats import chi2_contingency

    for entry in result["sensitivity"]["by_dispersion"]:
        d = entry["deciles"]
        table = [[f, n - f] for f, n in zip(d["failures"], d["samples"]) if n > 0]
        failures = sum(f for f, _ in table)
        if 0 < failures < sum(f + p for f, p in table):
            chi2, p_value, dof, _ = chi2_contingency(list(zip(*table)), correction=False)
            assert d["degrees_of_freedom"] == dof
            assert d["chi_square"] == pytest.approx(chi2, rel=1e-12, abs=1e-12)
            assert d["p_value"] == pytest.approx(p_value, rel=1e-9, abs=1e-300)
    p_values = {e["key"]: e["deciles"]["p_value"] for e in result["sensitivity"]["by_dispersion"]}
    assert [p_values[k] for k in result["sensitivity"]["order"]] == sorted(p_values.values())
    assert set(result["histograms"]) >= set(keys)
    for ext in ("png", "svg", "csv"):
        assert os.path.getsize(tmp_path / f"montecarlo_reasonable.{ext}") > 100
    # The metrics' statistics against NumPy's on the samples' own numbers (quantiles by linear interpolation, the
    # standard deviation with n - 1, Sturges' bins over the data's range), each with its unit.
    import numpy as np

    units = {"settling_time_s": "s", "final_scaled_deviation": "1", "peak_dipole_Am2": "A·m²", "peak_torque_Nm": "N·m",
             "time_in_saturation_s": "s"}
    assert set(result["statistics"]) == set(units)
    for key, unit in units.items():
        st = result["statistics"][key]
        # Of the converged samples, but the time in saturation of every sample that ran.
        values = np.array([s["metrics"][key] for s in result["samples"]
                           if s["metrics"][key] is not None and (key == "time_in_saturation_s" or s["converged"])],
                          dtype=float)
        assert st["unit"] == unit and st["count"] == len(values) > 1, key
        # The worst samples by this metric: the largest values, in order.
        worst = result["worst_samples_by_metric"][key]
        assert [w["value"] for w in worst] == sorted(values, reverse=True)[:10], key
        q05, q50, q95 = np.quantile(values, [0.05, 0.5, 0.95])
        scale = max(abs(values).max(), 1e-300)
        for name, expected in (("mean", values.mean()), ("std", values.std(ddof=1)), ("q05", q05), ("q50", q50),
                               ("q95", q95), ("min", values.min()), ("max", values.max())):
            assert abs(st[name] - expected) <= 1e-12 * scale, (key, name, st[name], expected)
        counts, edges = np.histogram(values, bins="sturges")
        assert np.allclose(st["histogram"]["edges"], edges, rtol=0, atol=1e-12 * scale), key
        assert st["histogram"]["counts"] == counts.tolist(), key
    # The settling times' figure histogram spans the data, not [0, max].
    assert result["histograms"]["settling_time_s"]["edges"][0] == result["statistics"]["settling_time_s"]["min"]


# The run's record fields a sample and `emff simulate` both write, compared to the bit.
RECORD_FIELDS = ("outcome", "converged", "cause", "settling_time_s", "initial_scaled_deviation",
                 "final_scaled_deviation", "final_spectral_abscissa", "final_time_s", "final_wheel_momentum_Nms",
                 "peak_dipole_Am2", "peak_torque_Nm", "steps")


def mass_dispersed_scenario(tmp_path):
    """The paper's scenario, whose dispersions move the trim (its body mass, σ = 5 %), with σ doubled, and without its
    coil errors (which no design knows: a redesigned sample would rest at an offset too)."""
    with open(os.path.join(SOURCE, "scenarios", "paper.toml")) as f:
        text = "".join(line for line in f if not line.startswith('"spacecraft.coil_'))
    line = '"spacecraft.body_mass_kg" = { distribution = "normal", sigma = 30.0 }'
    assert line in text
    path = tmp_path / "mass.toml"
    path.write_text(text.replace(line, line.replace("30.0", "60.0"), 1))
    return path


def nominal_gain_run(scenario, samples, out):
    """A default (nominal-gain) Monte Carlo run of 1 h samples, checked to have run one law on every sample."""
    r = run("montecarlo", "--scenario", scenario, "--samples", samples, "--horizon", 3600, "--out", out,
            "--no-figures", "--json")
    assert r.returncode == 0, r.stderr
    result = json.loads(r.stdout)
    assert result["gain"] == "nominal"
    assert {s["design_sha256"] for s in result["samples"]} == {result["nominal_design_sha256"]}
    return result


def test_a_montecarlo_sample_is_the_nominal_design_on_its_spacecraft_as_simulate_runs_it(tmp_path):
    # The default runs one design: every sample's law is the nominal's (its digest), and a sample's run is `emff
    # simulate` of the dispersed scenario with the nominal design imposed (--design-from), to the bit.
    scenario = mass_dispersed_scenario(tmp_path)
    result = nominal_gain_run(scenario, 4, tmp_path / "mc")
    for sample in result["samples"][:2]:
        sets = sum((["--set", f"{k}={v!r}"] for k, v in sample["values"].items()), [])
        s = subprocess.run([EXE, "simulate", "--scenario", str(scenario), *sets, "--design-from", str(scenario),
                            "--horizon", "3600", "--seed", str(sample["perturbation_seed"]),
                            "--out", str(tmp_path / "sim"), "--json"], capture_output=True, text=True, timeout=300)
        assert s.returncode == 0, s.stderr
        summary = json.loads(s.stdout)
        assert summary["design_from"] == str(scenario)
        for field in RECORD_FIELDS:
            assert summary[field] == sample[field], field
        # Without --design-from the dispersed scenario is designed for itself: another run.
        own = subprocess.run([EXE, "simulate", "--scenario", str(scenario), *sets, "--horizon", "3600",
                              "--seed", str(sample["perturbation_seed"]), "--out", str(tmp_path / "own"), "--json"],
                             capture_output=True, text=True, timeout=300)
        assert own.returncode == 0, own.stderr
        assert json.loads(own.stdout)["final_scaled_deviation"] != sample["final_scaled_deviation"]


def test_redesign_gives_each_sample_its_own_design_where_its_draws_move_the_trim(tmp_path):
    scenario = mass_dispersed_scenario(tmp_path)
    runs = {}
    for mode, extra in (("nominal", []), ("redesigned", ["--redesign"])):
        r = run("montecarlo", "--scenario", scenario, "--samples", 6, "--horizon", 36000, "--out", tmp_path / mode,
                "--no-figures", "--json", *extra)
        assert r.returncode == 0, r.stderr
        runs[mode] = json.loads(r.stdout)
        assert runs[mode]["gain"] == mode
    nominal, redesigned = runs["nominal"]["samples"], runs["redesigned"]["samples"]
    header_digest = runs["nominal"]["nominal_design_sha256"]
    assert runs["redesigned"]["nominal_design_sha256"] == header_digest
    for a, b in zip(nominal, redesigned):
        assert a["values"] == b["values"] and a["start"] == b["start"]  # the same draws
        assert a["design_sha256"] == header_digest
        # Every draw moves the mass, so every redesigned sample has a law of its own...
        assert b["design_sha256"] != header_digest
        # ... and holds the nominal: it ends on the reference (to the convergence bar), while the nominal law on a
        # heavier or lighter craft ends at rest at an offset, its final error.
        assert a["converged"] and b["converged"]
        assert b["final_scaled_deviation"] < 1e-3 * b["initial_scaled_deviation"]
        assert a["final_scaled_deviation"] > 10 * b["final_scaled_deviation"]
    # Dispersions of the start alone: the same design either way, so the same runs to the bit.
    with open(os.path.join(SOURCE, "scenarios", "paper.toml")) as f:
        lines = [line for line in f if not line.startswith('"spacecraft.')]
    start_only = tmp_path / "start_only.toml"
    start_only.write_text("".join(lines))
    same = {}
    for mode, extra in (("nominal", []), ("redesigned", ["--redesign"])):
        r = run("montecarlo", "--scenario", start_only, "--samples", 3, "--horizon", 3600,
                "--out", tmp_path / ("start_" + mode), "--no-figures", "--json", *extra)
        assert r.returncode == 0, r.stderr
        same[mode] = json.loads(r.stdout)["samples"]
    for a, b in zip(same["nominal"], same["redesigned"]):
        assert a["design_sha256"] == b["design_sha256"]
        for field in RECORD_FIELDS:
            assert a[field] == b[field], field


def test_a_nominal_gain_run_refuses_a_dispersion_of_the_design(tmp_path):
    # The radius is the design's operating point: with one nominal design it would change nothing, so it is refused
    # naming the key and the way out; --redesign runs it.
    with open(os.path.join(SOURCE, "scenarios", "paper.toml")) as f:
        text = f.read()
    anchor = '"spacecraft.body_inertia_kg_m2[2]"'
    text = text.replace(anchor, '"array.radius_m" = { distribution = "normal", sigma = 0.1 }\n' + anchor, 1)
    path = tmp_path / "radius.toml"
    path.write_text(text)
    r = run("montecarlo", "--scenario", path, "--samples", 2, "--horizon", 600, "--out", tmp_path / "a",
            "--no-figures")
    assert r.returncode == 2, r.stderr
    assert "array.radius_m" in r.stderr and "--redesign" in r.stderr
    r = run("montecarlo", "--scenario", path, "--samples", 2, "--horizon", 600, "--out", tmp_path / "b",
            "--no-figures", "--redesign")
    assert r.returncode == 0, r.stderr
    # simulate --design-from refuses another operating point the same way.
    s = run("simulate", "--scenario", path, "--set", "array.radius_m=7.6", "--design-from", path, "--horizon", 600,
            "--out", tmp_path / "s")
    assert s.returncode == 2 and "radius" in s.stderr, s.stderr


def test_trajectories_only_when_asked_for(tmp_path):
    r = run("montecarlo", "--samples", 2, "--horizon", 600, "--out", tmp_path / "plain", "--no-figures")
    assert r.returncode == 0, r.stderr
    assert not (tmp_path / "plain" / "montecarlo_reasonable_trajectories").exists()
    r = run("montecarlo", "--samples", 2, "--horizon", 600, "--out", tmp_path / "kept", "--no-figures",
            "--trajectories", "--json")
    assert r.returncode == 0, r.stderr
    samples = json.loads(r.stdout)["samples"]
    folder = tmp_path / "kept" / "montecarlo_reasonable_trajectories"
    assert sorted(p.name for p in folder.iterdir()) == ["sample_0.csv", "sample_1.csv"]
    for s in samples:
        with open(folder / f"sample_{s['index']}.csv") as f:
            table = list(csv.DictReader(f))
        assert {"time_s", "d_r", "h_A"} <= set(table[0]) and "lin_d_r" not in table[0]
        assert float(table[-1]["time_s"]) == pytest.approx(min(s["final_time_s"], 600), abs=20)
    assert samples == load(tmp_path / "plain" / "montecarlo_reasonable.json")["samples"]  # the records are the same
    (folder / "notes.txt").write_text("mine\n")
    r = run("montecarlo", "--samples", 2, "--horizon", 600, "--out", tmp_path / "kept", "--no-figures", "--trajectories")
    assert r.returncode == 2 and "holds more than emff's" in r.stderr


def test_progress_line_only_on_a_terminal(tmp_path):
    r = run("roa", "--x", "r:0:1:2", "--horizon", 600, "--out", tmp_path / "a", "--no-figures")
    assert r.returncode == 0 and "\r" not in r.stderr and "ETA" not in r.stderr
    leader, follower = pty.openpty()
    p = subprocess.Popen([EXE, "roa", "--x", "r:0:1:2", "--horizon", "600", "--out", str(tmp_path / "b"),
                          "--no-figures"], stdout=subprocess.DEVNULL, stderr=follower)
    os.close(follower)
    chunks = []
    while True:
        try:
            data = os.read(leader, 4096)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    p.wait(timeout=60)
    os.close(leader)
    text = b"".join(chunks).decode()
    assert p.returncode == 0 and "points 2/2" in text and "ETA" in text


# --- --set on every command ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("command", [["analyze"], ["design"], ["simulate", "--horizon", "10", "--out", "OUT"],
                                     ["roa", "--x", "r:0:1:2", "--out", "OUT"]])
def test_set_is_refused_like_the_file(tmp_path, command):
    with open(os.path.join(SOURCE, "scenarios", "paper.toml")) as f:
        text = f.read()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("radius_m = 7.5", "radius_m = -1", 1))
    command = [str(tmp_path / "o") if c == "OUT" else c for c in command]
    from_file = run(*command, "--scenario", bad)
    from_set = run(*command, "--set", "array.radius_m=-1")
    for r in (from_file, from_set):
        assert r.returncode == 2, r.stderr
    assert "--set array.radius_m=-1: array.radius_m: value -1 is out of range" in from_set.stderr
    assert f"{bad}:6: array.radius_m: value -1 is out of range" in from_file.stderr
    assert from_set.stderr.split("(allowed:")[1] == from_file.stderr.split("(allowed:")[1]
    unknown = run(*command, "--set", "array.radius=7")
    assert unknown.returncode == 2 and "--set array.radius=7: array.radius: unknown key" in unknown.stderr


def test_set_changes_the_run():
    base = run("analyze", "--json")
    changed = run("analyze", "--set", "array.spin_period_s=3600", "--json")
    assert base.returncode == 0 and changed.returncode == 0, changed.stderr
    assert base.stdout != changed.stdout


def test_the_montecarlo_figure_labels_each_axis_with_its_unit():
    # The unit comes from the key's own name (the scenario keys carry it as a suffix) or, for the pair's start, from
    # the paper's symbols.
    code = ("from emff_report.ensemble_figures import unit_of_key as u; import json; print(json.dumps([u(k) for k in "
            "['simulation.initial.r', 'simulation.initial.alpha1', 'simulation.initial.alpha1_dot', "
            "'spacecraft.body_inertia_kg_m2[2]', 'spacecraft[2].mass_kg', 'simulation.initial.p1.offset_x_m', "
            "'settling_time_s', 'lqr.input_weights[3]']]))")
    r = subprocess.run([sys.executable if sys.executable.startswith("/usr/bin/") else "/usr/bin/python3", "-c", code],
                       capture_output=True, text=True, env={**os.environ, "PYTHONPATH": os.path.join(SOURCE, "python")})
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == ["m", "rad", "rad/s", "kg·m²", "kg", "m", "s", ""]


def test_every_montecarlo_record_holds_the_start_it_ran_from(tmp_path):
    # The scenario's own start (here alpha2, which no dispersion draws) is in the header and in every sample's start,
    # beside the drawn coordinates; a sample's start is what `emff simulate` with its values starts from.
    r = run("montecarlo", "--samples", 3, "--horizon", 600, "--out", tmp_path, "--no-figures", "--json",
            "--set", "simulation.initial.alpha2=0.01")
    assert r.returncode == 0, r.stderr
    result = json.loads(r.stdout)
    assert result["simulation"]["initial"]["alpha2"] == 0.01
    for sample in result["samples"]:
        start = sample["start"]
        assert start["alpha2"] == 0.01
        for key, value in sample["values"].items():
            if key.startswith("simulation.initial."):
                assert start[key[len("simulation.initial."):]] == value, key
        s = subprocess.run([EXE, "simulate", "--set", "simulation.initial.alpha2=0.01",
                            *sum((["--set", f"{k}={v!r}"] for k, v in sample["values"].items()), []),
                            "--horizon", "600", "--seed", str(sample["perturbation_seed"]), "--json"],
                           capture_output=True, text=True, timeout=300)
        assert s.returncode == 0, s.stderr
        assert json.loads(s.stdout)["initial_deviation"] == start


def test_a_formation_sample_is_the_nominal_design_on_its_craft_as_simulate_runs_it(tmp_path):
    # The same contract on a formation: the shipped three-craft line disperses the west craft's mass, so each sample's
    # plant is not the design's; one law for all, and a sample is `simulate --design-from` of its values, to the bit.
    scenario = os.path.join(SOURCE, "scenarios", "collinear_three.toml")
    result = nominal_gain_run(scenario, 3, tmp_path / "mc")
    sample = result["samples"][1]
    assert sample["values"]["spacecraft.west.mass_kg"] != 608.9
    sets = sum((["--set", f"{k}={v!r}"] for k, v in sample["values"].items()), [])
    s = subprocess.run([EXE, "simulate", "--scenario", scenario, *sets, "--design-from", scenario, "--horizon", "3600",
                        "--seed", str(sample["perturbation_seed"]), "--out", str(tmp_path / "sim"), "--json"],
                       capture_output=True, text=True, timeout=300)
    assert s.returncode == 0, s.stderr
    summary = json.loads(s.stdout)
    for field in RECORD_FIELDS:
        assert summary[field] == sample[field], field


def test_latin_hypercube_samples_fill_every_stratum_and_are_the_same_for_any_thread_count(tmp_path):
    outputs = {}
    for threads in (1, 2):
        r = run("montecarlo", "--samples", 20, "--horizon", 600, "--sampling", "latin_hypercube", "--threads", threads,
                "--out", tmp_path / f"t{threads}", "--no-figures", "--json")
        assert r.returncode == 0, r.stderr
        outputs[threads] = json.loads(r.stdout)
    assert outputs[1]["sampling"] == "latin_hypercube"
    assert without_files(outputs[1]) == without_files(outputs[2])
    # The start's radial offset is uniform on [-2.25, 2.25] m: its 20 draws fall one in each twentieth.
    r_values = [s["values"]["simulation.initial.r"] for s in outputs[1]["samples"]]
    strata = sorted(min(19, int((v + 2.25) / 4.5 * 20)) for v in r_values)
    assert strata == list(range(20))
    # The same key in the scenario file does the same.
    with open(os.path.join(SOURCE, "scenarios", "paper.toml")) as f:
        text = f.read()
    assert "\nsamples = 100\n" in text
    text = text.replace("\nsamples = 100\n", '\nsamples = 100\nsampling = "latin_hypercube"\n', 1)
    (tmp_path / "lhs.toml").write_text(text)
    r = run("montecarlo", "--scenario", tmp_path / "lhs.toml", "--samples", 20, "--horizon", 600, "--out",
            tmp_path / "file", "--no-figures", "--json")
    assert r.returncode == 0, r.stderr
    assert [s["values"] for s in json.loads(r.stdout)["samples"]] == [s["values"] for s in outputs[1]["samples"]]
