"""Actuators as built, as a user meets them: coil designs and wheel limits checked against the trim, the
saturation of every limited actuator in a run's summary, the near-field plant, and `emff near-field`.

Expected values are computed here: Eq. 19 (N I pi R^2), Eq. 49's trim dipole and Eq. 56's wheel rate from Table 2, and
the coaxial loops' closed form solved by mpmath's root finder (1 % at d/R = 22.2626..., 10 % at 6.75343..., 50 % at
2.34877...), not read from emff.
"""
import json
import math
import os
import pathlib
import subprocess

import pytest

EXE = os.environ.get("EMFF_EXE", "emff")
MU0 = 4e-7 * math.pi
R0, M, I3A, I3D, SPIN = 7.5, 600.0 + 8.9, 10.0, 0.1, 2 * math.pi / 7200
TRIM_DIPOLE = math.sqrt(M * 32 * math.pi * R0**5 * SPIN**2 / (3 * MU0))  # Eq. 49
TRIM_RPM = -SPIN * ((I3A + I3D) + M * R0**2) / I3D * 60 / (2 * math.pi)  # Eq. 56
COILS = ["--set", "coils.radius_m=0.75", "--set", "coils.turns=600", "--set", "coils.max_current_A=100"]


def run(*args, expect=0, cwd=None):
    result = subprocess.run([EXE, *args], capture_output=True, text=True, timeout=300, cwd=cwd)
    assert result.returncode == expect, f"emff {' '.join(args)}: {result.returncode}\n{result.stdout}\n{result.stderr}"
    return result


def test_analyze_prints_the_coil_limit_beside_the_trim():
    out = json.loads(run("analyze", "--json", *COILS, "--set", "simulation.wheel_speed_limit_rpm=6000").stdout)
    actuators = out["actuators"]
    assert actuators["dipole_limit_Am2"] == pytest.approx(600 * 100 * math.pi * 0.75**2, rel=1e-12)
    assert actuators["trim_dipole_Am2"] == pytest.approx(TRIM_DIPOLE, rel=1e-12)
    assert actuators["trim_rw3_rate_rpm"] == pytest.approx(TRIM_RPM, rel=1e-12)
    assert "Eq. 19" in actuators["dipole_limit_origin"]
    # At d/R = 20 the coaxial coils attract less than the dipoles, by 5 (R/d)^2 to leading order (-1.25 %).
    assert actuators["near_over_far_attraction_at_trim"] - 1 == pytest.approx(-5 / 400, rel=0.02)
    text = run("analyze", *COILS).stdout
    assert "Actuators as built" in text and "16.2 % of it" in text


def test_a_trim_beyond_the_coils_or_the_wheel_speed_is_refused_with_the_numbers():
    weak = run("analyze", "--set", "coils.radius_m=0.75", "--set", "coils.turns=600", "--set", "coils.max_current_A=10",
               expect=2)
    assert "coils.max_current_A" in weak.stderr and f"{TRIM_DIPOLE:.4g}" in weak.stderr
    slow = run("simulate", "--set", "simulation.wheel_speed_limit_rpm=2000", expect=2)
    assert "wheel_speed_limit_rpm" in slow.stderr and f"{TRIM_RPM:.6g}" in slow.stderr
    both = run("analyze", *COILS, "--set", "simulation.dipole_limit_Am2=2e5", expect=2)
    assert "coils" in both.stderr


def test_a_saturated_run_records_every_limit_its_peak_demand_and_time(tmp_path):
    run("simulate", "--offset", "35", "--horizon", "1800", "--out", str(tmp_path), *COILS,
        "--set", "simulation.torque_limit_Nm=0.05", "--set", "simulation.wheel_speed_limit_rpm=3000")
    summary = json.loads(next(tmp_path.glob("*_summary.json")).read_text())
    limits = summary["plant"]["limits"]
    assert limits["dipole_Am2"] == pytest.approx(600 * 100 * math.pi * 0.75**2, rel=1e-12)
    uses = {u["actuator"]: u for u in summary["saturation"]["nonlinear"]}
    assert len(uses) == 14  # six coils, six motors, two RW-3 speeds
    for name in ("mu_A1", "mu_B1", "T_Am3", "T_Bm3"):
        assert uses[name]["time_beyond_s"] > 0 and uses[name]["first_beyond_s"] is not None
        assert uses[name]["peak_demand"]["value"] > uses[name]["limit"]
    assert uses["mu_A3"]["time_beyond_s"] == 0 and uses["mu_A3"]["first_beyond_s"] is None
    assert uses["RW-3 A speed"]["limit"] == pytest.approx(3000 * 2 * math.pi / 60, rel=1e-12)
    assert summary["saturation"]["linear_is_saturated"] is False
    assert summary["plant"]["force_model"] == "far_field"


def test_the_near_field_plant_is_named_in_the_summary(tmp_path):
    out = run("simulate", "--out", str(tmp_path), "--horizon", "3600", *COILS, "--set", 'coils.force_model="near_field"')
    assert "plant: near-field coils (R = 0.75 m" in out.stdout
    summary = json.loads(next(tmp_path.glob("*_summary.json")).read_text())
    assert summary["plant"]["force_model"] == "near_field"
    assert summary["plant"]["controller_design_model"] == "far_field"
    assert summary["angular_momentum_Nms"]["relative_residual"] < 1e-8


