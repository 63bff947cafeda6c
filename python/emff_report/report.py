"""Turn emff's data folder (OUT) into OUT/figures/*.png|svg, OUT/report.md and OUT/report.html.

Everything is drawn in memory first; files are written (atomically) only when every figure and both reports could
be built, so a bad input leaves OUT as it was.
"""
import math
import pathlib
import re

import numpy as np

from . import atomic
from .document import Doc, slug, to_html, to_markdown
from .figures import attitude_text, dof_label, figure_spec, fmt_sig, render_figure, run_status
from .inputs import InputError, as_float, check_summary, load_json, order_levels, read_csv

STANDARD_FIGURES = (
    "fig04_open_loop_poles", "fig05_closed_loop_poles",
    "fig06_states_10pct", "fig07_inputs_10pct", "fig08_states_35pct", "fig09_inputs_35pct",
    "fig10_states_40pct", "fig11_inputs_40pct",
    "fig06t_states_10pct", "fig07t_inputs_10pct", "fig08t_states_35pct", "fig09t_inputs_35pct",
    "fig10t_states_40pct", "fig11t_inputs_40pct", "fig12_coil_force", "boundary", "stiffening",
)

SECTIONS = (
    ("parameters", "Parameters", "The paper's inputs (Tables 2-4, the offsets of Sec. V) beside the scenario's."),
    ("trim", "Trim", "Paper Sec. III: the steady-spin nominal trajectory (Eqs. 39-40, 54)."),
    ("open_loop", "Open-loop spectrum", "Paper Sec. IV.A, Eqs. 71-74 and Fig. 4."),
    ("controllability", "Controllability", "Paper Sec. IV.B, Eqs. 75-76."),
    ("lqr", "LQR designs", "Paper Sec. IV.C-D, Tables 3-4 and Fig. 5."),
    ("runs", "Closed-loop runs", "Paper Sec. V, Figs. 6-11: nonlinear and linearized closed loops from "
                                 "10 %, 35 % and 40 % initial radial offsets, for every design. Every run adds a "
                                 "small seeded perturbation to every state, so that no subspace stays unexcited, and "
                                 "a run counts as converged only if the equilibrium it ends on (the RW-3 momenta "
                                 "conservation leaves it) is closed-loop stable. Figs. 6t-11t repeat Figs. 6-11 "
                                 "with an attitude error added to the start."),
    ("boundary", "Stability boundary", "Paper Sec. V: 35 % converges, 40 % does not. emff scans the offset from "
                                       "the collision bound inward to the divergence bound outward, bisects every "
                                       "change of verdict, and predicts the offsets whose final equilibrium is "
                                       "closed-loop stable."),
    ("stiffening", "Gyroscopic stiffening", "Not a figure of the paper but its subject: the same attitude error "
                                            "with RW-3 storing the array's momentum and with RW-3 lumped into the "
                                            "body (wheel_stores_momentum = false), controller off and on."),
    ("coil", "Coil sizing", "Paper Sec. VI, Eqs. 82-83 and Fig. 12."),
    ("n_craft", "Independent N-craft model", "Not in the paper: emff's second formulation (inertial positions, "
                                             "quaternions, both craft free; docs/n-craft-model.md) against the "
                                             "paper's closed forms and the paper model's own runs."),
)
OTHER = ("other", "Other comparisons", "Comparisons that match none of the sections above.")

