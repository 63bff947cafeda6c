"""`emff reproduce` end to end: the report folder, its numbers beside the paper's, atomic replacement.

The paper's values are written here from the paper (Eqs. 49, 56, 73, 74, 76, Sec. V, Sec. VI), not from emff.
The run is the paper's default (10 h horizon), so that README's counts can be checked against it.
"""
import csv
import json
import math
import os
import pathlib
import subprocess

import pytest

EXE = os.environ.get("EMFF_EXE", "emff")
ROOT = pathlib.Path(os.environ.get("EMFF_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
MU0 = 4e-7 * math.pi
R0, M, I3A, I3D, SPIN = 7.5, 608.9, 10.0, 0.1, 2 * math.pi / 7200

FIGURES = ["fig04_open_loop_poles", "fig05_closed_loop_poles", "fig06_states_10pct", "fig07_inputs_10pct",
           "fig08_states_35pct", "fig09_inputs_35pct", "fig10_states_40pct", "fig11_inputs_40pct",
           "fig06t_states_10pct", "fig07t_inputs_10pct", "fig08t_states_35pct", "fig09t_inputs_35pct",
           "fig10t_states_40pct", "fig11t_inputs_40pct", "fig12_coil_force", "near_field_error", "boundary", "roa", "robustness",
           "stiffening"]


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce") / "paper"
    result = subprocess.run([EXE, "reproduce", "--out", str(out), "--quiet"],
                            capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""  # --quiet
    return out


def comparison(summary, ident):
    rows = [c for c in summary["comparisons"] if c["id"] == ident]
    assert len(rows) == 1, ident
    return rows[0]


def test_report_folder_is_complete(report):
    for name in ("report.md", "report.html", "summary.json", "scenario.toml"):
        assert (report / name).is_file(), name
    for figure in FIGURES:
        assert (report / "figures" / f"{figure}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert (report / "figures" / f"{figure}.svg").is_file()
    siblings = [p.name for p in report.parent.iterdir()]
    assert siblings == ["paper"], siblings  # no staging or old folders left behind


def test_region_of_attraction_agrees_with_the_boundary_scan(report):
    # The map's Δα1 = 0 row starts from offsets on the boundary scan's 2.5 % grid (multiples of 15 %), so the two
    # steps ran the same starts: every verdict must be the same.
    s = json.loads((report / "summary.json").read_text())
    assert set(s["roa"]) == {"cheap", "reasonable", "expensive"}
    for level, m in s["roa"].items():
        assert (m["x"]["points"], m["y"]["points"]) == (9, 5) and m["points"] == 45
        with open(report / m["csv"]) as f:
            roa = [row for row in csv.DictReader(f) if float(row["alpha1_rad"]) == 0.0]
        with open(report / "data" / f"boundary_{level}.csv") as f:
            trials = {round(float(row["offset_percent"]), 6): row["outcome"] for row in csv.DictReader(f)}
        assert len(roa) == 9
        for row in roa:
            percent = round(100 * float(row["r_m"]) / R0, 6)
            assert row["outcome"] == trials[percent], (level, percent)
        assert m["converged"] == sum(1 for row in csv.DictReader(open(report / m["csv"])) if row["converged"] == "true")


def test_numbers_beside_the_papers(report):
    s = json.loads((report / "summary.json").read_text())
    dipole = math.sqrt(M * 32 * math.pi * R0**5 * SPIN**2 / (3 * MU0))
    assert comparison(s, "eq49_dipole")["ours"] == pytest.approx(dipole, rel=1e-12)
    assert comparison(s, "eq56_wheel_rate")["ours"] == pytest.approx(-SPIN * (I3A + I3D + M * R0**2) / I3D, rel=1e-12)
    a = M * R0**2
    root = math.sqrt((a + 2 * I3A) ** 2 + (4 * I3A) ** 2)
    assert comparison(s, "eq73_unstable")["ours"] == pytest.approx(SPIN * math.sqrt((-a + root) / (2 * I3A)), rel=1e-8)
    assert comparison(s, "eq74_oscillation")["ours"] == pytest.approx(SPIN * math.sqrt((a + root) / (2 * I3A)), rel=1e-8)
    # The independent N-craft model has the same unstable and in-plane eigenvalues, and the extra modes it must have.
    assert comparison(s, "n_craft_eq73")["ours"] == pytest.approx(SPIN * math.sqrt((-a + root) / (2 * I3A)), rel=1e-8)
    assert comparison(s, "n_craft_eq74")["ours"] == pytest.approx(SPIN * math.sqrt((a + root) / (2 * I3A)), rel=1e-8)
    assert comparison(s, "n_craft_extra_modes")["ours"] == "6, 4, 4"
    assert comparison(s, "n_craft_run10")["status"] == "pass"
    assert comparison(s, "eq76_rank")["ours"] == 18
    assert comparison(s, "spectrum_shape")["status"] == "pass"
    for level in ("cheap", "reasonable", "expensive"):
        assert comparison(s, f"closed_loop_stable_{level}")["status"] == "pass"
    assert comparison(s, "run10_converges")["status"] == "pass"
    assert comparison(s, "coil_43m")["ours"] == pytest.approx(43.0, abs=0.5)      # "43 m"
    assert comparison(s, "coil_77m")["ours"] == pytest.approx(77.0, rel=0.05)     # "approximately 77 m"
    assert s["scenario"]["sha256"] and len(s["scenario"]["sha256"]) == 64
    # Sec. V for every design, from radial starts and with the attitude error; each with its verdict.
    runs = {(r["cost_level"], r["offset_percent"], r["start"]): r for r in s["runs"]}
    for level in ("cheap", "reasonable", "expensive"):
        for offset in (10, 35, 40):
            assert (level, offset, "radial") in runs and (level, offset, "attitude") in runs
        # The paper's Sec. V: 10 % and 35 % converge, 40 % does not; the row passes exactly when the runs say so.
        paper_like = [runs[(level, o, "radial")]["verdict_class"] for o in (10, 35, 40)] == ["pass", "pass", "fail"]
        assert comparison(s, f"sec5_verdicts_{level}")["status"] == ("pass" if paper_like else "differs")
        # The boundary row passes exactly when the scan's critical offset lies in the paper's 35-40 % bracket.
        b = s["boundary"][level]
        critical = b["critical_offset_percent"]
        in_bracket = critical is not None and 35 <= critical <= 40
        assert comparison(s, f"boundary_{level}")["status"] == ("pass" if in_bracket else "differs")
        assert comparison(s, f"boundary_{level}")["ours"] == critical
        if critical is not None:
            lo, hi = b["critical_bracket_percent"]
            assert lo < critical < hi and hi - lo <= 0.5
    # Conservation of angular momentum: a converged radial run ends with the offset orbit's extra momentum in the
    # wheels, h = h0 + m ((r0 + Δr)² − r0²) φ̇0 (Eq. 55 at the offset radius).
    h0 = -(I3A + M * R0**2) * SPIN
    for r in s["runs"]:
        if r["start"] == "radial" and r["outcome"] == "converged":
            expected = h0 + M * ((R0 * (1 + r["offset_percent"] / 100)) ** 2 - R0**2) * SPIN
            # the seeded perturbation (1e-6 of each state's scale) moves it by ~1e-4 N·m·s
            assert r["rw3_momentum_Nms"]["final"][0] == pytest.approx(expected, abs=1e-5 * abs(h0)), r["csv"]
    # The stiffening: the stored momentum's nutation is tens of times faster than anything without it.
    stiff = {(r["momentum"], r["loop"]): r for r in s["stiffening"]["runs"]}
    assert stiff[("stored", "open")]["fastest_open_loop_frequency_rad_s"] > \
        50 * stiff[("lumped", "open")]["fastest_open_loop_frequency_rad_s"]
    # Every differing row carries an explanation.
    for c in s["comparisons"]:
        assert c["status"] in ("pass", "differs", "not computed")
        if c["status"] == "differs":
            assert c["note"], c["id"]


def test_the_papers_runs_on_the_papers_hardware(report):
    """The saturation section: every design's radial runs with the coils of Sec. V (Eq. 19, 600 turns, 100 A,
    R = 0.75 m) and 140 mN·m wheel motors, checked against the clamp itself, the ideal runs and `emff simulate`."""
    s = json.loads((report / "summary.json").read_text())
    hardware = s["saturation"]["hardware"]
    coil_Am2 = 600 * 100 * math.pi * 0.75**2  # Eq. 19: N I π R²
    assert hardware["dipole_limit_Am2"] == pytest.approx(coil_Am2, rel=1e-12)
    assert hardware["torque_limit_Nm"] == 0.14
    runs = {(r["cost_level"], r["offset_percent"]): r for r in s["saturation"]["runs"]}
    assert set(runs) == {(level, o) for level in ("cheap", "reasonable", "expensive") for o in (10, 35, 40)}
    ideal = {(r["cost_level"], r["offset_percent"]): r for r in s["runs"] if r["start"] == "radial"}
    for key, r in runs.items():
        assert r["ideal_outcome"] == ideal[key]["outcome"], key
        # The clamp: no applied coil dipole or motor torque in the time series is beyond its limit.
        with open(report / r["csv"]) as f:
            rows = list(csv.DictReader(f))
        for name in rows[0]:
            if name.startswith("u_mu_") or name.startswith("u_T_"):
                limit = coil_Am2 if name.startswith("u_mu_") else 0.14
                assert max(abs(float(row[name])) for row in rows) <= limit * (1 + 1e-12), (key, name)
        held = [a for a in r["actuators"] if a["saturated_s"] > 0]
        if all(a["ideal_peak_demand"] is not None and a["ideal_peak_demand"] < a["limit"] for a in r["actuators"]):
            # Nothing the ideal loop asked reached a limit: the limited run is the ideal run.
            assert not held and r["outcome"] == ideal[key]["outcome"], key
            assert r["record"]["final_deviation"] == pytest.approx(ideal[key]["final_deviation"], rel=1e-9, abs=1e-12)
        if r["outcome"] != "converged" and ideal[key]["outcome"] == "converged":
            # A failure that the ideal actuators do not have is the hardware's: its cause names a held actuator.
            assert r["cause_kind"] == "saturation", key
            assert r["record"]["cause"]["actuator"] in {a["actuator"] for a in held}, key
    # The paper's Fig. 7 run survives its hardware, though its coils are held at their limit for seconds.
    assert comparison(s, "run10_on_paper_hardware")["status"] == ("pass" if runs[("reasonable", 10)]["outcome"] ==
                                                                  "converged" else "differs")
    # A second route: the same limits given to `emff simulate` as scenario keys.
    for level in ("cheap", "reasonable"):
        out = subprocess.run([EXE, "simulate", "--cost", level, "--offset", "10", "--json",
                              "--set", f"simulation.dipole_limit_Am2={coil_Am2!r}",
                              "--set", "simulation.torque_limit_Nm=0.14", "--out", str(report.parent / level)],
                             capture_output=True, text=True, timeout=300)
        assert out.returncode == 0, out.stderr
        direct = json.loads(out.stdout)
        row = runs[(level, 10)]
        assert direct["outcome"] == row["outcome"]
        if row["diverged_at_s"] is not None:
            assert direct["diverged_at_s"] == pytest.approx(row["diverged_at_s"], rel=1e-9)
        saturated = {a["actuator"]: a["time_beyond_s"] for a in direct["saturation"]["nonlinear"]}
        for a in row["actuators"]:
            assert saturated[a["actuator"]] == pytest.approx(a["saturated_s"], rel=1e-6, abs=1e-9), (level, a)


def test_the_robustness_study_is_emff_montecarlos(report, tmp_path):
    """The report's robustness section against `emff montecarlo` of the same scenario (its shipped 100 samples, seed
    1, 10 h runs): another path through the CLI, the same samples."""
    s = json.loads((report / "summary.json").read_text())
    r = s["robustness"]
    assert r["gain"] == "nominal" and r["cost_level"] == "reasonable" and r["samples"] == 100
    out = subprocess.run([EXE, "montecarlo", "--scenario", str(report / "scenario.toml"), "--out", str(tmp_path),
                          "--no-figures", "--quiet", "--json"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    direct = json.loads(out.stdout)
    assert r["converged"] == direct["converged_count"]
    assert r["outcome_counts"] == direct["outcome_counts"]
    assert r["sensitivity_order"] == direct["sensitivity"]["order"]
    data = json.loads((report / r["json"]).read_text())
    assert [x["values"] for x in data["samples"]] == [x["values"] for x in direct["samples"]]
    assert [x["outcome"] for x in data["samples"]] == [x["outcome"] for x in direct["samples"]]
    assert (report / "figures" / "robustness.png").stat().st_size > 1000


def test_summary_follows_its_schema(report):
    """The contract with the renderer, checked here by a second validator (python3-jsonschema; emff uses valijson)."""
    import jsonschema

    schema = json.loads((ROOT / "python" / "emff_report" / "summary.schema.json").read_text())
    jsonschema.Draft7Validator.check_schema(schema)
    s = json.loads((report / "summary.json").read_text())
    jsonschema.Draft7Validator(schema).validate(s)
    assert [f["name"] for f in s["figures"]] == FIGURES
    assert s["partial"] is False and s["failures"] == []
    assert all(step["ok"] for step in s["steps"])


def test_only_independent_comparisons_are_counted(report):
    """Issue 11's audit: 12 rows echo inputs, 3 evaluate emff's own formulas (Eqs. 49, 56 and the coil law's
    arithmetic) and 3 are emff's own Riccati residual bar; none of them is counted in the headline."""
    s = json.loads((report / "summary.json").read_text())
    kinds = {}
    for c in s["comparisons"]:
        kinds.setdefault(c["kind"], []).append(c["id"])
    assert len(kinds["input"]) == 12 and all(c in kinds["input"] for c in ("table2_r0", "table2_spin", "offset_35pct_m"))
    assert sorted(kinds["identity"]) == ["coil_1e5", "eq49_dipole", "eq56_wheel_rate"]
    assert sorted(kinds["own_bar"]) == [f"riccati_residual_{lvl}" for lvl in ("cheap", "expensive", "reasonable")]
    independent = [c for c in s["comparisons"] if c["kind"] == "independent"]
    counts = s["counts"]
    assert counts["comparisons"] == len(s["comparisons"])
    assert counts["independent"] == len(independent)
    assert counts["independent_pass"] == sum(c["status"] == "pass" for c in independent)
    assert counts["independent_differ"] == sum(c["status"] == "differs" for c in independent)
    md = (report / "report.md").read_text()
    head = md.split("## Steps")[0]
    assert (f"**{counts['independent']} independent comparisons with the paper: {counts['independent_pass']} pass, "
            f"{counts['independent_differ']} differ.**") in head
    for c in s["comparisons"]:
        assert c["provenance"], c["id"]  # every paper value names where in the paper it comes from


def test_readme_counts_are_the_reports(report):
    """README states the headline counts; they must be what `emff reproduce` finds on the paper's scenario."""
    import re

    s = json.loads((report / "summary.json").read_text())
    counts = s["counts"]
    readme = (ROOT / "README.md").read_text()
    m = re.search(r"(\d+) independent comparisons with the paper: (\d+) pass, (\d+) differ", readme)
    assert m, "README states the independent counts"
    assert tuple(map(int, m.groups())) == (counts["independent"], counts["independent_pass"],
                                           counts["independent_differ"])
    kinds = {k: sum(c["kind"] == k for c in s["comparisons"]) for k in ("input", "identity", "own_bar")}
    m = re.search(r"lists (\d+) more rows,\s+marked by kind and not counted: (\d+) echo the scenario's inputs, (\d+) "
                  r"evaluate the paper's closed forms by the same\s+formulas emff uses, and (\d+) show emff's own",
                  readme)
    assert m, "README states the other kinds"
    assert tuple(map(int, m.groups())) == (counts["comparisons"] - counts["independent"], kinds["input"],
                                           kinds["identity"], kinds["own_bar"])


def test_report_lists_every_comparison_and_figure(report):
    s = json.loads((report / "summary.json").read_text())
    md = (report / "report.md").read_text()
    for c in s["comparisons"]:
        assert c["quantity"].replace("|", "\\|") in md, c["id"]  # table cells escape |
    for figure in FIGURES:
        assert f"figures/{figure}.png" in md
    html = (report / "report.html").read_text()
    assert "data:image/png;base64," in html


def test_rerun_replaces_the_report_atomically(report):
    before = (report / "summary.json").read_text()
    bad = report.parent / "bad.toml"
    bad.write_text((report / "scenario.toml").read_text().replace("radius_m = 7.5", "radius_m = -7.5"))
    result = subprocess.run([EXE, "reproduce", "--scenario", str(bad), "--out", str(report), "--quiet"],
                            capture_output=True, text=True, timeout=300)
    bad.unlink()
    assert result.returncode == 2 and "radius_m" in result.stderr
    assert (report / "summary.json").read_text() == before  # refused input writes nothing