def test_near_field_reports_where_the_far_field_fails(tmp_path):
    run("near-field", "--out", str(tmp_path), "--threads", "2")
    result = json.loads((tmp_path / "near_field.json").read_text())
    axial = result["separations_for_far_field_error"]["axial"]
    for fraction, expected in (("1%", 22.2626022799), ("10%", 6.75342779764), ("50%", 2.34877209146)):
        assert axial[fraction]["separation_over_radius"] == pytest.approx(expected, rel=1e-5)
        assert axial[fraction]["separation_m"] == pytest.approx(expected * 0.75, rel=1e-5)
    worst = result["separations_for_far_field_error"]["worst_of_256_orientations"]
    assert worst["1%"]["separation_over_radius"] >= axial["1%"]["separation_over_radius"] * 0.999
    assert result["axial_force_error_at_nominal"] == pytest.approx(5 / 400, rel=0.02)
    rows = (tmp_path / "near_field_error.csv").read_text().splitlines()
    assert rows[0].startswith("separation_over_radius,") and len(rows) == 42
    assert [r["offset_percent"] for r in result["runs"]] == [10.0, 35.0, 40.0]


def test_near_field_refuses_a_start_it_would_ignore(tmp_path):
    run("near-field", "--out", str(tmp_path), "--offset", "20", expect=2)  # no such option
    refused = run("near-field", "--out", str(tmp_path), "--initial", "r=0.5", expect=2)
    assert "offsets_percent" in refused.stderr
    assert not (tmp_path / "near_field.json").exists()


SCENARIO = pathlib.Path(os.environ.get("EMFF_SOURCE_DIR", pathlib.Path(__file__).parents[2])) / "scenarios" / "paper.toml"


def with_craft_keys(tmp_path, craft_a, craft_b=None):
    """The paper's scenario with keys added to [spacecraft] (both craft), and a [spacecraft_b] for B's own."""
    lines = SCENARIO.read_text().splitlines(keepends=True)
    at = next(i for i, line in enumerate(lines) if line.startswith("[spacecraft]"))
    body = []
    for line in lines[at + 1:]:
        if line.startswith("["):
            break
        body.append(line)
    lines.insert(at + 1, craft_a)
    if craft_b is not None:
        lines.append("\n[spacecraft_b]\n" + "".join(body) + craft_b)
    path = tmp_path / "limits.toml"
    path.write_text("".join(lines))
    return path


def test_each_wheel_motor_and_coil_of_each_craft_has_its_own_limit(tmp_path):
    # RW-1, RW-2, RW-3 of A at 0.5, 0.4, 0.14 N·m; B's own table limits its RW-3 to 0.2 and its coils to 1e5 A·m².
    path = with_craft_keys(tmp_path, "torque_limit_Nm = [0.5, 0.4, 0.14]\n",
                           "torque_limit_Nm = [0.5, 0.5, 0.2]\ndipole_limit_Am2 = 1e5\n")
    summary = json.loads(run("simulate", "--scenario", path, "--offset", "35", "--horizon", "600", "--json",
                             "--out", tmp_path).stdout)
    per = summary["plant"]["limits_per_actuator"]
    assert per == {"T_Am1": 0.5, "T_Am2": 0.4, "T_Am3": 0.14, "T_Bm1": 0.5, "T_Bm2": 0.5, "T_Bm3": 0.2,
                   "mu_B1": 1e5, "mu_B2": 1e5, "mu_B3": 1e5}
    uses = {u["actuator"]: u for u in summary["saturation"]["nonlinear"]}
    assert set(uses) == set(per)
    assert uses["T_Am3"]["time_beyond_s"] > 0 and uses["T_Am3"]["limit"] == 0.14


def test_a_craft_limit_for_every_wheel_runs_as_the_same_limit_for_the_array(tmp_path):
    # Two routes to the same clamp: 0.14 N·m on every motor of both craft from [spacecraft], or from [simulation].
    path = with_craft_keys(tmp_path, "torque_limit_Nm = 0.14\n")
    by_craft = json.loads(run("simulate", "--scenario", path, "--offset", "35", "--horizon", "3600", "--json",
                              "--out", tmp_path / "a").stdout)
    by_array = json.loads(run("simulate", "--scenario", SCENARIO, "--offset", "35", "--horizon", "3600", "--json",
                              "--set", "simulation.torque_limit_Nm=0.14", "--out", tmp_path / "b").stdout)
    assert by_craft["outcome"] == by_array["outcome"] and by_craft["steps"] == by_array["steps"]
    assert by_craft["final_deviation"] == by_array["final_deviation"]


@pytest.mark.parametrize("line, words", [
    ("torque_limit_Nm = [0.5, 0.14]\n", ["spacecraft.torque_limit_Nm", "3"]),
    ("torque_limit_Nm = -0.1\n", ["spacecraft.torque_limit_Nm", "1e-09"]),
    ("wheel_speed_limit_rpm = [6000, 6000, 6000]\n", ["spacecraft.wheel_speed_limit_rpm", "number"]),
])
def test_a_bad_craft_limit_is_refused_with_its_key(tmp_path, line, words):
    r = run("analyze", "--scenario", with_craft_keys(tmp_path, line), expect=2)
    for word in words:
        assert word in r.stderr, r.stderr
