"""emff_report (python/emff_report) on a small synthetic data folder that follows the `emff reproduce` contract.

Needs only Debian's python3 with numpy and matplotlib; no emff build. Run:
    /usr/bin/python3 -m pytest -q python/tests/test_emff_report.py
"""
import base64
import json
import os
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))

from emff_report.document import inline_html  # noqa: E402

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
STATES = ["r", "phi", "psi", "alpha1", "alpha2", "alpha3", "beta1", "beta2", "beta3"]
STATES += [s + "_dot" for s in STATES]
INPUTS = ["mu_A1", "mu_A2", "mu_A3", "mu_B1", "mu_B2", "mu_B3",
          "T_Am1", "T_Am2", "T_Am3", "T_Bm1", "T_Bm2", "T_Bm3"]
LEVELS = ("cheap", "reasonable", "expensive")
OFFSETS = (10, 35, 40)
EXTERNAL_URL = "http://www.amsuper.com"

# (id, section, kind, quantity, unit, paper, paper_text, provenance, ours, rule, tolerance, status, note)
COMPARISONS = [
    ("table2_r0", "parameters", "input", "Nominal array radius", "m", 7.5, "7.5 m", "Table 2", 7.5, "relative",
     1e-12, "pass", "An input."),
    ("eq49_dipole", "trim", "identity", "Nominal dipole", "A·m²", 17130.02, "Eq. 49", "Eq. 49", 17130.02,
     "relative", 1e-12, "pass", "same formula"),
    ("eq73_unstable", "open_loop", "independent", "Unstable eigenvalue λ15", "1/s", 8.73e-4, "Eq. 73", "Eq. 73",
     8.7317e-4, "relative", 1e-3, "pass", "closed form"),
    ("eq76_rank", "controllability", "independent", "Controllability rank", "", 18, "18 = n", "Eq. 76", 18,
     "relative", 0, "pass", "see [derivation](../../docs/derivation.md)"),
    ("riccati_residual_reasonable", "lqr", "own_bar", "Riccati residual", "", None, "≤ 1e-10 (emff's bar)",
     "not in the paper", 1e-15, "claim", None, "pass", ""),
    ("run10_peak_torque", "runs", "independent", "Peak wheel torque, 10 % run", "N·m", 0.14, "~140 mN·m", "Fig. 7",
     0.0975, "order_of_magnitude", 10, "pass", "order of magnitude | as in the paper"),
    ("boundary_reasonable", "boundary", "independent", "Critical offset, reasonable", "%", 37.5,
     "between 35 % and 40 %", "Sec. V", 30.47, "relative", 0.07, "differs",
     f"see [simulation.md](../../docs/simulation.md); wire data [AMSC]({EXTERNAL_URL})"),
    ("boundary_cheap", "boundary", "independent", "Critical offset, cheap", "%", 37.5, "between 35 % and 40 %",
     "Sec. V", None, "relative", 0.07, "not computed", "the scan was not computed"),
    ("sep_3x", "coil", "independent", "Separation at 10 mN, 3× wire", "m", 77, "≈ 77 m, read off Fig. 12b",
     "Fig. 12b", 75.26, "relative", 0.05, "pass", "**√3** × 43 m"),
]
INDEPENDENT = [c for c in COMPARISONS if c[2] == "independent"]

FIGURES = [
    {"name": "fig04_open_loop_poles", "section": "open_loop", "kind": "open_loop_poles", "caption": "Fig. 4"},
    {"name": "fig05_closed_loop_poles", "section": "lqr", "kind": "closed_loop_poles", "caption": "Fig. 5"},
]
for _start, _t in (("radial", ""), ("attitude", "t")):
    for _i, _off in enumerate(OFFSETS):
        for _signals in ("states", "inputs"):
            _n = 6 + 2 * _i + (_signals == "inputs")
            FIGURES.append({"name": f"fig{_n:02d}{_t}_{_signals}_{_off}pct", "section": "runs", "kind": "response",
                            "signals": _signals, "cost_level": "reasonable", "offset_percent": _off,
                            "start": _start, "number": f"{_n}{_t}",
                            "csv": f"data/simulation_reasonable_{_off}pct{'_attitude' if _t else ''}.csv",
                            "caption": f"Fig. {_n}{_t} — run"})