# Section of a comparison: its `section` field if it names one, else an id prefix, else keywords in the id, then
# in the quantity. Order matters ("peak dipole" is a run result, "dipole" alone is the trim).
# A word here ends at anything but a letter or digit (so "_" and "." separate words, unlike regex \b).
_E = r"(?![a-z0-9])"
_S = r"(?<![a-z0-9])"
_PREFIX = (
    ("open_loop", r"(open[_-]?loop|openloop|spectrum|eig|ol)" + _E),
    ("controllability", r"(controllab[a-z]*|ctrb)" + _E),
    ("lqr", r"(lqr|design|closed[_-]?loop[_-]?eig[a-z]*)" + _E),
    ("runs", r"(runs?|sim[a-z]*)" + _E),
    ("boundary", r"(stability[_-]?)?boundary" + _E),
    ("coil", r"(coil[a-z]*|sizing|fig[_-]?12[a-z]?)" + _E),
    ("trim", r"(trim|nominal)" + _E),
)
_KEYWORDS = (
    ("boundary", r"boundary|critical|bisect"),
    ("coil", r"coil|hts|mcrc|m_?c ?r_?c|fig\.? ?12|separation|wire|sizing"),
    ("controllability", r"controllab|rank|pbh|stabilizab"),
    ("runs", _S + r"run|simul|\d+ ?(pct|%)|peak|converge|diverge|actuator|"
             r"fig\.? ?(0?6|0?7|0?8|0?9|10|11)" + _E),
    ("lqr", r"lqr|design|riccati|gain|closed[ _-]?loop|cost|penalt|cheap|reasonable|expensive|"
            r"fig\.? ?0?5" + _E),
    ("open_loop", r"open[ _-]?loop|eigen|lambda|spectrum|unstable|" + _S + r"(poles?|modes?)" + _E + "|"
                  r"fig\.? ?0?4" + _E),
    ("trim", r"trim|nominal|dipole|wheel|rpm|radius|spin|centripetal"),
)


def classify(comparison):
    """Section key of one comparisons[] entry (see _PREFIX and _KEYWORDS); 'other' when nothing matches."""
    keys = {k for k, _, _ in SECTIONS}
    sec = str(comparison.get("section") or "").strip().lower().replace(" ", "_").replace("-", "_")
    if sec in keys:
        return sec
    for k, title, _ in SECTIONS:
        if sec and sec == title.lower().replace(" ", "_").replace("-", "_"):
            return k
    cid = str(comparison.get("id", "")).lower()
    for key, pat in _PREFIX:
        if re.match(pat, cid):
            return key
    for text in (cid, str(comparison.get("quantity", "")).lower()):
        for key, pat in _KEYWORDS:
            if re.search(pat, text):
                return key
    return "other"


_UNIT_SUFFIX = (("_Am2", "A·m²"), ("_rad_s", "rad/s"), ("_rpm", "rpm"), ("_Nm", "N·m"), ("_kg_m", "kg·m"),
                ("_N", "N"), ("_m", "m"), ("_s", "s"), ("_percent", "%"), ("_rad", "rad"))


def unit_of(key):
    for suffix, unit in _UNIT_SUFFIX:
        if key.endswith(suffix):
            return unit
    return ""


