"""`emff design` as a user runs it: the paper's three cost levels (Sec. IV.C-D).

Bars from the issue/paper: relative Riccati residual <= 1e-10, all closed-loop eigenvalues in the open left half
plane (Fig. 5), K of size 12x18.
"""
import json
import os
import subprocess

import pytest

EXE = os.environ.get("EMFF_EXE", "emff")


def run(*args):
    return subprocess.run([EXE, *args], capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("level", ["cheap", "reasonable", "expensive"])
def test_each_cost_level_is_stable_with_small_residual(level):
    result = run("design", "--cost", level, "--json")
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["cost_level"] == level
    assert len(out["K"]) == 12 and all(len(row) == 18 for row in out["K"])
    assert out["riccati_relative_residual"] <= 1e-10
    eig = out["closed_loop_eigenvalues"]
    assert len(eig) == 18 and max(re for re, _ in eig) < 0


def test_default_level_is_reasonable_and_text_report_reads():
    out = json.loads(run("design", "--json").stdout)
    assert out["cost_level"] == "reasonable"
    text = run("design").stdout
    assert "relative residual" in text and "stable: yes" in text


def test_unknown_level_is_bad_input():
    result = run("design", "--cost", "free")
    assert result.returncode == 2
    assert "cheap" in result.stderr and "expensive" in result.stderr


@pytest.mark.parametrize("level", ["cheap", "reasonable", "expensive"])
def test_json_weights_are_the_diagonals_of_table3_and_table4(level):
    """Issue 11: Q_diagonal and R_diagonal used to be the first column (a strided diagonal read as contiguous).
    The expected values are the paper's Tables 3 and 4 as scenarios/paper.toml writes them, times the level's
    factor on R."""
    import pathlib
    import tomllib

    root = pathlib.Path(os.environ.get("EMFF_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
    lqr = tomllib.loads((root / "scenarios" / "paper.toml").read_text())["lqr"]
    out = json.loads(run("design", "--cost", level, "--json").stdout)
    assert out["Q_diagonal"] == lqr["state_weights"]
    factor = lqr["cost_levels"][level]
    assert out["R_diagonal"] == pytest.approx([w * factor for w in lqr["input_weights"]], rel=1e-15)
