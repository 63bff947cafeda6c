"""README's results table against the CLI's JSON, so that README cannot go stale.

Every row of the table "The paper's numbers and where they come from" must have a check here, and every number in
it must agree with what `emff analyze`, `design`, `simulate` and `boundary` print, to the precision README shows.
"""
import functools
import json
import os
import pathlib
import re
import subprocess
import tempfile

import pytest

EXE = os.environ.get("EMFF_EXE", "emff")
README = pathlib.Path(os.environ.get("EMFF_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2])) / "README.md"
HEADING = "### The paper's numbers and where they come from"
OUT = tempfile.mkdtemp(prefix="emff-readme-")  # simulate writes its CSV and summary here

_SUPERSCRIPT = str.maketrans("⁰¹²³⁴⁵⁶⁷⁸⁹⁻", "0123456789-")
# A number not glued to a letter or a slash: "r0" and "1/s" are units, not values.
_NUMBER = re.compile(r"(?<![\w/.\u0307])[-−]?\d+(?:\.\d+)?(?:×10[⁻]?[⁰¹²³⁴⁵⁶⁷⁸⁹]+|e[-+]?\d+)?(?![\w/.])")


def readme_rows():
    """{quantity: value text} of the README table under HEADING."""
    text = README.read_text(encoding="utf-8")
    assert HEADING in text, f"README has no section {HEADING!r}"
    rows = {}
    for line in text.split(HEADING, 1)[1].splitlines()[1:]:
        if rows and not line.startswith("|"):
            break
        if not line.startswith("|") or line.startswith("|---") or line.startswith("| Quantity"):
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        rows[cells[0]] = cells[1]
    return rows


def numbers(text):
    """The numbers of a README cell, each as (value, half a unit of its last shown digit)."""
    out = []
    text = re.sub(r"(\d)i(?!\w)", r"\1", text)  # "±0.051079i": an imaginary part
    for token in _NUMBER.findall(text):
        t = token.replace("−", "-")
        mantissa, exponent = t, 0
        if "×10" in t:
            mantissa, power = t.split("×10")
            exponent = int(power.translate(_SUPERSCRIPT))
        elif "e" in t:
            mantissa, power = t.split("e")
            exponent = int(power)
        decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
        out.append((float(mantissa) * 10.0**exponent, 0.5 * 10.0 ** (exponent - decimals) * (1 + 1e-9)))
    return out


def shown(value, token):
    """True if `value` rounds to the README number `token` = (number, half unit)."""
    number, half = token
    return abs(value - number) <= half


@functools.lru_cache(maxsize=None)
def cli(*args):
    result = subprocess.run([EXE, *args, "--json"], capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, (args, result.stderr)
    return json.loads(result.stdout)


def check_dipole(text):
    assert shown(cli("analyze")["nominal"]["dipole_Am2"], numbers(text)[0])


def check_wheel_rate(text):
    rate, rpm = numbers(text)
    nominal = cli("analyze")["nominal"]
    assert shown(nominal["wheel_rate_rad_s"], rate) and shown(nominal["wheel_rate_rpm"], rpm)


def check_eq73(text):
    (value, half), = numbers(text)
    real = [re for re, im in cli("analyze")["eigenvalues"]]
    assert shown(max(real), (value, half)) and shown(-min(real), (value, half))  # "±"


def check_eq74(text):
    (value, half), = numbers(text)
    imag = [im for re, im in cli("analyze")["eigenvalues"]]
    assert any(shown(im, (value, half)) for im in imag) and any(shown(-im, (value, half)) for im in imag)


def check_rank(text):
    (value, _), = numbers(text)
    assert cli("analyze")["controllability"]["rank"] == value


def check_residual(text):
    bound = numbers(text)[0]
    worst = max(cli("design", "--cost", level)["riccati_relative_residual"] for level in
                ("cheap", "reasonable", "expensive"))
    # "≤ 6e-13": the worst of the three, shown to one digit.
    assert shown(worst, bound), worst


def check_peaks(text):
    run = cli("simulate", "--offset", "10", "--out", OUT)
    dipole, torque_mNm = numbers(text)
    assert shown(run["peak_dipole_Am2"], dipole)
    assert shown(1e3 * run["peak_torque_Nm"], torque_mNm)


def boundary(level):
    # Outward from 0: the same grid points and bisections as the full scan, so the same critical offset.
    return cli("boundary", "--cost", level, "--low", "0")


def check_boundary_reasonable(text):
    b = boundary("reasonable")
    assert shown(b["critical_offset_percent"], numbers(text)[0])
    assert "α̇3" in text and b["first_failing_dof"] == "alpha3_dot"


def check_boundary_expensive(text):
    b = boundary("expensive")
    simulated, predicted = numbers(text)
    assert shown(b["critical_offset_percent"], simulated)
    assert shown(b["prediction"]["first_unstable_outward_percent"], predicted)


def check_boundary_cheap(text):
    b = boundary("cheap")
    assert shown(b["critical_offset_percent"], numbers(text)[0])
    failure = b["critical_failure"]
    assert "runaway" in text and failure["cause"]["kind"] == "runaway"
    assert shown(failure["diverged_at_s"], numbers(text)[-1])


CHECKS = {
    "Nominal dipole (Eq. 49)": check_dipole,
    "RW-3 rate (Eq. 56)": check_wheel_rate,
    "Unstable and stable real eigenvalues (Eq. 73)": check_eq73,
    "Oscillatory pair (Eq. 74)": check_eq74,
    "Rank of the scaled controllability matrix (Eq. 76)": check_rank,
    "Relative Riccati residual, all three cost levels": check_residual,
    "Peak actuator use, 10 % run, reasonable cost (paper: about 1e5 A·m² and 140 mN·m)": check_peaks,
    "Stability boundary, reasonable cost (paper: between 35 % and 40 %)": check_boundary_reasonable,
    "Stability boundary, expensive cost": check_boundary_expensive,
    "Stability boundary, cheap cost": check_boundary_cheap,
}


def test_every_row_has_a_check():
    assert sorted(readme_rows()) == sorted(CHECKS)


@pytest.mark.parametrize("quantity", sorted(CHECKS))
def test_readme_number_matches_the_cli(quantity):
    rows = readme_rows()
    assert quantity in rows, f"README lost the row {quantity!r}"
    CHECKS[quantity](rows[quantity])