def fmt_value(v, unit=""):
    """A JSON value for a table cell: numbers with 4 significant digits and the unit."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        if isinstance(v, float) and not math.isfinite(v):
            return str(v)
        s = fmt_sig(float(v)) if isinstance(v, float) or abs(v) >= 1e5 else str(v)
        return f"{s} {unit}".strip() if unit and unit != "%" else (s + " %" if unit == "%" else s)
    return str(v)


class Context:
    """The data folder, its summary and the cost level whose runs are Figs. 6-11."""

    def __init__(self, out, summary, level):
        self.out = pathlib.Path(out)
        self.summary = summary
        self.level = level
        self._example = None

    def data(self, name):
        return self.out / "data" / name

    def rel(self, path):
        try:
            return pathlib.Path(path).relative_to(self.out).as_posix()
        except ValueError:
            return str(path)

    def run(self, level, offset, start="radial"):
        for r in self.summary["runs"]:
            if r.get("cost_level") == level and r.get("start", "radial") == start and \
                    math.isclose(as_float(r.get("offset_percent")), offset, abs_tol=1e-9):
                return r
        return None

    def simulation(self, level, offset, start="radial"):
        """(CSV path, runs[] entry or None) of one closed-loop run."""
        run = self.run(level, offset, start)
        if run and run.get("csv"):
            return self.out / run["csv"], run
        suffix = "_attitude" if start == "attitude" else ""
        return self.data(f"simulation_{level}_{fmt_sig(offset)}pct{suffix}.csv"), run

    def worked_example(self):
        if self._example is None:
            path = self.data("coil_worked_example.json")
            ex = load_json(path)
            if not isinstance(ex, dict):
                raise InputError(f"{path}: must be a JSON object")
            self._example = ex
        return self._example

    def boundary_levels(self):
        levels = list(self.summary["boundary"])
        return order_levels(levels)


# ---------------------------------------------------------------------------------------------------------
# Tables
# ---------------------------------------------------------------------------------------------------------

COMPARISON_HEADER = ("quantity", "paper", "emff", "rel. difference", "status", "note")


def comparison_row(c):
    unit = str(c.get("unit") or "")
    quantity = f"{c.get('quantity', '')} (`{c.get('id', '')}`)"
    paper_text = str(c.get("paper_text") or "").strip()
    paper = paper_text or fmt_value(c.get("paper"), unit)
    ours = c.get("ours")
    emff = fmt_value(ours, unit) if not isinstance(ours, str) else ours
    rd = c.get("relative_difference")
    if isinstance(rd, (int, float)) and not isinstance(rd, bool) and math.isfinite(rd):
        rel = f"{'+' if rd > 0 else ''}{fmt_sig(100 * rd, 3)} %"
    else:
        rel = "—"
    tol = c.get("tolerance")
    if isinstance(tol, (int, float)) and not isinstance(tol, bool) and math.isfinite(tol):
        rel += f" (tol. {fmt_sig(100 * tol, 3)} %)"
    status = str(c.get("status") or "")
    status_cell = f"**{status}**" if status == "differs" else status
    note = str(c.get("note") or "")
    return [quantity, paper, emff, rel, status_cell, note], status


def add_comparisons(doc, comps):
    if not comps:
        doc.p("*No comparisons in this section.*")
        return
    rows, classes = [], []
    for c in comps:
        r, s = comparison_row(c)
        rows.append(r)
        classes.append(s)
    doc.table(COMPARISON_HEADER, rows, classes)


def _eig_counts(ctx):
    data = read_csv(ctx.data("open_loop_eigenvalues.csv"), required=("re", "im", "class"))
    cls = data["class"] if isinstance(data["class"], list) else [str(v) for v in data["class"]]
    counts = {}
    for c in cls:
        counts[c] = counts.get(c, 0) + 1
    return len(cls), counts, float(np.nanmax(data["re"])) if len(cls) else math.nan


def _closed_loop_summary(ctx):
    data = read_csv(ctx.data("closed_loop_eigenvalues.csv"), required=("cost_level", "re", "im"))
    lev = data["cost_level"] if isinstance(data["cost_level"], list) else [str(v) for v in data["cost_level"]]
    rows = []
    for level in order_levels(lev):
        sel = np.array([v == level for v in lev])
        re_ = data["re"][sel]
        mags = np.hypot(re_, data["im"][sel])
        rows.append([level, str(int(sel.sum())), fmt_sig(float(np.max(re_))), fmt_sig(float(np.min(re_))),
                     fmt_sig(float(np.max(mags))), "yes" if np.all(re_ < 0) else "**no**"])
    return rows


# ---------------------------------------------------------------------------------------------------------
# The document
# ---------------------------------------------------------------------------------------------------------

def build(ctx, figures):
    """The report as a Doc. `figures`: {name: (section, caption, png bytes)} in display order."""
    s = ctx.summary
    doc = Doc()
    title = "emff reproduction report: Electromagnetic Formation Flight with Reaction-Wheel Gyroscopic Stiffening"
    doc.h(1, title)
    scen = s["scenario"]
    doc.bullets([
        f"emff version: `{s['emff_version']}`",
        f"scenario: `{scen.get('source', '—')}`",
        f"scenario sha256: `{scen.get('sha256', '—')}`",
        f"figures 6-11 show the “{ctx.level}” LQR design (the paper's)",
    ])
    comps = s["comparisons"]
    by_section = {}
    for c in comps:
        by_section.setdefault(classify(c), []).append(c)
    counts = {}
    for c in comps:
        st = str(c.get("status") or "unspecified")
        counts[st] = counts.get(st, 0) + 1
    if comps:
        verb = {"differs": "differ"}
        parts = [f"{counts[k]} {k if counts[k] == 1 else verb.get(k, k)}" for k in ("pass", "differs", "reported")
                 if k in counts]
        parts += [f"{v} {k}" for k, v in counts.items() if k not in ("pass", "differs", "reported")]
        doc.p(f"**{len(comps)} comparisons with the paper:** " + ", ".join(parts) + ".")
        differs = [c for c in comps if c.get("status") == "differs"]
        if differs:
            titles = dict((k, t) for k, t, _ in SECTIONS + (OTHER,))
            doc.p("Differences from the paper: " + "; ".join(
                f"{c.get('quantity')} ([{titles[classify(c)]}](#{slug(titles[classify(c)])}))"
                for c in differs) + ". Each is explained in its row's note.")

    doc.h(2, "Steps")
    rows, total = [], 0.0
    for st in s["steps"]:
        w = as_float(st.get("wall_time_s")) if isinstance(st, dict) else math.nan
        total += w if math.isfinite(w) else 0.0
        rows.append([f"`{st.get('name', '?')}`" if isinstance(st, dict) else str(st),
                     fmt_sig(w) if math.isfinite(w) else "—"])
    rows.append(["**total**", f"**{fmt_sig(total)}**"])
    doc.table(("step", "wall time [s]"), rows)

    figs_by_section = {}
    for name, (sec, caption, png) in figures.items():
        figs_by_section.setdefault(sec, []).append((name, caption, png))

    def add_figures(key):
        for name, caption, png in figs_by_section.get(key, []):
            doc.figure(name, f"figures/{name}.png", f"figures/{name}.svg", caption, png)

    for key, heading, blurb in SECTIONS:
        doc.h(2, heading)
        doc.p(blurb)
        if key == "trim":
            rows = [[f"`{k}`", fmt_value(v, unit_of(k))] for k, v in s["trim"].items()]
            spin = as_float(s["trim"].get("spin_rate_rad_s"))
            if math.isfinite(spin) and spin > 0:
                rows.append(["array period 2π/φ̇0", f"{fmt_sig(2 * math.pi / spin / 3600)} h"])
            doc.table(("trim value", "emff"), rows)
        elif key == "open_loop":
            n, cnt, worst = _eig_counts(ctx)
            doc.p(f"{n} open-loop eigenvalues: " + ", ".join(f"{v} {k}" for k, v in cnt.items()) +
                  f"; largest real part {fmt_sig(worst)} 1/s.")
        elif key == "lqr":
            doc.table(("cost level", "poles", "slowest Re λ [1/s]", "fastest Re λ [1/s]", "max |λ| [1/s]",
                       "stable"), _closed_loop_summary(ctx))
        elif key == "runs":
            doc.p("Attitude error of Figs. 6t-11t: " + attitude_text(s.get("attitude_error")) + ".")
            doc.table(("cost level", "start", "Δr(0)", "nonlinear loop", "at [s]", "first failing DOF",
                       "RW-3 h_A end / predicted [N·m·s]", "peak dipole [A·m²]", "peak torque [N·m]", "time series"),
                      _runs_rows(ctx))
        elif key == "boundary":
            doc.p(_bracket_statement(ctx))
            doc.table(("cost level", "critical offset", "bracket", "how it fails", "RW-3 h at the failure [N·m·s]",
                       "predicted: final equilibrium unstable from", "all verdict changes", "trials (unresolved)"),
                      _boundary_rows(ctx))
        elif key == "stiffening":
            doc.p(_stiffening_statement(ctx))
            doc.table(("RW-3", "loop", "outcome", "peak |Δα1| [rad]", "peak |Δβ2| [rad]",
                       "fastest open-loop frequency [rad/s]", "fastest closed-loop pair [1/s]"), _stiffening_rows(ctx))
        elif key == "coil":
            ex = ctx.worked_example()
            doc.p("Worked example (paper Sec. VI): two 1 m coils, " +
                  f"{fmt_sig(as_float(ex.get('McRc_kg_m')))} kg·m coil design, "
                  f"{fmt_sig(as_float(ex.get('force_N')) * 1e3)} mN axial force: separation "
                  f"{fmt_sig(as_float(ex.get('separation_today_m')))} m with today's wire (paper: 43 m), "
                  f"{fmt_sig(as_float(ex.get('separation_3x_m')))} m with 3× better wire (paper: ≈ 77 m).")
        doc.h(3, f"{heading}: comparisons with the paper")
        add_comparisons(doc, by_section.get(key, []))
        add_figures(key)
    if by_section.get("other") or figs_by_section.get("other"):
        key, heading, blurb = OTHER
        doc.h(2, heading)
        doc.p(blurb)
        add_comparisons(doc, by_section.get("other", []))
        add_figures("other")
    return doc, title


def _runs_rows(ctx):
    runs = ctx.summary["runs"]
    levels = order_levels([r.get("cost_level") for r in runs])
    rows = []
    key = (lambda r: (levels.index(r.get("cost_level")), r.get("start", "radial") != "radial",
                      as_float(r.get("offset_percent"))))
    for r in sorted(runs, key=key):
        div = as_float(r.get("diverged_at_s"))
        outcome = r.get("outcome") or ("diverged" if math.isfinite(div) else
                                       "converged" if r.get("converged") else "not converged")
        result = outcome.replace("_", " ")
        if outcome != "converged":
            result = f"**{result}**"
        h = r.get("rw3_momentum_Nms") or {}
        final, predicted = h.get("final") or [None], h.get("predicted") or [None]
        csv = r.get("csv")
        rows.append([str(r.get("cost_level")), str(r.get("start", "radial")),
                     fmt_value(as_float(r.get("offset_percent")), "%"), result,
                     fmt_sig(div) if math.isfinite(div) else "—", dof_label(r.get("first_failing_dof")),
                     f"{fmt_value(final[0])} / {fmt_value(predicted[0])}",
                     fmt_value(r.get("peak_dipole_Am2")), fmt_value(r.get("peak_torque_Nm")),
                     f"[{pathlib.PurePosixPath(csv).name}]({csv})" if csv else "—"])
    return rows


def _bracket_statement(ctx):
    """Which design, if any, lands in the paper's 35-40 % bracket: said plainly."""
    inside, outside = [], []
    for level in ctx.boundary_levels():
        b = ctx.summary["boundary"].get(level) or {}
        crit = as_float(b.get("critical_offset_percent"))
        text = f"“{level}” ({fmt_sig(crit)} %)" if math.isfinite(crit) else f"“{level}” (nothing fails outward)"
        (inside if math.isfinite(crit) and 35.0 <= crit <= 40.0 else outside).append(text)
    if inside:
        lead = f"In the paper's 35-40 % bracket: {', '.join(inside)}."
    else:
        lead = "No design lands in the paper's 35-40 % bracket."
    return lead + (f" Outside it: {', '.join(outside)}." if outside else "") + \
        " Nothing was tuned toward the paper: Tables 3-4 as printed, SI units."


