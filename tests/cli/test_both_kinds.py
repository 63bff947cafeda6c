"""Every closed-loop command on both kinds of scenario, and every record they write against one JSON Schema.

The table of docs/engine.md ("Every command on both kinds of scenario") is this file: one test per cell, each running
the command as a user would on scenarios/paper.toml and on scenarios/collinear_three.toml, and checking what the cell
promises. Every JSON document written (stdout, the files, each line of an ensemble's journal) is validated against
docs/schemas/records.schema.json with Debian's python3-jsonschema, and the records of a run have the same fields with
the same types whichever plant produced them. A formation with coils, per-craft limits and the near-field plant
reports its saturation per craft and per actuator in the fields the pair uses.

What is asserted comes from outside the engine: the schema, the scenario files' own numbers (the coil design's
Eq. 19 limit, the limits written), and the applied inputs in the run's CSV (a second reading of the saturation).
"""
import csv
import glob
import json
import math
import os
import pathlib
import subprocess

import jsonschema
import pytest

EXE = os.environ.get("EMFF_EXE", "emff")
SOURCE = pathlib.Path(os.environ.get("EMFF_SOURCE_DIR", "."))
SCHEMA = json.loads((SOURCE / "docs" / "schemas" / "records.schema.json").read_text())
PAPER = SOURCE / "scenarios" / "paper.toml"
THREE = SOURCE / "scenarios" / "collinear_three.toml"
KINDS = {"paper": PAPER, "formation": THREE}
SHORT = ["--horizon", 1800]


