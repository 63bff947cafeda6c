"""The CLI as a careless user and as an attacker would run it (docs/reliability.md lists each attack, what
emff does, and the test here that holds it).

Every expectation is a property a user can check without emff's numbers: an exit code of the documented class, a file
that must or must not exist, a message that names the file, line, key and range, a digest that matches the bytes.
"""
import hashlib
import json
import os
import pathlib
import re
import resource
import shutil
import signal
import subprocess
import time

import pytest

EXE = os.environ.get("EMFF_EXE", "emff")
ROOT = pathlib.Path(os.environ.get("EMFF_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
PAPER = (ROOT / "scenarios" / "paper.toml").read_text()
FORMATION = (ROOT / "scenarios" / "formation_three.toml").read_text()
BAD_INPUT, NUMERICAL, ENVIRONMENT, PARTIAL, INTERRUPTED = 2, 3, 4, 5, 130
# A reproduce run that does almost no work: every run stops at its first output for want of steps (a partial report).
FAST = ["--max-steps", "30", "--horizon", "100", "--quiet"]


def run(*args, cwd=None, timeout=300, **kw):
    return subprocess.run([EXE, *map(str, args)], capture_output=True, text=True, timeout=timeout, cwd=cwd, **kw)


def scenario(tmp_path, old, new, text=PAPER, name="s.toml"):
    assert old in text, old
    path = tmp_path / name
    path.write_text(text.replace(old, new, 1))
    return path


def tree(path):
    """Every path under `path`, relative, with file contents: a snapshot to compare before and after."""
    out = {}
    for p in sorted(pathlib.Path(path).rglob("*")):
        out[str(p.relative_to(path))] = p.read_bytes() if p.is_file() and not p.is_symlink() else None
    return out


# --- 1. Silent wrong answers: the output grid ------------------------------------------------------------------------

def test_an_output_grid_beyond_the_limit_is_refused_up_front(tmp_path):
    # Before: the number of outputs overflowed a long, the run stopped near 600 s and exited 0.
    s = scenario(tmp_path, "horizon_s = 36000.0", "horizon_s = 1e8")
    s.write_text(s.read_text().replace("output_interval_s = 20.0", "output_interval_s = 1e-3"))
    started = time.monotonic()
    for command in (["simulate", "--offset", "10"], ["boundary"], ["reproduce", "--no-render", "--out", tmp_path / "r"]):
        r = run(*command, "--scenario", s, cwd=tmp_path)
        assert r.returncode == BAD_INPUT, (command, r.stderr)
        assert "at most 100000" in r.stderr and "output_interval_s" in r.stderr, r.stderr
    assert time.monotonic() - started < 20, "refused before any allocation or integration"
    assert not (tmp_path / "r").exists()


@pytest.mark.parametrize("args", [["simulate", "--offset", "10", "--horizon", "1e21"], ["boundary", "--horizon", "1e21"],
                                  ["reproduce", "--horizon", "1e21"]])
def test_a_horizon_outside_its_range_is_refused(tmp_path, args):
    r = run(*args, cwd=tmp_path)
    assert r.returncode == BAD_INPUT and "--horizon" in r.stderr, r.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_tiny_output_interval_is_refused_at_load_with_its_line(tmp_path):
    s = scenario(tmp_path, "output_interval_s = 20.0", "output_interval_s = 1e-20")
    r = run("simulate", "--scenario", s, "--offset", "10", cwd=tmp_path)
    assert r.returncode == BAD_INPUT
    line = 1 + PAPER[:PAPER.index("output_interval_s = 20.0")].count("\n")
    assert f"{s}:{line}: simulation.output_interval_s:" in r.stderr and "[0.001, 1" in r.stderr, r.stderr


# --- 2. Data loss: --out ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", ["user_folder", "file", "cwd", "symlink", "symlink_to_report"])
def test_out_never_replaces_what_emff_did_not_make(tmp_path, kind):
    work = tmp_path / "work"
    work.mkdir()
    (work / "thesis.tex").write_text("\\chapter{Results}\n")
    (work / "notes").mkdir()
    (work / "notes" / "n.txt").write_text("mine")
    target = {"user_folder": work, "file": work / "thesis.tex", "cwd": pathlib.Path(".")}.get(kind)
    if kind == "symlink":
        (tmp_path / "link").symlink_to(work, target_is_directory=True)
        target = tmp_path / "link"
    if kind == "symlink_to_report":  # even a link to a folder emff made: the link is not emff's
        report = tmp_path / "report"
        assert run("reproduce", "--out", report, "--no-render", *FAST).returncode == PARTIAL
        (tmp_path / "link").symlink_to(report, target_is_directory=True)
        target = tmp_path / "link"
    before, around = tree(work), sorted(p.name for p in tmp_path.iterdir())
    r = run("reproduce", "--out", target, "--no-render", *FAST, cwd=work)
    assert r.returncode == BAD_INPUT, r.stderr
    assert f"--out {target}:" in r.stderr and "emff only replaces a folder it made itself" in r.stderr, r.stderr
    assert tree(work) == before, "nothing in the user's folder changed"
    assert sorted(p.name for p in tmp_path.iterdir()) == around, "nothing left beside it either"


def test_a_folder_emff_made_is_replaced_whole_and_stale_staging_removed(tmp_path):
    out = tmp_path / "report"
    assert run("reproduce", "--out", out, "--no-render", *FAST).returncode == PARTIAL
    assert (out / ".emff-report").is_file()
    first = json.loads((out / "summary.json").read_text())
    (out / "data" / "leftover.csv").write_text("from an older emff")
    # Staging folders of killed runs (their pids are gone), one of a live process, and one emff did not make.
    dead = subprocess.Popen(["true"])
    dead.wait()
    stale = tmp_path / f".report.tmp-{dead.pid}"
    stale.mkdir()
    (stale / ".emff-report").write_text("emff report folder\n")
    (stale / "data").mkdir()
    (stale / "data" / "big.csv").write_text("x" * 10000)
    live = tmp_path / f".report.tmp-{os.getpid()}"
    live.mkdir()
    (live / ".emff-report").write_text("emff report folder\n")
    foreign = tmp_path / f".report.tmp-{dead.pid + 1000000}"
    foreign.mkdir()
    (foreign / "mine.txt").write_text("not emff's")

    r = run("reproduce", "--out", out, "--no-render", *FAST)
    assert r.returncode == PARTIAL, r.stderr
    assert not (out / "data" / "leftover.csv").exists(), "the new report replaces the old one whole"
    assert json.loads((out / "summary.json").read_text())["scenario"] == first["scenario"]
    assert not stale.exists(), "a dead run's marked staging folder is removed"
    assert live.exists() and foreign.exists() and (foreign / "mine.txt").read_text() == "not emff's"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([out.name, live.name, foreign.name])


def test_an_empty_folder_may_be_used_and_gets_the_marker(tmp_path):
    out = tmp_path / "empty"
    out.mkdir()
    assert run("reproduce", "--out", out, "--no-render", *FAST).returncode == PARTIAL
    assert (out / ".emff-report").is_file() and (out / "summary.json").is_file()


# --- 3. Path traversal and corrupt CSVs: names -----------------------------------------------------------------------

@pytest.mark.parametrize("name", ["x/../../../ESCAPED", "a,b", "a\\nb", "..", "", "x" * 33, "naïve", "a b"])
def test_cost_level_names_are_checked_at_load(tmp_path, name):
    s = scenario(tmp_path, "\ncheap = 0.01", f'\n"{name}" = 0.01')
    s.write_text(s.read_text().replace('default_cost_level = "reasonable"', 'default_cost_level = "reasonable"'))
    line = 1 + PAPER[:PAPER.index("\ncheap = 0.01") + 1].count("\n")
    for command in (["simulate", "--offset", "10", "--out", tmp_path / "o"], ["reproduce", "--out", tmp_path / "r"],
                    ["analyze"], ["design"]):
        r = run(*command, "--scenario", s, cwd=tmp_path)
        assert r.returncode == BAD_INPUT, (command, r.stderr)
        assert f"{s}:{line}: lqr.cost_levels." in r.stderr and "A-Z a-z 0-9 _ -" in r.stderr, r.stderr
        assert "\n" not in r.stderr.rstrip("\n"), "a newline in a name is shown escaped, on one line"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]
    assert not list(tmp_path.parent.parent.glob("**/ESCAPED*"))


@pytest.mark.parametrize("old, new, key", [
    ('name = "formation_three"', 'name = "../../ESCAPED"', "formation.name"),
    ('name = "alpha"', 'name = "al,pha"', "spacecraft[1].name"),
    ('name = "beta"', 'name = "be\\nta"', "spacecraft[2].name"),
])
def test_formation_and_craft_names_are_checked_at_load(tmp_path, old, new, key):
    s = scenario(tmp_path, old, new, text=FORMATION, name="f.toml")
    r = run("simulate", "--scenario", s, "--out", tmp_path / "o", cwd=tmp_path)
    assert r.returncode == BAD_INPUT, r.stderr
    assert f": {key}:" in r.stderr and "A-Z a-z 0-9 _ -" in r.stderr, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.toml"]


# --- 4. Shell injection; 8. a hard run still finishes its report -----------------------------------------------------

def test_the_renderer_sees_no_shell_and_a_partial_report_is_complete_but_marked(tmp_path):
    name = "r'$(id>PWNED)'`touch PWNED2`;touch PWNED3"
    r = run("reproduce", "--out", name, *FAST, cwd=tmp_path, timeout=600)
    assert r.returncode == PARTIAL, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == [name], "no command ran, no file appeared beside the report"
    out = tmp_path / name
    for f in ("report.md", "report.html", "summary.json", ".emff-report"):
        assert (out / f).is_file(), f
    s = json.loads((out / "summary.json").read_text())
    assert s["partial"] is True and s["failures"]
    for f in s["failures"]:
        assert f["cause"] and f["step"]
    runs = [f for f in s["failures"] if f["step"] == "closed-loop runs"]
    assert {(f["cost_level"], f["offset_percent"], f["start"]) for f in runs} == \
        {(lvl, off, start) for lvl in ("cheap", "reasonable", "expensive") for off in (10.0, 35.0, 40.0)
         for start in ("radial", "attitude")}
    assert all("max_steps_per_output" in f["cause"] and "--max-steps" in f["cause"] for f in runs)
    assert not any("IntegratorOptions" in f["cause"] for f in s["failures"]), "advice names the user's options"
    boundary = [f for f in s["failures"] if f["step"] == "stability boundary"]
    assert {f["cost_level"] for f in boundary} == {"cheap", "reasonable", "expensive"}
    assert all(f["offset_percent"] is not None for f in boundary)
    # The rows those parts would have given are "not computed", and counted apart from pass and differ.
    rows = {c["id"]: c for c in s["comparisons"]}
    assert rows["run10_converges"]["status"] == "not computed"
    assert rows["boundary_reasonable"]["status"] == "not computed"
    assert rows["eq73_unstable"]["status"] == "pass", "the rest stays complete"
    md = (out / "report.md").read_text()
    assert "## Failed steps" in md.split("## Steps")[0] and "This report is partial" in md
    assert "**Failed (“cheap”, radial, 10 %):**" in md


def test_a_report_whose_designs_all_fail_still_accounts_for_every_row(tmp_path):
    # Q = 0: no stabilizing Riccati solution exists (the spin's imaginary-axis modes are unobservable), for every
    # level. The steps that need a design are marked "not run", and every row they owe is "not computed".
    zero_q = "state_weights = [" + ", ".join(["0.0"] * 18) + "]"
    text = re.sub(r"state_weights = \[[^\]]*\]", zero_q, PAPER, count=1)
    s = tmp_path / "q0.toml"
    s.write_text(text)
    r = run("reproduce", "--scenario", s, "--out", tmp_path / "rep", *FAST, cwd=tmp_path, timeout=600)
    assert r.returncode == PARTIAL, r.stderr
    summary = json.loads((tmp_path / "rep" / "summary.json").read_text())
    steps = {st["name"]: st for st in summary["steps"]}
    for name in ("closed-loop runs", "saturation", "gyroscopic stiffening", "stability boundary"):
        assert steps[name]["ok"] is False and steps[name]["ran"] is False, name
    failed_steps = {f["step"] for f in summary["failures"]}
    assert {"LQR designs", "closed-loop runs", "gyroscopic stiffening", "stability boundary"} <= failed_steps
    rows = {c["id"]: c for c in summary["comparisons"]}
    levels = ("cheap", "reasonable", "expensive")
    owed = [f"{stem}_{lvl}" for stem in ("closed_loop_stable", "riccati_residual", "sec5_verdicts", "boundary")
            for lvl in levels] + ["run10_converges", "run10_peak_dipole", "run10_peak_torque", "run35_converges",
                                  "run40_diverges", "run40_failing_dof", "n_craft_run10", "run10_on_paper_hardware"]
    for row in owed:
        assert rows[row]["status"] == "not computed" and rows[row]["note"], row
    assert not any("emff defect" in (c["note"] or "") for c in summary["comparisons"])
    assert rows["n_craft_eq73"]["status"] == "pass", "the N-craft spectrum needs no design"
    assert "fig05_closed_loop_poles" not in {f["name"] for f in summary["figures"]}
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "| `closed-loop runs` | **not run** |" in md
    assert 'not run: it needs at least one design, and every level\'s design failed (step "LQR designs")' in md
    assert 'not run: it needs the "reasonable" design, which failed (step "LQR designs")' in md


def test_an_array_the_papers_coils_cannot_hold_says_so_in_its_saturation_section(tmp_path):
    # The trim dipole grows as r0^(5/2) (Eq. 49): 1.71e4 A·m² at 7.5 m, 2.0e5 at 20 m, beyond the paper's coils
    # (600 turns × 100 A × π (0.75 m)² = 1.06e5 A·m²). The other sections are unaffected.
    r = run("reproduce", "--set", "array.radius_m=20", "--out", tmp_path / "rep", "--no-render", *FAST)
    assert r.returncode == PARTIAL, r.stderr
    s = json.loads((tmp_path / "rep" / "summary.json").read_text())
    failure = next(f for f in s["failures"] if f["step"] == "saturation")
    assert "cannot be flown on the paper's hardware" in failure["cause"] and "1.06e+05" in failure["cause"]
    row = next(c for c in s["comparisons"] if c["id"] == "run10_on_paper_hardware")
    assert row["status"] == "not computed" and row["note"] == failure["cause"]
    assert s["saturation"]["runs"] == []


def test_cost_level_names_that_look_like_numbers_are_refused_and_others_render(tmp_path):
    for name in ("1", "1e3", "-x", "_x"):
        s = scenario(tmp_path, "\ncheap = 0.01", f'\n"{name}" = 0.01')
        r = run("design", "--scenario", s)
        assert r.returncode == BAD_INPUT and "starting with a letter" in r.stderr, (name, r.stderr)
    # Names a CSV reader could still take for a value ("nan", "yes", "true") stay names in the report.
    s = scenario(tmp_path, "\ncheap = 0.01\nreasonable = 1.0\nexpensive = 100.0",
                 "\nnan = 0.01\nreasonable = 1.0\nyes = 100.0")
    r = run("reproduce", "--scenario", s, "--out", tmp_path / "rep", *FAST, cwd=tmp_path, timeout=600)
    assert r.returncode == PARTIAL, r.stderr
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "| nan |" in md and "| yes |" in md, "the closed-loop table lists each level by its name"


def test_too_many_cost_levels_or_offsets_and_colliding_offsets_are_refused(tmp_path):
    levels = "".join(f"\nlevel{i} = {1 + i}.0" for i in range(17))
    s = scenario(tmp_path, "\ncheap = 0.01", "\ncheap = 0.01" + levels)
    r = run("design", "--scenario", s)
    assert r.returncode == BAD_INPUT and "lqr.cost_levels" in r.stderr and "at most 16" in r.stderr, r.stderr
    many = "offsets_percent = [" + ", ".join(str(1.0 + i) for i in range(17)) + "]"
    s = scenario(tmp_path, "offsets_percent = [10.0, 35.0, 40.0]", many)
    r = run("design", "--scenario", s)
    assert r.returncode == BAD_INPUT and "simulation.offsets_percent" in r.stderr and "1 to 16" in r.stderr, r.stderr
    s = scenario(tmp_path, "offsets_percent = [10.0, 35.0, 40.0]", "offsets_percent = [10.0, 10.0000001, 40.0]")
    r = run("reproduce", "--scenario", s, "--out", tmp_path / "rep", "--no-render", *FAST)
    assert r.returncode == BAD_INPUT and "given twice" in r.stderr, r.stderr
    assert not (tmp_path / "rep").exists()


def test_a_report_too_big_for_its_output_budget_is_refused_before_any_work(tmp_path):
    levels = "".join(f"\nlevel{i} = {1 + i}.0" for i in range(13))
    s = scenario(tmp_path, "\ncheap = 0.01", "\ncheap = 0.01" + levels)
    s.write_text(s.read_text().replace("offsets_percent = [10.0, 35.0, 40.0]",
                                       "offsets_percent = [" + ", ".join(str(5.0 * i) for i in range(1, 17)) + "]"))
    start = time.monotonic()
    r = run("reproduce", "--scenario", s, "--out", tmp_path / "rep", "--horizon", "1e6", "--no-render")
    assert r.returncode == BAD_INPUT, r.stderr
    assert "the limit is 2000000 rows" in r.stderr and "512 runs" in r.stderr, r.stderr
    assert time.monotonic() - start < 5 and not (tmp_path / "rep").exists()


def test_the_renderer_imports_nothing_from_the_working_directory_or_the_environment(tmp_path):
    # A module planted where a careless interpreter would look: the working directory, PYTHONPATH, PYTHONSTARTUP.
    plant = "import pathlib; pathlib.Path({!r}).write_text('ran')\n"
    for module in ("numpy.py", "matplotlib.py", "sitecustomize.py", "emff_report.py"):
        (tmp_path / module).write_text(plant.format(str(tmp_path / ("PWNED_" + module))))
    env = dict(os.environ, PYTHONPATH=str(tmp_path), PYTHONSTARTUP=str(tmp_path / "numpy.py"))
    r = run("reproduce", "--out", tmp_path / "rep", *FAST, cwd=tmp_path, timeout=600, env=env)
    assert r.returncode == PARTIAL, r.stderr
    assert not list(tmp_path.glob("PWNED_*")), "no planted module ran"
    assert (tmp_path / "rep" / "report.html").is_file()


# --- 5. Exit codes ---------------------------------------------------------------------------------------------------

def no_bigger_files(limit):
    def set_limit():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # write() then fails with EFBIG, as on a full disk
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return set_limit


@pytest.mark.parametrize("args", [["simulate", "--offset", "10", "--horizon", "600", "--out", "sim"],
                                  ["reproduce", "--no-render", "--out", "rep", *FAST]])
def test_a_full_disk_is_an_io_error_and_leaves_no_partial_file(tmp_path, args):
    r = subprocess.run([EXE, *args], capture_output=True, text=True, timeout=300, cwd=tmp_path,
                       preexec_fn=no_bigger_files(20000))
    assert r.returncode == ENVIRONMENT, r.stderr
    assert "File too large" in r.stderr and "cannot write" in r.stderr
    leftovers = [p for p in tmp_path.rglob("*") if p.is_file()]
    assert leftovers == [], leftovers
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "no staging folder left"


@pytest.mark.parametrize("out", ["/proc/emff-cannot-be-here", "/sys/emff-cannot-be-here"])
def test_an_unwritable_place_is_an_io_error(tmp_path, out):
    for args in (["simulate", "--offset", "10", "--horizon", "60", "--out", out], ["reproduce", "--out", out, *FAST]):
        r = run(*args, cwd=tmp_path)
        assert r.returncode == ENVIRONMENT, (args, r.stderr)
        assert "I/O or environment error" in r.stderr


def test_a_missing_renderer_is_an_environment_error_before_any_work(tmp_path):
    lonely = tmp_path / "bin" / "emff"
    lonely.parent.mkdir()
    shutil.copy2(EXE, lonely)  # no ../share/emff/python beside it
    started = time.monotonic()
    r = subprocess.run([str(lonely), "reproduce", "--out", "rep"], capture_output=True, text=True, timeout=60,
                       cwd=tmp_path)
    assert r.returncode == ENVIRONMENT, r.stderr
    assert str(tmp_path / "share" / "emff" / "python") in r.stderr and "--no-render" in r.stderr
    assert time.monotonic() - started < 10 and not (tmp_path / "rep").exists()


def test_a_failing_renderer_is_an_environment_error_and_swaps_nothing_in(tmp_path):
    # Before: a variant exited 0 and swapped in a report folder without a report.
    prefix = tmp_path / "prefix"
    (prefix / "bin").mkdir(parents=True)
    shutil.copy2(EXE, prefix / "bin" / "emff")
    package = prefix / "share" / "emff" / "python" / "emff_report"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "__main__.py").write_text("import sys\nsys.exit('emff_report: broken on purpose')\n")
    out = tmp_path / "report"
    assert run("reproduce", "--out", out, "--no-render", *FAST).returncode == PARTIAL
    before = tree(out)
    r = subprocess.run([str(prefix / "bin" / "emff"), "reproduce", "--out", str(out), *FAST], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == ENVIRONMENT, r.stderr
    assert "broken on purpose" in r.stderr and "report renderer" in r.stderr
    assert tree(out) == before, "the previous report is still there, unchanged"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["prefix", "report"]


def test_a_run_the_solver_cannot_finish_is_a_numerical_failure(tmp_path):
    s = scenario(tmp_path, "max_steps_per_output = 100000", "max_steps_per_output = 30")
    r = run("simulate", "--scenario", s, "--offset", "10", "--out", tmp_path / "o", cwd=tmp_path)
    assert r.returncode == NUMERICAL, r.stderr
    assert "numerical failure" in r.stderr and "max_steps_per_output" in r.stderr


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_reproduce_exits_130_and_keeps_the_old_report(tmp_path, sig):
    out = tmp_path / "report"
    assert run("reproduce", "--out", out, "--no-render", *FAST).returncode == PARTIAL
    before = tree(out)
    p = subprocess.Popen([EXE, "reproduce", "--out", str(out), "--quiet"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    time.sleep(3.0)  # inside the closed-loop runs
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    assert p.returncode == INTERRUPTED, err
    assert "interrupted" in err
    assert tree(out) == before, "the old report is untouched"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["report"], "the staging folder was removed"


def test_an_interrupted_simulate_exits_130_and_writes_nothing(tmp_path):
    # The three-craft formation over 1e6 s takes about a minute: long enough to be interrupted mid-run.
    s = scenario(tmp_path, "horizon_s = 62832.0", "horizon_s = 1e6", text=FORMATION, name="f.toml")
    p = subprocess.Popen([EXE, "simulate", "--scenario", str(s), "--out", "sim"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    time.sleep(1.5)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == INTERRUPTED, err
    assert [x.name for x in tmp_path.rglob("*") if x.is_file()] == ["f.toml"]


# --- 6. Garbage refused at load, with file, line, key and range ------------------------------------------------------

@pytest.mark.parametrize("old, new, key", [
    ("body_mass_kg = 600.0", "body_mass_kg = 1e300", "spacecraft.body_mass_kg"),
    ("body_mass_kg = 600.0", "body_mass_kg = 1e-300", "spacecraft.body_mass_kg"),
    ("spin_period_s = 7200.0", "spin_period_s = 1e300", "array.spin_period_s"),
    ("spin_period_s = 7200.0", "spin_period_s = 1e-300", "array.spin_period_s"),
    ("spin_period_s = 7200.0", "spin_rate_rad_s = 1e-300", "array.spin_rate_rad_s"),
    ("radius_m = 7.5", "radius_m = 1e300", "array.radius_m"),
    ("radius_m = 7.5", "radius_m = 5e-324", "array.radius_m"),
    ("body_inertia_kg_m2 = [7.0, 7.0, 10.0]", "body_inertia_kg_m2 = [1e308, 1e308, 1e308]",
     "spacecraft.body_inertia_kg_m2"),
    ("wheel_inertia_kg_m2 = [0.08, 0.08, 0.1]", "wheel_inertia_kg_m2 = [0.08, 0.08, 1e300]",
     "spacecraft.wheel_inertia_kg_m2"),
    ("wheel_mass_kg = 8.9", "wheel_mass_kg = 1e300", "spacecraft.wheel_mass_kg"),
    ("state_weights = [5.0,", "state_weights = [1.7e308,", "lqr.state_weights"),
    ("input_weights = [1e-10,", "input_weights = [1e-320,", "lqr.input_weights"),
    ("horizon_s = 36000.0", "horizon_s = 1e21", "simulation.horizon_s"),
    ("offsets_percent = [10.0, 35.0, 40.0]", "offsets_percent = [10.0, 35.0, 300.0]", "simulation.offsets_percent"),
    ("offsets_percent = [10.0, 35.0, 40.0]", "offsets_percent = [10.0, 35.0, -95.0]", "simulation.offsets_percent"),
])
def test_non_physical_numbers_are_refused_at_load(tmp_path, old, new, key):
    s = scenario(tmp_path, old, new)
    line = 1 + PAPER[:PAPER.index(old)].count("\n")
    for command in (["analyze"], ["design"], ["simulate", "--offset", "10", "--out", "o"]):
        r = run(*command, "--scenario", s, cwd=tmp_path)
        assert r.returncode == BAD_INPUT, (command, r.stderr)
        assert re.search(rf"{re.escape(str(s))}:{line}: {re.escape(key)}: .*\(allowed: .*\d", r.stderr), r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


@pytest.mark.parametrize("old, new, key", [
    ("mass_kg = 600.0", "mass_kg = 1e300", "spacecraft[1].mass_kg"),
    ("position_m = [-14.9, 0.0, 0.0]", "position_m = [-1e300, 0.0, 0.0]", "spacecraft[1].position_m"),
    ("dipole_Am2 = [2.2e4, 0.0, 0.0]", "dipole_Am2 = [1e200, 0.0, 0.0]", "spacecraft[1].dipole_Am2"),
    ("wheel_rate_rad_s = [0.0, 0.0, -30.0]", "wheel_rate_rad_s = [0.0, 0.0, -1e30]", "spacecraft[1].wheel_rate_rad_s"),
    ("horizon_s = 62832.0", "horizon_s = 1e300", "simulation.horizon_s"),
])
def test_non_physical_formation_numbers_are_refused_at_load(tmp_path, old, new, key):
    s = scenario(tmp_path, old, new, text=FORMATION, name="f.toml")
    line = 1 + FORMATION[:FORMATION.index(old)].count("\n")
    r = run("simulate", "--scenario", s, "--out", "o", cwd=tmp_path)
    assert r.returncode == BAD_INPUT, r.stderr
    assert f"{s}:{line}: {key}:" in r.stderr and re.search(r"\(allowed: .*in \[-?\d", r.stderr), r.stderr


@pytest.mark.parametrize("args", [
    ["simulate", "--offset", "nan"], ["simulate", "--horizon", "nan"], ["simulate", "--rtol", "nan"],
    ["simulate", "--initial", "alpha1=nan"], ["simulate", "--perturbation", "nan"], ["boundary", "--precision", "nan"],
    ["boundary", "--low", "nan"], ["reproduce", "--horizon", "nan"], ["reproduce", "--precision", "nan"],
    ["reproduce", "--max-wall-time", "nan"], ["simulate", "--offset", "inf"], ["simulate", "--scenario", ""],
    ["analyze", "--scenario", ""], ["reproduce", "--scenario", ""],
])
def test_non_finite_options_and_an_empty_scenario_path_are_refused(tmp_path, args):
    r = run(*args, cwd=tmp_path)
    assert r.returncode == BAD_INPUT, r.stderr
    assert list(tmp_path.iterdir()) == []


def test_scenario_files_that_are_not_small_regular_files_are_refused(tmp_path):
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * (1 << 20) + "\n")
    for path, why in ((tmp_path, "is a directory"), ("/dev/zero", "is a device"), (fifo, "is a FIFO"),
                      (big, "bytes long"), (tmp_path / "absent.toml", "cannot open")):
        started = time.monotonic()
        r = run("analyze", "--scenario", path, timeout=30)
        assert r.returncode == BAD_INPUT, (path, r.stderr)
        assert why in r.stderr and "at most 1048576 bytes" in r.stderr, r.stderr
        assert len(r.stderr) < 1000, "the file is never echoed back"
        assert time.monotonic() - started < 5


def test_a_syntax_error_in_a_huge_line_is_not_echoed_back(tmp_path):
    s = tmp_path / "s.toml"
    s.write_text("[array]\nradius_m = 7.5 " + "@" * 500000 + "\n")
    r = run("analyze", "--scenario", s)
    assert r.returncode == BAD_INPUT and f"{s}:2: (syntax)" in r.stderr and len(r.stderr) < 1000, r.stderr[:300]


# --- 7. Outputs committed together -----------------------------------------------------------------------------------

def test_simulate_writes_its_summary_last_with_a_manifest_of_the_csv(tmp_path):
    r = run("simulate", "--offset", "10", "--horizon", "600", "--out", "o", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "o" / "simulation_reasonable_10pct_summary.json").read_text())
    entry = summary["manifest"]["csv"]
    data = (tmp_path / "o" / entry["file"]).read_bytes()
    assert entry["bytes"] == len(data) and entry["sha256"] == hashlib.sha256(data).hexdigest()


def test_a_formation_summary_has_a_manifest_of_both_csvs(tmp_path):
    s = scenario(tmp_path, "horizon_s = 62832.0", "horizon_s = 600.0", text=FORMATION, name="f.toml")
    r = run("simulate", "--scenario", s, "--out", "o", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "o" / "formation_three_summary.json").read_text())
    for key in ("states_csv", "invariants_csv"):
        entry = summary["manifest"][key]
        data = (tmp_path / "o" / entry["file"]).read_bytes()
        assert entry["bytes"] == len(data) and entry["sha256"] == hashlib.sha256(data).hexdigest()