def _boundary_rows(ctx):
    rows = []
    for level in ctx.boundary_levels():
        b = ctx.summary["boundary"][level]
        if not isinstance(b, dict):
            b = {}
        crit = as_float(b.get("critical_offset_percent"))
        bracket = b.get("critical_bracket_percent") or []
        how = (b.get("failure_outcome") or "—").replace("_", " ")
        detail = b.get("first_failing_dof") or b.get("unstable_mode_dofs")
        at = as_float(b.get("diverged_at_s"))
        if detail:
            how += f" in {detail}" if b.get("failure_outcome") == "diverged" else f" ({detail})"
        if math.isfinite(at):
            how += f" at {fmt_sig(at)} s"
        h = b.get("failure_rw3_momentum_Nms") or []
        predicted = as_float((b.get("prediction") or {}).get("first_unstable_outward_percent"))
        changes = "; ".join(f"{fmt_sig(as_float(t.get('at_percent')))} % ({t.get('below')} → {t.get('above')})"
                            for t in b.get("transitions", []) or [])
        rows.append([level, f"{fmt_sig(crit)} %" if math.isfinite(crit) else "none in range",
                     f"{fmt_sig(bracket[0])} … {fmt_sig(bracket[1])} %" if len(bracket) == 2 else "—", how,
                     fmt_value(h[0]) if h else "—",
                     f"{fmt_sig(predicted)} %" if math.isfinite(predicted) else "never in range",
                     changes or "none", f"{len(b.get('trials', []) or [])} ({b.get('unresolved_trials', 0)})"])
    return rows


