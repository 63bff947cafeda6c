"""Reading the data folder that `emff reproduce` writes (the input contract), with errors that name the file.

Every problem with the input (a missing file, malformed JSON, a missing column) raises InputError; the command
line turns it into exit code 2, the same code emff itself uses for bad input.
"""
import csv
import functools
import json
import math
import pathlib

import numpy as np

COST_ORDER = ("cheap", "reasonable", "expensive")

STATE_NAMES = ("r", "phi", "psi", "alpha1", "alpha2", "alpha3", "beta1", "beta2", "beta3",
               "r_dot", "phi_dot", "psi_dot", "alpha1_dot", "alpha2_dot", "alpha3_dot",
               "beta1_dot", "beta2_dot", "beta3_dot")
INPUT_NAMES = ("mu_A1", "mu_A2", "mu_A3", "mu_B1", "mu_B2", "mu_B3",
               "T_Am1", "T_Am2", "T_Am3", "T_Bm1", "T_Bm2", "T_Bm3")


class InputError(Exception):
    """Bad or missing input; the message names the file and what is wrong with it."""


def require(path):
    """The path if it is an existing file, else InputError naming it."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise InputError(f"missing input file: {path}")
    return path


def load_json(path):
    """Parsed JSON of an existing file."""
    path = require(path)
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise InputError(f"{path}: not valid JSON ({e})") from None


_TRUE = {"true", "1", "yes"}
_FALSE = {"false", "0", "no"}
_NULL = {"", "nan", "null", "none", "na"}


def _column(values):
    """A CSV column as float array if every cell is numeric (empty/null -> nan), bool array for true/false,
    else a list of stripped strings."""
    low = [v.strip().lower() for v in values]
    if low and all(v in _TRUE or v in _FALSE for v in low):
        return np.array([v in _TRUE for v in low], dtype=bool)
    try:
        return np.array([math.nan if v in _NULL else float(v) for v in low], dtype=float)
    except ValueError:
        return [v.strip() for v in values]


def read_csv(path, required=(), text=()):
    """A CSV file with a header row, as {column name: column} (see _column), in file order.

    `required` lists columns that must be present; their absence raises InputError naming the file. Columns in
    `text` are names (a cost level "1", "yes" or "nan" is a name, not a number): lists of stripped strings.
    """
    path = require(path)
    try:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except UnicodeDecodeError as e:
        raise InputError(f"{path}: not UTF-8 text ({e})") from None
    rows = [r for r in rows if r and any(c.strip() for c in r)]
    if not rows:
        raise InputError(f"{path}: empty CSV (no header row)")
    header = [h.strip() for h in rows[0]]
    body = rows[1:]
    for i, r in enumerate(body, start=2):
        if len(r) != len(header):
            raise InputError(f"{path}: line {i} has {len(r)} fields, the header has {len(header)}")
    missing = [c for c in required if c not in header]
    if missing:
        raise InputError(f"{path}: missing column(s) {', '.join(missing)}")
    return {h: [r[j].strip() for r in body] if h in text else _column([r[j] for r in body])
            for j, h in enumerate(header)}


def as_float(x):
    """A JSON value as float, or nan for null / non-numbers."""
    if isinstance(x, bool) or x is None:
        return math.nan
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def order_levels(levels):
    """Cost levels in the paper's order (cheap, reasonable, expensive), then any others alphabetically."""
    levels = list(dict.fromkeys(levels))
    known = [c for c in COST_ORDER if c in levels]
    return known + sorted(c for c in levels if c not in COST_ORDER)


SCHEMA_PATH = pathlib.Path(__file__).with_name("summary.schema.json")


@functools.lru_cache(maxsize=1)
def _validator():
    import jsonschema  # Debian's python3-jsonschema

    schema = json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))
    jsonschema.Draft7Validator.check_schema(schema)
    return jsonschema.Draft7Validator(schema)


def check_summary(summary, path):
    """summary.json against summary.schema.json (the contract with `emff reproduce`); InputError names every place
    that does not conform, by its JSON path."""
    errors = sorted(_validator().iter_errors(summary), key=lambda e: list(e.absolute_path))
    if errors:
        lines = []
        for e in errors[:20]:
            where = "/".join(str(p) for p in e.absolute_path) or "(top level)"
            lines.append(f"  {where}: {e.message}")
        more = f"\n  … and {len(errors) - 20} more" if len(errors) > 20 else ""
        raise InputError(f"{path}: does not follow {SCHEMA_PATH.name}:\n" + "\n".join(lines) + more)
