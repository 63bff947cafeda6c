"""The C++ model against an independent NumPy implementation of docs/derivation.md (python/emff_reference)."""
import os
import pathlib
import sys

import json  # noqa: F401
import subprocess  # noqa: F401

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))
sys.path.insert(0, os.environ.get("EMFF_PYTHON_PACKAGE_PARENT", str(ROOT / "build" / "release" / "python")))

import emff  # noqa: E402
from emff_reference import TwoCraft  # noqa: E402


def test_closed_loop_rhs_matches_numpy_reimplementation():
    rng = np.random.default_rng(2026)
    loop = emff.closed_loop(emff.paper_scenario(), "reasonable")
    ref = TwoCraft()
    # Both sides must use the same gain: take K from `emff design --json` (the gain is not under test here).
    import json
    import subprocess
    exe = os.environ.get("EMFF_EXE", str(ROOT / "build" / "release" / "bin" / "emff"))
    K = np.array(json.loads(subprocess.run([exe, "design", "--json"], capture_output=True, text=True, check=True).stdout)["K"])
    worst = 0.0
    for _ in range(50):
        t = rng.uniform(0, 20000)
        x = ref.nominal(t)
        x[0] *= 1 + 0.3 * rng.uniform(-1, 1)
        x[2:9] += 0.3 * rng.uniform(-1, 1, 7)
        x[11:22] += 3 * ref.spin * rng.uniform(-1, 1, 11)
        cpp = loop.rhs(t, x)
        py = ref.closed_loop_rhs(t, x, K)
        scale = np.abs(py) + np.r_[np.full(11, ref.spin), np.full(11, 1e-6)]
        worst = max(worst, np.max(np.abs(cpp - py) / scale))
    assert worst < 1e-9, worst
