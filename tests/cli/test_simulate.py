"""`emff simulate` and `emff boundary` as a user runs them (paper Sec. V).

Facts asserted come from the paper (the 10 % run converges for the paper's design; the 40 % run fails in
alpha3/beta3), from conservation of angular momentum, from the symmetry of a pure radial start, or from the files'
own contracts (keys, columns, atomic output), never from emff's numbers.
"""
import csv
import json
import math
import os
import subprocess

EXE = os.environ.get("EMFF_EXE", "emff")
R0, M, I3A, I3D, SPIN = 7.5, 608.9, 10.0, 0.1, 2 * math.pi / 7200
H0 = -(I3A + M * R0**2) * SPIN  # Eq. 55: the RW-3 momentum of each craft at the trim, N·m·s
OUT_OF_PLANE = ("psi", "alpha1", "alpha2", "beta1", "beta2")


def run(*args, cwd=None):
    return subprocess.run([EXE, *map(str, args)], capture_output=True, text=True, timeout=300, cwd=cwd)


def rows(path):
    with open(path) as f:
        table = list(csv.reader(f))
    return table[0], [dict(zip(table[0], map(float, r))) for r in table[1:]]


def test_simulate_json_summary_and_files(tmp_path):
    result = run("simulate", "--offset", "10", "--horizon", "3600", "--out", tmp_path, "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    for key in ("converged", "outcome", "diverged_at_s", "peak_dipole_Am2", "peak_torque_Nm", "wall_time_s",
                "rw3_momentum_Nms", "angular_momentum_Nms", "final_equilibrium", "predicted_equilibrium",
                "perturbation", "initial_deviation", "peaks"):
        assert key in summary, key
    assert summary["converged"] is True and summary["outcome"] == "converged" and summary["diverged_at_s"] is None
    assert summary["final_equilibrium"]["stable"] is True
    assert summary["statistics"]["rhs_evaluations"] > 0 and summary["statistics"]["steps"] > 0
    assert summary["perturbation"]["size"] == 1e-6 and summary["perturbation"]["seed"] == 1
    files = sorted(p.name for p in tmp_path.iterdir())
    assert files == ["simulation_reasonable_10pct.csv", "simulation_reasonable_10pct_summary.json"]  # no temp files
    header, data = rows(tmp_path / "simulation_reasonable_10pct.csv")
    assert header[0] == "time_s" and len(header) == 1 + 2 * (18 + 12) + 2
    assert "d_r" in header and "u_mu_A1" in header and "h_A" in header and "lin_d_alpha3" in header
    first = data[0]
    assert first["time_s"] == 0.0
    assert abs(first["d_r"] - 0.75) < 1e-4  # 10 % of r0 = 7.5 m, plus the 1e-6 perturbation
    assert abs(first["h_A"] - H0) < 1e-4 * abs(H0)
    # Conservation of angular momentum: the offset orbit's extra momentum ends in the wheels (Eq. 55 at r0 + Δr).
    expected = H0 + M * ((1.1 * R0) ** 2 - R0**2) * SPIN
    assert abs(data[-1]["h_A"] - expected) < 1e-4 * abs(H0)
    assert abs(summary["rw3_momentum_Nms"]["final"][1] - expected) < 1e-4 * abs(H0)
    H = summary["angular_momentum_Nms"]
    assert H["relative_residual"] < 1e-8
    assert json.loads((tmp_path / "simulation_reasonable_10pct_summary.json").read_text())["converged"] is True


def test_a_pure_radial_start_stays_symmetric_and_the_perturbation_breaks_it(tmp_path):
    # The mirror symmetry z -> -z keeps a pure radial start's out-of-plane states at exactly zero.
    pure = run("simulate", "--offset", "10", "--horizon", "1200", "--perturbation", "0", "--out", tmp_path / "a")
    assert pure.returncode == 0, pure.stderr
    _, data = rows(tmp_path / "a" / "simulation_reasonable_10pct.csv")
    assert all(r["d_" + n] == 0.0 for r in data for n in OUT_OF_PLANE)
    perturbed = run("simulate", "--offset", "10", "--horizon", "1200", "--out", tmp_path / "b")
    assert perturbed.returncode == 0, perturbed.stderr
    _, data = rows(tmp_path / "b" / "simulation_reasonable_10pct.csv")
    assert max(abs(r["d_alpha1"]) for r in data) > 0.0