FIGURES += [
    {"name": "fig12_coil_force", "section": "coil", "kind": "coil_force", "caption": "Fig. 12"},
    {"name": "near_field_error", "section": "coil", "kind": "near_field_error", "caption": "Near field"},
    {"name": "boundary", "section": "boundary", "kind": "boundary", "caption": "Stability boundary"},
    {"name": "stiffening", "section": "stiffening", "kind": "stiffening", "caption": "Gyroscopic stiffening"},
]
FIGURE_NAMES = [f["name"] for f in FIGURES]


def _write_csv(path, header, rows):
    with open(path, "w", encoding="utf-8") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join("" if v is None else (repr(float(v)) if isinstance(v, (float, np.floating))
                                                   else str(v)) for v in r) + "\n")


def make_out(root):
    """A synthetic OUT folder: every file of the contract, a few rows each."""
    out = pathlib.Path(root) / "paper"
    data = out / "data"
    data.mkdir(parents=True)
    _write_csv(data / "open_loop_eigenvalues.csv", ["re", "im", "class"],
               [(8.7e-4, 0.0, "unstable real"), (-8.7e-4, 0.0, "stable real"), (1e-9, 0.0, "zero"),
                (-1e-9, 0.0, "zero"), (1e-17, 4.22, "imaginary axis"), (1e-17, -4.22, "imaginary axis"),
                (0.0, 8.7e-4, "imaginary axis"), (0.0, -8.7e-4, "imaginary axis")])
    _write_csv(data / "closed_loop_eigenvalues.csv", ["cost_level", "re", "im"],
               [(lev, -k * s, k * w) for lev, k in zip(LEVELS, (3.0, 1.0, 0.3))
                for s, w in ((0.5, 0.5), (0.5, -0.5), (5.0, 7.0), (5.0, -7.0), (7e-3, 0.0))])
    runs = []
    for lev in LEVELS:
        for off in OFFSETS:
            for start in ("radial", "attitude"):
                diverged = lev == "reasonable" and off == 40
                unstable = lev == "expensive" and off == 40
                suffix = "_attitude" if start == "attitude" else ""
                t = np.linspace(0, 80 if diverged else 36000, 5 if diverged else 9)
                decay = np.exp(-t / (40 if diverged else 3000))
                header, row_cols = ["time_s"], [t]
                for prefix in ("", "lin_"):
                    for i, s in enumerate(STATES):
                        header.append(f"{prefix}d_{s}")
                        row_cols.append(0.075 * off * decay if s == "r" else
                                        (1e-3 * (i % 4) * decay * np.cos(t / 500)))
                    for i, u in enumerate(INPUTS):
                        header.append(f"{prefix}u_{u}")
                        row_cols.append((1.7e4 + 1e5 * decay) if u.startswith("mu") else 0.1 * decay * (i % 3 == 2))
                    if not prefix:
                        header += ["h_A", "h_B"]
                        row_cols += [-29.9 + 5 * (1 - decay), -29.9 + 5 * (1 - decay)]
                # the contract's column order: time, d_*, u_*, h_A, h_B, lin_d_*, lin_u_*
                _write_csv(data / f"simulation_{lev}_{off}pct{suffix}.csv", header, list(zip(*row_cols)))
                runs.append({"cost_level": lev, "offset_percent": off, "start": start,
                             "outcome": "diverged" if diverged else "unstable_equilibrium" if unstable else "converged",
                             "verdict_class": "fail" if diverged or unstable else "pass",
                             "converged": not (diverged or unstable),
                             "diverged_at_s": 87.8 if diverged else None,
                             "first_failing_dof": "alpha3_dot" if diverged else None,
                             "rw3_momentum_Nms": {"final": [-24.9, -24.9], "predicted": [-24.9, -24.9]},
                             "peak_dipole_Am2": 1.2e5 * off / 10, "peak_torque_Nm": 0.1 * off / 10,
                             "csv": f"data/simulation_{lev}_{off}pct{suffix}.csv"})
    boundary = {}
    for lev, crit in zip(LEVELS, (None, 30.47, 36.72)):
        outcomes = [(-80.0, "diverged"), (-40.0, "converged"), (0.0, "converged"), (20.0, "converged")]
        if crit is not None:
            outcomes += [(crit - 0.2, "converged"), (crit + 0.2, "diverged" if lev == "reasonable" else
                                                    "unstable_equilibrium"), (80.0, "diverged")]
        else:
            outcomes += [(80.0, "converged")]
        _write_csv(data / f"boundary_{lev}.csv", ["offset_percent", "outcome", "verdict_class", "converged"],
                   [(o, v, "pass" if v == "converged" else "fail", "true" if v == "converged" else "false")
                    for o, v in outcomes])
        boundary[lev] = {"critical_offset_percent": crit, "low_percent": -89.5, "high_percent": 89.5,
                         "critical_bracket_percent": None if crit is None else [crit - 0.2, crit + 0.2],
                         "failure_outcome": None if crit is None else outcomes[5][1],
                         "first_failing_dof": "alpha3_dot" if lev == "reasonable" else None,
                         "unstable_mode_dofs": "alpha1 beta1" if lev == "expensive" else None,
                         "fails_at_low_end": False, "nothing_fails": crit is None,
                         "transitions": [{"at_percent": -60.0, "below": "fail", "above": "pass"}],
                         "prediction": {"stable_intervals_percent": [[-89.5, 36.8 if lev == "expensive" else 89.5]],
                                        "first_unstable_outward_percent": 36.8 if lev == "expensive" else None},
                         "trials": [{"offset_percent": o, "outcome": v} for o, v in outcomes],
                         "unresolved_trials": 0}
    stiffening_runs = []
    for momentum in ("stored", "lumped"):
        for loop in ("open", "closed"):
            t = np.linspace(0, 7200 if loop == "open" else 600, 50)
            name = f"data/stiffening_{momentum}_{loop}.csv"
            _write_csv(out / name, ["time_s", "d_alpha1", "d_beta2"],
                       list(zip(t, 0.01 * np.cos(t / 300), -0.01 * np.exp(-t / 100))))
            stiffening_runs.append({"momentum": momentum, "loop": loop, "csv": name, "outcome": "converged",
                                    "peak_alpha1_rad": 0.01, "peak_beta2_rad": 0.01,
                                    "fastest_open_loop_frequency_rad_s": 4.22 if momentum == "stored" else 0.0607,
                                    "fastest_closed_loop_eigenvalue": [-5.28, 7.43]})
    d = np.geomspace(1, 200, 7)
    k = 3 / (8 * np.pi) * 4e-7 * np.pi * 16250**2
    cols = {f"force_N_tech{tech}_McRc{m}": k * tech**2 * m**2 / d**4 for tech in (1, 3) for m in (10, 30, 100)}
    _write_csv(data / "coil_force_vs_separation.csv", ["separation_m"] + list(cols),
               list(zip(d, *cols.values())))
    ratio = np.geomspace(2.2, 200, 9)
    _write_csv(data / "near_field_error.csv",
               ["separation_over_radius", "separation_m", "axial_force_error", "equatorial_force_error"],
               list(zip(ratio, 0.75 * ratio, 5 / ratio**2, 3.75 / ratio**2)))
    (data / "coil_worked_example.json").write_text(json.dumps(
        {"force_N": 0.01, "McRc_kg_m": 30, "separation_today_m": (k * 900 / 0.01) ** 0.25,
         "separation_3x_m": (9 * k * 900 / 0.01) ** 0.25}))
    comparisons = [dict(zip(("id", "section", "kind", "quantity", "unit", "paper", "paper_text", "provenance",
                             "ours", "rule", "tolerance", "status", "note"), c)) for c in COMPARISONS]
    for c in comparisons:
        p, o = c["paper"], c["ours"]
        c["relative_difference"] = (o - p) / p if isinstance(o, (int, float)) and p else None
    summary = {
        "emff_version": "0.0.0-test",
        "scenario": {"source": "<embedded paper scenario>", "sha256": "0123456789abcdef" * 4},
        "default_cost_level": "reasonable",
        "steps": [{"name": "trim, open-loop spectrum and controllability", "sections": ["trim", "open_loop"],
                   "ok": True, "wall_time_s": 0.012},
                  {"name": "closed-loop runs", "sections": ["runs"], "ok": True, "wall_time_s": 2.5},
                  {"name": "stability boundary", "sections": ["boundary"], "ok": True, "wall_time_s": None}],
        "trim": {"dipole_Am2": 17130.02, "wheel_rate_rad_s": -298.98, "wheel_rate_rpm": -2855.06,
                 "radius_m": 7.5, "spin_rate_rad_s": 8.726646e-4},
        "open_loop": {},
        "designs": {lev: {} for lev in LEVELS},
        "comparisons": comparisons,
        "counts": {"comparisons": len(COMPARISONS), "independent": len(INDEPENDENT),
                   "independent_pass": sum(c[11] == "pass" for c in INDEPENDENT),
                   "independent_differ": sum(c[11] == "differs" for c in INDEPENDENT),
                   "not_computed": sum(c[11] == "not computed" for c in COMPARISONS)},
        "failures": [],
        "partial": False,
        "figures": FIGURES,
        "runs": runs,
        "boundary": boundary,
        "attitude_error": {"alpha1": 0.01, "beta2": -0.01, "r": 0.0},
        "stiffening": {"level": "reasonable", "initial_deviation": {"alpha1": 0.01, "beta2": -0.01},
                       "runs": stiffening_runs},
        "sizing": {"force_N": 0.01, "McRc_kg_m": 30, "separation_today_m": 43.0, "separation_3x_m": 75.0,
                   "technology_A_m_per_kg": 16250.0,
                   "curves": [{"technology_factor": tech, "McRc_kg_m": m, "column": f"force_N_tech{tech}_McRc{m}"}
                              for tech in (1, 3) for m in (10, 30, 100)],
                   "near_field": {"coil_radius_m": 0.75,
                                  "crossings": [{"fraction": f, "axial_separation_over_radius": (5 / f) ** 0.5,
                                                 "equatorial_separation_over_radius": (3.75 / f) ** 0.5}
                                                for f in (0.01, 0.1, 0.5)]}},
    }
    (out / "summary.json").write_text(json.dumps(summary, ensure_ascii=False, indent=1), encoding="utf-8")
    return out