def _stiffening_statement(ctx):
    """What the stiffening figure shows, with the linearizations' numbers."""
    runs = {(r.get("momentum"), r.get("loop")): r for r in (ctx.summary.get("stiffening") or {}).get("runs", []) or []
            if isinstance(r, dict)}
    stored, lumped = runs.get(("stored", "open")) or {}, runs.get(("lumped", "open")) or {}
    f_stored = as_float(stored.get("fastest_open_loop_frequency_rad_s"))
    f_lumped = as_float(lumped.get("fastest_open_loop_frequency_rad_s"))
    if not (math.isfinite(f_stored) and math.isfinite(f_lumped)):
        return "No stiffening runs in summary.json."
    return (f"With the controller off, the stored momentum holds the pitch error Δβ2 through the first minute: the "
            f"only fast motion is the nutation at {fmt_sig(f_stored)} rad/s, the fastest open-loop frequency. "
            f"Without stored momentum nothing is that fast ({fmt_sig(f_lumped)} rad/s at most, "
            f"{fmt_sig(f_stored / f_lumped, 3)} times slower) and the craft swings through the error under its "
            "magnetic stiffness alone. Over hours both drift at orbital rates (the stored momentum keeps its direction "
            "in inertial space while the nominal frame turns). With the controller on, each design removes the error "
            "within about a second, its fastest closed-loop poles hiding the difference.")