def run(*args, timeout=600):
    r = subprocess.run([EXE, *map(str, args)], capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, (args, r.stderr)
    return r


def validator(definition=None):
    schema = dict(SCHEMA)
    if definition:
        schema.pop("oneOf")
        schema["$ref"] = f"#/definitions/{definition}"
    jsonschema.Draft7Validator.check_schema(schema)
    return jsonschema.Draft7Validator(schema)


DOCUMENT = validator()


def conforms(document, definition=None):
    v = DOCUMENT if definition is None else validator(definition)
    errors = sorted(v.iter_errors(document), key=lambda e: list(e.path))
    assert not errors, "\n".join(f"{list(e.path)}: {e.message[:300]}" for e in errors[:10])
    return document


def outputs_conform(out):
    """Every JSON file under `out` is a document of the schema; every journal line after the header a record."""
    out = pathlib.Path(out)
    documents = 0
    for path in sorted(out.rglob("*.json")):
        conforms(json.loads(path.read_text()))
        documents += 1
    for path in sorted(out.rglob("*.journal.jsonl")):
        lines = [json.loads(line) for line in path.read_text().splitlines()]
        header = conforms(lines[0])
        record = {"roa": "roa_point", "montecarlo": "montecarlo_sample", "sweep": "sweep_value"}[header["kind"]]
        for line in lines[1:]:
            conforms(line, record)
        documents += 1
    assert documents > 0
    return documents


def json_of(r):
    return json.loads(r.stdout)


RECORD_FIELDS = set(SCHEMA["definitions"]["run_record"]["required"])


def types_of(record):
    return {k: type(v).__name__ for k, v in record.items() if k in RECORD_FIELDS and v is not None}


@pytest.fixture(scope="module")
def coil_limited(tmp_path_factory):
    """collinear_three with coils as built (600 turns of 100 A on R = 0.75 m: 1.06e5 A·m² by Eq. 19), a wheel-speed
    limit for the array, one craft's own motor limits, and the near-field plant."""
    text = THREE.read_text()
    text = text.replace("relative_tolerance = 1e-10\n", "relative_tolerance = 1e-10\nwheel_speed_limit_rpm = 6000.0\n")
    text = text.replace('position_m = [0.0, 0.0, 0.0]\n', 'position_m = [0.0, 0.0, 0.0]\ntorque_limit_Nm = [0.05, 0.05, 1.0]\n')
    text += '\n[coils]\nradius_m = 0.75\nturns = 600\nmax_current_A = 100.0\nforce_model = "near_field"\n'
    path = tmp_path_factory.mktemp("coils") / "collinear_three_coils.toml"
    path.write_text(text)
    return path


# --- the cells of the table -----------------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", KINDS)
def test_analyze(kind):
    a = json_of(run("analyze", "--scenario", KINDS[kind], "--json"))
    # Sec. IV.B: unstable but controllable, for the pair's 18 states and the formation's reduced 30.
    assert a["controllability"]["controllable"] and a["controllability"]["state_dimension"] == {"paper": 18,
                                                                                                 "formation": 30}[kind]
    assert "actuators" in a


@pytest.mark.parametrize("kind", KINDS)
def test_design(kind):
    d = json_of(run("design", "--scenario", KINDS[kind], "--cost", "reasonable", "--json"))
    assert d["cost_level"] == "reasonable"


@pytest.mark.parametrize("kind", KINDS)
def test_simulate(kind, tmp_path):
    s = conforms(json_of(run("simulate", "--scenario", KINDS[kind], *SHORT, "--out", tmp_path, "--json")))
    assert s["kind"] == "closed_loop_run" and s["scenario_kind"] == kind and s["converged"]
    assert outputs_conform(tmp_path) == 1
    # Craft by their scenario names, in the text output as in the JSON.
    text = run("simulate", "--scenario", KINDS[kind], *SHORT, "--out", tmp_path).stdout
    for name in s["spacecraft"]:
        assert name in text


@pytest.mark.parametrize("kind", KINDS)
def test_boundary(kind):
    low, high = (30, 40) if kind == "paper" else (10, 20)
    b = conforms(json_of(run("boundary", "--scenario", KINDS[kind], "--low", low, "--high", high, "--step", 10,
                             "--precision", 10, *SHORT, "--json")))
    assert b["kind"] == "boundary" and [t["offset_percent"] for t in b["trials"]] == [low, high]


@pytest.mark.parametrize("kind", KINDS)
def test_roa(kind, tmp_path):
    axis = "r:0:1:2" if kind == "paper" else "expansion_percent:0:10:2"
    m = conforms(json_of(run("roa", "--scenario", KINDS[kind], "--x", axis, *SHORT, "--out", tmp_path,
                             "--no-figures", "--quiet", "--json")))
    assert m["points_count"] == 2
    outputs_conform(tmp_path)


@pytest.mark.parametrize("kind", KINDS)
def test_sweep(kind, tmp_path):
    param, low, high = (("lqr.input_weights[8]:1:3:2", 30, 40) if kind == "paper"
                        else ("spacecraft.west.mass_kg:600:620:2", 10, 20))
    s = conforms(json_of(run("sweep", "--scenario", KINDS[kind], "--param", param, "--low", low, "--high", high,
                             "--step", 10, "--precision", 10, *SHORT, "--out", tmp_path, "--no-figures", "--quiet",
                             "--json")))
    assert [v["design"] for v in s["values"]] == ["ok", "ok"]
    outputs_conform(tmp_path)


@pytest.mark.parametrize("kind", KINDS)
def test_montecarlo(kind, tmp_path):
    m = conforms(json_of(run("montecarlo", "--scenario", KINDS[kind], "--samples", 3, *SHORT, "--out", tmp_path,
                             "--no-figures", "--quiet", "--json")))
    assert m["sample_count"] == 3 and len(m["samples"]) == 3
    outputs_conform(tmp_path)


@pytest.mark.parametrize("kind", KINDS)
def test_near_field(kind, tmp_path):
    n = conforms(json_of(run("near-field", "--scenario", KINDS[kind], "--horizon", 600, "--out", tmp_path, "--json")))
    assert n["kind"] == "near_field" and n["runs"] and 0 < n["axial_force_error_at_nominal"] < 0.1
    outputs_conform(tmp_path)


@pytest.mark.parametrize("kind", KINDS)
def test_reproduce(kind, tmp_path):
    # The paper's report is checked in full by test_reproduce, a formation's by test_formation_control; here the
    # shortest report of each, written and checked against its contract.
    args = ["--roa-grid", "3x2", "--precision", 5] if kind == "paper" else []
    run("reproduce", "--scenario", KINDS[kind], *SHORT, *args, "--out", tmp_path / "r", "--quiet", "--no-render")
    summary = json.loads((tmp_path / "r" / "summary.json").read_text())
    if kind == "formation":
        conforms(summary)
        assert [e["run"]["scenario_kind"] for e in summary["levels"]] == ["formation"] * 3
    else:  # summary.json follows the report's own contract (python/emff_report/summary.schema.json); its runs ours
        assert not summary["partial"] and summary["runs"]
        for r in summary["runs"]:
            conforms(r, "closed_loop_run")


# --- one schema, one record ---------------------------------------------------------------------------------------

def test_a_run_has_the_same_record_fields_and_types_whichever_plant_ran_it(tmp_path):
    records = {}
    for kind, path in KINDS.items():
        s = json_of(run("simulate", "--scenario", path, *SHORT, "--out", tmp_path / kind, "--json"))
        axis = "r:0:1:2" if kind == "paper" else "expansion_percent:0:10:2"
        m = json_of(run("roa", "--scenario", path, "--x", axis, *SHORT, "--out", tmp_path / kind, "--no-figures",
                        "--quiet", "--json"))
        records[kind] = [s, *m["points"]]
    for pair_record, formation_record in zip(records["paper"], records["formation"]):
        assert RECORD_FIELDS <= set(pair_record) and RECORD_FIELDS <= set(formation_record)
        both = set(types_of(pair_record)) & set(types_of(formation_record))
        assert {k: types_of(pair_record)[k] for k in both} == {k: types_of(formation_record)[k] for k in both}


# --- a formation's actuators as built --------------------------------------------------------------------------------

def test_a_formation_with_coils_and_limits_reports_saturation_per_craft_and_actuator(coil_limited, tmp_path):
    s = conforms(json_of(run("simulate", "--scenario", coil_limited, "--horizon", 600, "--out", tmp_path, "--json")))
    assert s["plant"]["force_model"] == "near_field"
    limit = 600 * 100.0 * math.pi * 0.75 ** 2  # Eq. 19, from the file's numbers
    use = {u["actuator"]: u for u in s["saturation"]["nonlinear"]}
    craft = ["west", "centre", "east"]
    for name in craft:
        for k in (1, 2, 3):
            assert use[f"{name}.mu_{k}_Am2"]["limit"] == pytest.approx(limit, rel=1e-12)
            assert use[f"{name}.mu_{k}_Am2"]["unit"] == "A·m²"
    assert use["centre.motor_3_Nm"]["limit"] == 1.0 and use["centre.motor_1_Nm"]["limit"] == 0.05
    assert "west.motor_3_Nm" not in use  # no limit given for the end craft's motors
    wheel_limit = 6000.0 * 2 * math.pi / 60
    speeds = [u for u in s["saturation"]["nonlinear"] if u["unit"] == "rad/s"]
    assert len(speeds) == 3 and all(u["limit"] == pytest.approx(wheel_limit, rel=1e-12) for u in speeds)
    # The 10 % start asks far more than 1.06e5 A·m² of the coils and 1 N·m of the centre's RW-3 (the unlimited run
    # peaks at 1.4e6 A·m² and 10.8 N·m): both saturate, and the applied inputs never pass their limits.
    saturated = [a for a, u in use.items() if u["time_beyond_s"] > 0]
    assert "centre.motor_3_Nm" in saturated and any(a.endswith("_Am2") for a in saturated)
    for actuator, u in use.items():
        if u["unit"] == "rad/s":
            continue
        assert s["peaks"]["inputs"][actuator]["value"] <= u["limit"] * (1 + 1e-12), actuator
        if u["time_beyond_s"] > 0:
            assert u["peak_demand"]["value"] > u["limit"] and u["first_beyond_s"] is not None
    # A second reading of the time saturated: the applied inputs in the CSV (1 s samples), on the limit or not.
    with open(s["files"]["csv"]) as f:
        rows = list(csv.DictReader(f))
    t = [float(row["time_s"]) for row in rows]
    for actuator in saturated:
        on = [abs(float(row[f"u_{actuator}"])) >= use[actuator]["limit"] * (1 - 1e-12) for row in rows]
        seconds = sum(0.5 * (t[i] - t[i - 1]) * (on[i - 1] + on[i]) for i in range(1, len(t)))
        assert seconds == pytest.approx(use[actuator]["time_beyond_s"], abs=3.0), actuator
    # The same fields as the pair's saturation.
    pair = json_of(run("simulate", "--set", "simulation.dipole_limit_Am2=1e5", "--offset", 35, "--horizon", 600,
                       "--out", tmp_path / "pair", "--json"))
    assert set(pair["saturation"]) == set(s["saturation"])
    assert set(pair["saturation"]["nonlinear"][0]) == set(s["saturation"]["nonlinear"][0])


def test_a_formation_with_coils_gets_its_far_field_error_and_both_plants_runs(coil_limited, tmp_path):
    n = conforms(json_of(run("near-field", "--scenario", coil_limited, "--horizon", 600, "--out", tmp_path,
                             "--json")))
    # The closest nominal pair is 10 m apart: 13.3 coil radii.
    assert n["nominal_separation_m"] == pytest.approx(10.0) and n["coil_radius_m"] == 0.75
    assert n["nominal_separation_over_radius"] == pytest.approx(10.0 / 0.75)
    # The far field errs by (R/d)² in order of magnitude there: a few per cent.
    assert 0.1 * (0.75 / 10) ** 2 < n["axial_force_error_at_nominal"] < 10 * (0.75 / 10) ** 2
    run_pair = n["runs"][0]
    assert run_pair["far_field_plant"]["outcome"] and run_pair["near_field_plant"]["outcome"]
    assert run_pair["near_field_plant"]["peak_dipole_Am2"] <= 600 * 100.0 * math.pi * 0.75 ** 2 * (1 + 1e-12)


@pytest.mark.parametrize("edit, key, need", [
    (("relative_tolerance = 1e-10\n", "relative_tolerance = 1e-10\ndipole_limit_Am2 = 8000.0\n"),
     "simulation.dipole_limit_Am2", "9998 A·m²"),  # the centre craft's trim dipole (the file's own comment)
    (('position_m = [0.0, 0.0, 0.0]\n', 'position_m = [0.0, 0.0, 0.0]\ndipole_limit_Am2 = [8000.0, 1e5, 1e5]\n'),
     "spacecraft[2].dipole_limit_Am2", "9998 A·m²"),
    (("relative_tolerance = 1e-10\n", "relative_tolerance = 1e-10\nwheel_speed_limit_rpm = 3000.0\n"),
     "simulation.wheel_speed_limit_rpm", "5075"),  # the end wheels' −531.5 rad/s
    (("[formation]", '[coils]\nradius_m = 0.75\nturns = 100\nmax_current_A = 1.0\n\n[formation]'),
     "coils.max_current_A", "7389 A·m²"),  # 100 turns of 1 A: 177 A·m² (Eq. 19), below every craft's need
])
def test_a_formation_trim_beyond_its_limits_is_refused_naming_the_key(edit, key, need, tmp_path):
    path = tmp_path / "limited.toml"
    path.write_text(THREE.read_text().replace(*edit, 1))
    r = subprocess.run([EXE, "simulate", "--scenario", path, "--out", tmp_path], capture_output=True, text=True)
    assert r.returncode == 2 and f": {key}: " in r.stderr and need in r.stderr, r.stderr