def run_module(out, *extra):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "python"))
    return subprocess.run([sys.executable, "-m", "emff_report", str(out), *extra], capture_output=True,
                          text=True, env=env, timeout=240)


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    out = make_out(tmp_path_factory.mktemp("emff_report"))
    proc = run_module(out, "--jobs", "2")
    assert proc.returncode == 0, proc.stderr
    return out


def test_every_expected_figure_exists_as_png_and_svg(rendered):
    for name in FIGURE_NAMES:
        png = rendered / "figures" / f"{name}.png"
        svg = rendered / "figures" / f"{name}.svg"
        assert png.read_bytes()[:8] == PNG_SIGNATURE, png
        text = svg.read_text(encoding="utf-8")
        assert text.startswith("<?xml") and "<svg" in text, svg
        assert "<dc:date>" not in text, f"{svg}: SVG carries a date"


def test_writes_are_atomic_no_temporary_files_left(rendered):
    leftovers = [p.name for d in (rendered, rendered / "figures") for p in d.iterdir() if p.name.startswith(".")]
    assert leftovers == []


def test_report_md_has_every_comparison_once_and_every_figure(rendered):
    md = (rendered / "report.md").read_text(encoding="utf-8")
    assert md.startswith("# ")
    assert "0.0.0-test" in md and "0123456789abcdef" * 4 in md and "<embedded paper scenario>" in md
    for section in ("## Parameters", "## Trim", "## Open-loop spectrum", "## Controllability", "## LQR designs",
                    "## Closed-loop runs", "## Stability boundary", "## Gyroscopic stiffening", "## Coil sizing"):
        assert section in md, section
    for cid, _section, _kind, quantity, *_ in COMPARISONS:
        assert md.count(f"`{cid}`") == 1, cid
        assert quantity in md, quantity
    for name in FIGURE_NAMES:
        assert re.search(r"!\[[^\]]*\]\(figures/%s\.png\)" % re.escape(name), md), name
    # rows sit in the section summary.json names: the boundary comparison after its heading, before coil sizing
    assert md.index("## Stability boundary") < md.index("`boundary_reasonable`") < md.index("## Coil sizing")
    assert md.index("## Parameters") < md.index("`table2_r0`") < md.index("## Trim")
    # which design lands in the paper's bracket is said plainly
    assert "In the paper's 35-40 % bracket: “expensive” (36.72 %)" in md
    # a '|' inside a note must not break the table
    assert "order of magnitude \\| as in the paper" in md
    assert "Failed steps" not in md and "partial" not in md.lower().split("## steps")[0]