def test_simulate_reports_divergence_not_a_solver_failure(tmp_path):
    result = run("simulate", "--offset", "40", "--out", tmp_path, "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    assert summary["converged"] is False and summary["solver_failed"] is False
    assert summary["outcome"] == "diverged" and summary["diverged_at_s"] is not None
    assert summary["first_failing_dof"].split("_")[0] in ("alpha3", "beta3")  # the paper's DOFs (or their rates)
    # The linear loop is compared with the nonlinear one only where both exist, and the text says where that ends.
    assert summary["nonlinear_minus_linear_until_s"] <= summary["final_time_s"] < summary["horizon_s"]
    text = run("simulate", "--offset", "40", "--out", tmp_path / "text")
    assert text.returncode == 0, text.stderr
    assert "where the nonlinear run ended" in text.stdout, text.stdout
    converged = run("simulate", "--offset", "10", "--out", tmp_path / "converged")
    assert "where the nonlinear run ended" not in converged.stdout


def test_general_initial_state_and_inward_offset(tmp_path):
    result = run("simulate", "--initial", "alpha1=0.01", "--initial", "r_dot=1e-4", "--offset", "-5",
                 "--horizon", "3600", "--out", tmp_path, "--json")
    assert result.returncode == 0, result.stderr
    summary = json.loads(result.stdout)
    start = summary["initial_deviation"]
    assert start["alpha1"] == 0.01 and start["r_dot"] == 1e-4 and abs(start["r"] + 0.05 * R0) < 1e-12
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names[0].startswith("simulation_reasonable_") and "alpha1=0.01" in names[0]
    _, data = rows(tmp_path / names[0])
    assert abs(data[0]["d_alpha1"] - 0.01) < 1e-5


def test_an_explicit_plus_sign_is_a_number(tmp_path):
    result = run("simulate", "--initial", "alpha1=+0.01", "--horizon", "60", "--out", tmp_path, "--json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["initial_deviation"]["alpha1"] == 0.01


def test_scenario_initial_table_is_the_default_start(tmp_path):
    scenario = tmp_path / "s.toml"
    paper = open(os.path.join(os.environ["EMFF_SOURCE_DIR"], "scenarios", "paper.toml")).read()
    scenario.write_text(paper + "\n[simulation.initial]\nbeta2 = 0.02\n")
    result = run("simulate", "--scenario", scenario, "--horizon", "600", "--out", tmp_path / "o", "--json")
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["initial_deviation"]["beta2"] == 0.02


def test_bad_initial_options_are_bad_input(tmp_path):
    for args in (["--initial", "gamma=1"], ["--initial", "alpha1"], ["--initial", "alpha1=nan"],
                 ["--initial", "alpha1=0.1", "--initial", "alpha1=0.2"], ["--initial", "r=0.1", "--offset", "3"],
                 ["--offset", "nan"], ["--offset", "-95"], ["--initial", "alpha2=2"], ["--perturbation", "0.5"],
                 ["--perturbation", "nan"], ["--initial", "delta3_dot=1e9"], ["--seed", "-1"], ["--seed", "1.5"],
                 ["--seed", "99999999999999999999"], ["--horizon", "nan"], ["--rtol", "nan"]):
        result = run("simulate", *args, "--out", tmp_path / "x")
        assert result.returncode == 2, (args, result.stderr)
        assert result.stderr.strip(), args
    assert not (tmp_path / "x").exists()


def test_boundary_json_reports_the_scan_and_the_prediction():
    result = run("boundary", "--cost", "expensive", "--low", "20", "--high", "50", "--step", "10",
                 "--precision", "1", "--perturbation", "0", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    for key in ("critical_offset_percent", "critical_bracket_percent", "transitions", "trials", "prediction",
                "nothing_fails", "unresolved_trials", "perturbation"):
        assert key in out, key
    lo, hi = out["critical_bracket_percent"]
    assert lo < out["critical_offset_percent"] < hi and hi - lo <= 1.0
    assert out["failure_outcome"] == "unstable_equilibrium"
    predicted = out["prediction"]["first_unstable_outward_percent"]
    assert abs(out["critical_offset_percent"] - predicted) <= 1.0
    assert [t["offset_percent"] for t in out["trials"]] == sorted(t["offset_percent"] for t in out["trials"])


def test_boundary_says_when_nothing_fails():
    result = run("boundary", "--cost", "cheap", "--low", "0", "--high", "40", "--step", "20", "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["critical_offset_percent"] is None and out["nothing_fails"] is True


def test_bad_option_is_bad_input():
    assert run("simulate", "--method", "euler").returncode == 2
    assert run("boundary", "--initial", "r=0.1").returncode == 2
    assert run("boundary", "--high", "300").returncode == 2  # at the escape bound (r = 4 r0)