def _stiffening_rows(ctx):
    rows = []
    for r in (ctx.summary.get("stiffening") or {}).get("runs", []) or []:
        pair = r.get("fastest_closed_loop_eigenvalue") or [math.nan, math.nan]
        rows.append([{"stored": "stores momentum", "lumped": "lumped into the body"}.get(r.get("momentum"), "?"),
                     {"open": "controller off", "closed": "closed loop"}.get(r.get("loop"), "?"),
                     str(r.get("outcome") or "— (controller off)").replace("_", " "),
                     fmt_value(r.get("peak_alpha1_rad")),
                     fmt_value(r.get("peak_beta2_rad")), fmt_value(r.get("fastest_open_loop_frequency_rad_s")),
                     f"{fmt_sig(as_float(pair[0]))} ± {fmt_sig(as_float(pair[1]))}i"])
    return rows


# ---------------------------------------------------------------------------------------------------------
# Entry point
# ---------------------------------------------------------------------------------------------------------

def figure_names(summary):
    names = list(STANDARD_FIGURES)
    names += [n for n in summary["figures_expected"] if n not in names]
    return names


def render(out, level=None, log=print):
    """Render figures and reports into `out`; returns the list of files written. Raises InputError."""
    out = pathlib.Path(out)
    if not out.is_dir():
        raise InputError(f"missing input folder: {out}")
    spath = out / "summary.json"
    summary = load_json(spath)
    check_summary(summary, spath)
    level = level or summary.get("default_cost_level") or "reasonable"
    ctx = Context(out, summary, level)

    specs = {}
    for name in figure_names(summary):
        spec = figure_spec(name, level)
        if spec is None:
            raise InputError(f"{spath}: figures_expected names '{name}', which this renderer does not draw")
        specs[name] = spec

    # Every file the figures and tables read, checked up front so that all missing ones are named at once.
    needed = [p for _, _, _, inputs in specs.values() for p in inputs(ctx)]
    needed += [ctx.data(n) for n in ("open_loop_eigenvalues.csv", "closed_loop_eigenvalues.csv",
                                     "coil_worked_example.json")]
    missing = [str(p) for p in dict.fromkeys(needed) if not pathlib.Path(p).is_file()]
    if missing:
        raise InputError("missing input file(s):\n  " + "\n  ".join(missing))

    figures, files, errors = {}, {}, []
    for name, (sec, draw, caption, _inputs) in specs.items():
        try:
            png, svg = render_figure(draw, ctx)
        except InputError as e:
            errors.append(f"{name}: {e}")
            continue
        figures[name] = (sec, caption, png)
        files[out / "figures" / f"{name}.png"] = png
        files[out / "figures" / f"{name}.svg"] = svg
    if errors:
        raise InputError("\n".join(errors))
    doc, title = build(ctx, figures)
    files[out / "report.md"] = to_markdown(doc).encode("utf-8")
    files[out / "report.html"] = to_html(doc, title).encode("utf-8")
    for path, data in files.items():
        atomic.write_bytes(path, data)
    log(f"emff_report: wrote {len(figures)} figures (PNG + SVG) to {out / 'figures'}, "
        f"{out / 'report.md'} and {out / 'report.html'}")
    return list(files)