def test_headline_counts_only_independent_comparisons(rendered):
    md = (rendered / "report.md").read_text(encoding="utf-8")
    n_pass = sum(c[11] == "pass" for c in INDEPENDENT)
    n_differ = sum(c[11] == "differs" for c in INDEPENDENT)
    head = md.split("## Steps")[0]
    assert f"**{len(INDEPENDENT)} independent comparisons with the paper: {n_pass} pass, {n_differ} differ, 1 not " \
           f"computed.**" in head
    assert f"A further {len(COMPARISONS) - len(INDEPENDENT)} rows" in head
    # every row shows its kind
    rows = {line.split("`")[1]: line for line in md.splitlines() if line.startswith("| ") and "`" in line}
    assert "| input echo |" in rows["table2_r0"]
    assert "| identity |" in rows["eq49_dipole"]
    assert "| own bar |" in rows["riccati_residual_reasonable"]
    assert "| independent |" in rows["eq73_unstable"]


def test_report_html_is_self_contained(rendered):
    page = (rendered / "report.html").read_text(encoding="utf-8")
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    # no reference to anything outside the file: no http(s) in attributes or CSS, no external scripts/styles
    assert not re.search(r"""(?i)(src|href)\s*=\s*["']?\s*(https?:)?//""", page)
    assert not re.search(r"(?i)url\(", page)
    assert not re.search(r"(?i)<(link|script|iframe|object|embed)\b", page)
    for m in re.finditer(r"(?i)https?://\S+", page):
        before = page[:m.start()]
        assert before.rfind("<") < before.rfind(">"), f"http reference inside a tag: {m.group(0)}"
    assert EXTERNAL_URL in page  # shown as text
    srcs = re.findall(r'<img [^>]*src="([^"]+)"', page)
    assert len(srcs) == len(FIGURE_NAMES)
    for src in srcs:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == PNG_SIGNATURE
    for cid, *_ in COMPARISONS:
        assert page.count(f"<code>{cid}</code>") == 1, cid


def test_output_is_deterministic_and_the_same_from_one_process_as_from_several(rendered, tmp_path):
    # The fixture drew the figures in parallel processes (one per core, at least two: --jobs 2 there); this draws
    # them all in one process.
    first = {p.name: p.read_bytes() for p in (rendered / "figures").iterdir()}
    first["report.md"] = (rendered / "report.md").read_bytes()
    out = make_out(tmp_path)
    assert run_module(out, "--jobs", "1").returncode == 0
    for name, data in first.items():
        path = out / ("figures" if name != "report.md" else "") / name
        assert path.read_bytes() == data, f"{name} differs between two renderings"


@pytest.mark.parametrize("jobs", ["0", "-1", "two"])
def test_a_number_of_processes_below_one_is_refused(tmp_path, jobs):
    proc = run_module(make_out(tmp_path), "--jobs", jobs)
    assert proc.returncode == 2 and "--jobs" in proc.stderr, proc.stderr


def test_missing_input_file_exits_2_and_names_it(tmp_path):
    out = make_out(tmp_path)
    missing = out / "data" / "closed_loop_eigenvalues.csv"
    missing.unlink()
    proc = run_module(out)
    assert proc.returncode == 2
    assert str(missing) in proc.stderr
    assert not (out / "report.md").exists() and not (out / "figures").exists(), "nothing written on bad input"


def test_missing_summary_exits_2(tmp_path):
    out = make_out(tmp_path)
    (out / "summary.json").unlink()
    proc = run_module(out)
    assert proc.returncode == 2
    assert str(out / "summary.json") in proc.stderr


def test_missing_run_csv_exits_2(tmp_path):
    out = make_out(tmp_path)
    missing = out / "data" / "simulation_reasonable_35pct.csv"
    missing.unlink()
    proc = run_module(out)
    assert proc.returncode == 2 and str(missing) in proc.stderr


def test_malformed_summary_exits_2(tmp_path):
    out = make_out(tmp_path)
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    del summary["comparisons"]
    (out / "summary.json").write_text(json.dumps(summary), encoding="utf-8")
    proc = run_module(out)
    assert proc.returncode == 2 and "comparisons" in proc.stderr


def test_partial_report_marks_failed_steps(tmp_path):
    out = make_out(tmp_path)
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    summary["partial"] = True
    summary["failures"] = [{"step": "stability boundary", "cost_level": "cheap", "offset_percent": 51.5,
                            "start": None, "cause": "CVODE: CV_TOO_MUCH_WORK at t = 1234 s"}]
    summary["steps"][2]["ok"] = False
    (out / "summary.json").write_text(json.dumps(summary), encoding="utf-8")
    proc = run_module(out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""
    md = (out / "report.md").read_text(encoding="utf-8")
    head = md.split("## Steps")[0]
    assert "## Failed steps" in head and "**This report is partial: 1 part(s) failed.**" in head
    assert "| `stability boundary` | cheap | — | 51.5 % | CVODE: CV_TOO_MUCH_WORK at t = 1234 s |" in head
    boundary = md.split("## Stability boundary")[1].split("## Gyroscopic stiffening")[0]
    assert "**Failed (“cheap”, 51.5 %):** CVODE: CV_TOO_MUCH_WORK" in boundary
    assert "| `stability boundary` | **failed** |" in md


@pytest.mark.parametrize("change, where", [
    (lambda s: s["figures"].append({"name": "fig99", "section": "runs", "kind": "hologram", "caption": ""}),
     f"figures/{len(FIGURES)}/kind"),
    (lambda s: s["comparisons"][0].update(kind="guess"), "comparisons/0/kind"),
    (lambda s: s["comparisons"][0].update(section="Open-loop spectrum"), "comparisons/0/section"),
    (lambda s: s["figures"][2].pop("csv"), "figures/2"),
    (lambda s: s["runs"][0].update(csv="../../etc/passwd"), "runs/0/csv"),
    (lambda s: s.pop("counts"), "(top level)"),
])
def test_summary_that_breaks_the_schema_exits_2_naming_the_place(tmp_path, change, where):
    """No fallback guesses what a field meant: a summary.json that does not follow summary.schema.json is refused."""
    out = make_out(tmp_path)
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    change(summary)
    (out / "summary.json").write_text(json.dumps(summary), encoding="utf-8")
    proc = run_module(out)
    assert proc.returncode == 2, proc.stderr
    assert "summary.schema.json" in proc.stderr and f"  {where}:" in proc.stderr, proc.stderr
    assert not (out / "report.md").exists()


def test_inline_markdown_to_html():
    assert inline_html("a <b> & `c<d>`") == "a &lt;b&gt; &amp; <code>c&lt;d&gt;</code>"
    assert inline_html("[doc](../../docs/x.md)") == '<a href="../../docs/x.md">doc</a>'
    assert inline_html("[site](https://example.org/a)") == "site (https://example.org/a)"
    assert inline_html("**b** and *i*") == "<strong>b</strong> and <em>i</em>"
