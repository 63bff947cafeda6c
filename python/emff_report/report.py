"""Turn emff's data folder (OUT) into OUT/figures/*.png|svg, OUT/report.md and OUT/report.html.

Everything is drawn in memory first; files are written (atomically) only when every figure and both reports could
be built, so a bad input leaves OUT as it was.
"""
import math
import multiprocessing
import os
import pathlib

import numpy as np

from . import atomic
from .document import Doc, slug, to_html, to_markdown
from .figures import attitude_text, dof_label, figure_draw, figure_inputs, fmt_sig, render_figure
from .inputs import InputError, as_float, check_summary, load_json, order_levels, read_csv

# The report's sections, keyed by summary.schema.json's section enum (every comparison, figure and step names its
# sections there; nothing is inferred from an id or a caption).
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
    ("saturation", "Saturation", "Paper Sec. V judges the actuator signals of Fig. 7 “of reasonable magnitude” for "
                                 "coils of 600 turns carrying 100 A with a 0.75 m radius (Eq. 19: N I π R²) and "
                                 "wheel motors of about 140 mN·m. emff flies every design's radial runs on that "
                                 "hardware: every coil's dipole clamped at N I π R² and every wheel motor (RW-1, "
                                 "RW-2 and RW-3 of both craft) at 140 mN·m; the scenario's own limits are not used "
                                 "here. Beside each run: the ideal-actuator run's largest demand of a coil and of a "
                                 "motor against those limits, the limited run's verdict and cause, and how long each "
                                 "actuator was held at its limit."),
    ("boundary", "Stability boundary", "Paper Sec. V: 35 % converges, 40 % does not. emff scans the offset from "
                                       "the collision bound inward to the divergence bound outward, bisects every "
                                       "change of verdict, and predicts the offsets whose final equilibrium is "
                                       "closed-loop stable."),
    ("roa", "Region of attraction", "Not in the paper: from how far the loop recovers. For each design, the "
                                    "nonlinear closed loop's verdict (with the same robust verdicts and seeded "
                                    "perturbation as the runs) over a grid of initial Δr and Δα1, A's roll about "
                                    "the line of centres, which tilts its spin axis out of the orbital plane. "
                                    "`emff roa` maps any two initial deviations; `emff reproduce --roa-grid` "
                                    "refines this one."),
    ("robustness", "Robustness", "Not in the paper: the paper's design, computed once, on spacecraft that differ from "
                                 "Table 2's as built ones do (the scenario's [montecarlo] dispersions of mass, "
                                 "inertias, wheel and coils, and of the start), each sample a 10 h nonlinear run "
                                 "as `emff montecarlo` runs it. Which dispersion matters: the χ² test of the failure "
                                 "rate per decile of each dispersion's draws, smallest p-value first "
                                 "(docs/ensembles.md)."),
    ("stiffening", "Gyroscopic stiffening", "Not a figure of the paper but its subject: the same attitude error "
                                            "with RW-3 storing the array's momentum and with RW-3 lumped into the "
                                            "body (wheel_stores_momentum = false), controller off and on."),
    ("coil", "Coil sizing", "Paper Sec. VI, Eqs. 82-83 and Fig. 12."),
    ("n_craft", "Independent N-craft model", "Not in the paper: emff's second formulation (inertial positions, "
                                             "quaternions, both craft free; docs/n-craft-model.md) against the "
                                             "paper's closed forms and the paper model's own runs."),
)
TITLES = {key: title for key, title, _ in SECTIONS}

# What each kind of comparison is worth: only independent ones are counted in the headline.
KIND_TEXT = {
    "independent": "independent",
    "input": "input echo",
    "identity": "identity",
    "own_bar": "own bar",
}
KIND_MEANING = (
    "*Kinds:* **independent**: emff computes the value by a route of its own and the paper states it; "
    "**input echo**: the scenario's input beside the paper's (it can only differ if the scenario does); "
    "**identity**: the paper's closed form evaluated by the same formula emff uses; "
    "**own bar**: emff's own acceptance threshold (a residual), not a number of the paper. "
    "Only independent comparisons are counted above."
)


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
    """The data folder and its summary (already checked against summary.schema.json)."""

    def __init__(self, out, summary):
        self.out = pathlib.Path(out)
        self.summary = summary
        self.level = summary.get("default_cost_level") or "reasonable"
        self._example = None

    def data(self, name):
        return self.out / "data" / name

    def run(self, level, offset, start="radial"):
        """The runs[] entry of one closed-loop run, or None."""
        for r in self.summary.get("runs", []):
            if r["cost_level"] == level and r["start"] == start and \
                    math.isclose(as_float(r["offset_percent"]), offset, abs_tol=1e-9):
                return r
        return None

    def worked_example(self):
        if self._example is None:
            path = self.data("coil_worked_example.json")
            ex = load_json(path)
            if not isinstance(ex, dict):
                raise InputError(f"{path}: must be a JSON object")
            self._example = ex
        return self._example

    def roa_levels(self):
        return order_levels(list(self.summary.get("roa", {})))

    def boundary_levels(self):
        levels = list(self.summary["boundary"])
        return order_levels(levels)


# ---------------------------------------------------------------------------------------------------------
# Tables
# ---------------------------------------------------------------------------------------------------------

COMPARISON_HEADER = ("quantity", "kind", "paper", "emff", "rel. difference", "status", "note")


def comparison_row(c):
    """One table row of a comparisons[] entry, and its CSS class (its status)."""
    unit = c["unit"]
    quantity = f"{c['quantity']} (`{c['id']}`)"
    paper = c["paper_text"].strip() or fmt_value(c["paper"], unit)
    if c["provenance"]:
        paper += f" [{c['provenance']}]"
    ours = c.get("ours")
    emff = fmt_value(ours, unit) if not isinstance(ours, str) else ours
    rd = c["relative_difference"]
    rel = f"{'+' if rd > 0 else ''}{fmt_sig(100 * rd, 3)} %" if rd is not None and math.isfinite(rd) else "—"
    tol = c["tolerance"]
    if tol is not None and math.isfinite(tol):
        rel += f" (tol. {fmt_sig(100 * tol, 3)} %)" if c["rule"] == "relative" else f" (within ×{fmt_sig(tol, 3)})"
    status = c["status"]
    status_cell = f"**{status}**" if status in ("differs", "not computed") else status
    return [quantity, KIND_TEXT[c["kind"]], paper, emff, rel, status_cell, c["note"]], status.replace(" ", "-")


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
    data = read_csv(ctx.data("closed_loop_eigenvalues.csv"), required=("cost_level", "re", "im"),
                    text=("cost_level",))
    lev = data["cost_level"]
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

def _headline(doc, summary):
    """The counts (independent comparisons only), the differences, and a partial report said first."""
    counts = summary["counts"]
    n, passed, differ = counts["independent"], counts["independent_pass"], counts["independent_differ"]
    others = counts["comparisons"] - n
    text = (f"**{n} independent comparisons with the paper: {passed} pass, {differ} differ"
            + (f", {n - passed - differ} not computed" if n - passed - differ else "") + ".** "
            + f"A further {others} rows echo inputs, evaluate the paper's own closed forms by emff's formulas, or "
              "show emff's own acceptance bar; they are listed in their sections, marked by kind, and not counted.")
    doc.p(text)
    differs = [c for c in summary["comparisons"] if c["kind"] == "independent" and c["status"] == "differs"]
    if differs:
        doc.p("Differences from the paper: " + "; ".join(
            f"{c['quantity']} ([{TITLES[c['section']]}](#{slug(TITLES[c['section']])}))" for c in differs) +
            ". Each is explained in its row's note.")


def _failures(doc, summary):
    """The failed parts of a partial report: step, design, start, offset and cause."""
    if not summary["partial"]:
        return
    doc.h(2, "Failed steps")
    doc.p(f"**This report is partial: {len(summary['failures'])} part(s) failed.** Everything else is complete; "
          "the sections they belong to say so where they stand.")
    rows = []
    for f in summary["failures"]:
        offset = f["offset_percent"]
        rows.append([f"`{f['step']}`", f["cost_level"] or "—", f["start"] or "—",
                     f"{fmt_sig(offset)} %" if offset is not None else "—", f["cause"]])
    doc.table(("step", "cost level", "start", "offset", "cause"), rows, ["differs"] * len(rows))


def _section_failures(summary):
    """{section key: [failure, ...]}: each failure under every section its step feeds."""
    sections_of = {st["name"]: st["sections"] for st in summary["steps"]}
    out = {}
    for f in summary["failures"]:
        for key in sections_of.get(f["step"], []):
            out.setdefault(key, []).append(f)
    return out


def _section_body(doc, ctx, key):
    """The tables of one section, from the parts of summary.json its step wrote (absent when the step failed)."""
    s = ctx.summary
    if key == "trim" and "trim" in s:
        rows = [[f"`{k}`", fmt_value(v, unit_of(k))] for k, v in s["trim"].items()]
        spin = as_float(s["trim"].get("spin_rate_rad_s"))
        if math.isfinite(spin) and spin > 0:
            rows.append(["array period 2π/φ̇0", f"{fmt_sig(2 * math.pi / spin / 3600)} h"])
        doc.table(("trim value", "emff"), rows)
    elif key == "open_loop" and "open_loop" in s:
        n, cnt, worst = _eig_counts(ctx)
        doc.p(f"{n} open-loop eigenvalues: " + ", ".join(f"{v} {k}" for k, v in cnt.items()) +
              f"; largest real part {fmt_sig(worst)} 1/s.")
    elif key == "lqr" and "designs" in s:
        doc.table(("cost level", "poles", "slowest Re λ [1/s]", "fastest Re λ [1/s]", "max |λ| [1/s]",
                   "stable"), _closed_loop_summary(ctx))
    elif key == "runs" and "runs" in s:
        doc.p("Attitude error of Figs. 6t-11t: " + attitude_text(s.get("attitude_error")) + ".")
        doc.table(("cost level", "start", "Δr(0)", "nonlinear loop", "at [s]", "first failing DOF",
                   "RW-3 h_A end / predicted [N·m·s]", "peak dipole [A·m²]", "peak torque [N·m]", "time series"),
                  _runs_rows(ctx))
    elif key == "saturation" and "saturation" in s:
        hw = s["saturation"]["hardware"]
        doc.p(f"Hardware: coils {fmt_sig(as_float(hw['dipole_limit_Am2']))} A·m² ({hw['dipole_formula']}), wheel "
              f"motors {fmt_sig(as_float(hw['torque_limit_Nm']))} N·m; clamped: {hw['clamped']}.")
        doc.table(("cost level", "Δr(0)", "ideal actuators", "largest coil demand / limit",
                   "largest motor demand / limit", "on the paper's hardware", "cause", "held at the limit",
                   "time series"), _saturation_rows(ctx))
    elif key == "boundary" and s.get("boundary"):
        doc.p(_bracket_statement(ctx))
        doc.table(("cost level", "critical offset", "bracket", "how it fails", "RW-3 h at the failure [N·m·s]",
                   "predicted: final equilibrium unstable from", "all verdict changes", "trials (unresolved)"),
                  _boundary_rows(ctx))
    elif key == "roa" and s.get("roa"):
        doc.table(("cost level", "grid (Δr × Δα1)", "Δr range [% of r0]", "Δα1 range [rad]", "converged",
                   "converged offsets at Δα1 ≈ 0 [% of r0]", "data"), _roa_rows(ctx))
    elif key == "robustness" and s.get("robustness"):
        doc.table(("cost level", "controller", "samples (seed)", "converged (95 % Wilson interval)", "the others",
                   "most telling dispersions", "data"), _robustness_rows(ctx))
    elif key == "stiffening" and "stiffening" in s:
        doc.p(_stiffening_statement(ctx))
        doc.table(("RW-3", "loop", "outcome", "peak |Δα1| [rad]", "peak |Δβ2| [rad]",
                   "fastest open-loop frequency [rad/s]", "fastest closed-loop pair [1/s]"), _stiffening_rows(ctx))
    elif key == "coil" and "sizing" in s:
        ex = ctx.worked_example()
        doc.p("Worked example (paper Sec. VI): two 1 m coils, " +
              f"{fmt_sig(as_float(ex.get('McRc_kg_m')))} kg·m coil design, "
              f"{fmt_sig(as_float(ex.get('force_N')) * 1e3)} mN axial force: separation "
              f"{fmt_sig(as_float(ex.get('separation_today_m')))} m with today's wire (paper: 43 m), "
              f"{fmt_sig(as_float(ex.get('separation_3x_m')))} m with 3× better wire (paper: ≈ 77 m).")


def build(ctx, figures):
    """The report as a Doc. `figures`: [(spec, png bytes)] in summary.json's order."""
    s = ctx.summary
    doc = Doc()
    title = "emff reproduction report: Electromagnetic Formation Flight with Reaction-Wheel Gyroscopic Stiffening"
    doc.h(1, title)
    scen = s["scenario"]
    doc.bullets([
        f"emff version: `{s['emff_version']}`",
        f"scenario: `{scen['source']}`",
        f"scenario sha256: `{scen['sha256']}`",
        f"figures 6-11 show the “{ctx.level}” LQR design (the paper's)",
    ])
    _headline(doc, s)
    _failures(doc, s)

    doc.h(2, "Steps")
    rows, total = [], 0.0
    for st in s["steps"]:
        w = as_float(st["wall_time_s"])
        total += w if math.isfinite(w) else 0.0
        result = "ok" if st["ok"] else "**not run**" if st.get("ran") is False else "**failed**"
        rows.append([f"`{st['name']}`", result, fmt_sig(w) if math.isfinite(w) else "—"])
    rows.append(["**total**", "", f"**{fmt_sig(total)}**"])
    doc.table(("step", "result", "wall time [s]"), rows)

    by_section, figs_by_section = {}, {}
    for c in s["comparisons"]:
        by_section.setdefault(c["section"], []).append(c)
    for spec, png in figures:
        figs_by_section.setdefault(spec["section"], []).append((spec, png))
    failed = _section_failures(s)
    for key, heading, blurb in SECTIONS:
        doc.h(2, heading)
        doc.p(blurb)
        for f in failed.get(key, []):
            where = ", ".join(x for x in (f["cost_level"] and f"“{f['cost_level']}”", f["start"],
                                          f["offset_percent"] is not None and f"{fmt_sig(f['offset_percent'])} %")
                              if x)
            doc.p(f"**Failed{' (' + where + ')' if where else ''}:** {f['cause']}")
        _section_body(doc, ctx, key)
        doc.h(3, f"{heading}: comparisons with the paper")
        add_comparisons(doc, by_section.get(key, []))
        for spec, png in figs_by_section.get(key, []):
            doc.figure(spec["name"], f"figures/{spec['name']}.png", f"figures/{spec['name']}.svg", spec["caption"], png)
    doc.p(KIND_MEANING)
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


def _largest_demand(actuators, unit, ideal_outcome):
    """'mu_A1 1.3 (at 0.8 s)': the actuator of this unit whose ideal peak demand is the largest fraction of its limit.
    A failing ideal run's peaks are those of its runaway, not a demand of the paper's run: not shown."""
    if ideal_outcome != "converged":
        return "— (the ideal run fails)"
    best = None
    for a in actuators:
        demand, limit = as_float(a.get("ideal_peak_demand")), as_float(a.get("limit"))
        if a.get("unit") != unit or not (math.isfinite(demand) and math.isfinite(limit) and limit > 0):
            continue
        if best is None or demand / limit > best[0]:
            best = (demand / limit, a["actuator"], as_float(a.get("ideal_peak_at_s")))
    if best is None:
        return "—"
    ratio, name, at = best
    text = f"`{name}` {fmt_sig(ratio, 3)}" + (f" (at {fmt_sig(at, 3)} s)" if math.isfinite(at) else "")
    return f"**{text}**" if ratio > 1 else text


def _saturation_rows(ctx):
    runs = ctx.summary["saturation"]["runs"]
    levels = order_levels([r["cost_level"] for r in runs])
    rows = []
    for r in sorted(runs, key=lambda r: (levels.index(r["cost_level"]), as_float(r["offset_percent"]))):
        ideal = (r.get("ideal_outcome") or "—").replace("_", " ")
        outcome = r["outcome"].replace("_", " ")
        at = as_float(r.get("diverged_at_s"))
        if math.isfinite(at):
            outcome += f" at {fmt_sig(at)} s"
        if r["outcome"] != "converged":
            outcome = f"**{outcome}**"
        held = [a for a in r["actuators"] if as_float(a.get("saturated_s")) > 0]
        held.sort(key=lambda a: -as_float(a["saturated_s"]))
        held_text = ", ".join(f"`{a['actuator']}` {fmt_sig(as_float(a['saturated_s']), 3)} s" for a in held) or "none"
        csv = r["csv"]
        rows.append([r["cost_level"], fmt_value(as_float(r["offset_percent"]), "%"), ideal,
                     _largest_demand(r["actuators"], "A·m²", r.get("ideal_outcome")),
                     _largest_demand(r["actuators"], "N·m", r.get("ideal_outcome")), outcome,
                     r.get("cause") or "—", held_text, f"[{pathlib.PurePosixPath(csv).name}]({csv})"])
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


def _robustness_rows(ctx):
    r = ctx.summary["robustness"]
    low, high = r["interval"]
    others = ", ".join(f"{name} {count}" for name, count in r["outcome_counts"].items() if name != "converged")
    controller = "the nominal design on each sample" if r["gain"] == "nominal" else "each sample designed anew"
    return [[r["cost_level"], controller, f"{r['samples']} ({r['seed']})",
             f"{r['converged']} of {r['samples']}: {r['converged_fraction']:.3f} ({low:.3f} to {high:.3f})",
             others or "none", ", ".join(r["sensitivity_order"][:3]), r["json"]]]


def _roa_rows(ctx):
    rows = []
    for level in ctx.roa_levels():
        m = ctx.summary["roa"][level]
        r0 = as_float(m.get("r0_m"))
        x, y = m["x"], m["y"]
        span = ""
        if math.isfinite(r0) and r0 > 0:
            data = read_csv(ctx.out / m["csv"], required=("r_m", f"{y['name']}_rad", "outcome"), text=("outcome",))
            att = data[f"{y['name']}_rad"]
            centre = att[np.argmin(np.abs(att))]
            sel = [i for i in range(len(att)) if att[i] == centre and data["outcome"][i] == "converged"]
            # Every converged offset, not a range: the converging offsets need not form one interval.
            span = (", ".join(fmt_sig(100 * data["r_m"][i] / r0) for i in sel) or "none") + \
                f" (Δα1 = {fmt_sig(centre)})"
        rows.append([level, f"{x['points']} × {y['points']}",
                     f"{fmt_sig(100 * x['low'] / r0)} to {fmt_sig(100 * x['high'] / r0)}" if math.isfinite(r0) else "—",
                     f"{fmt_sig(y['low'])} to {fmt_sig(y['high'])}", f"{m['converged']} of {m['points']}", span,
                     f"`{m['csv']}`"])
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

def _needed_inputs(ctx):
    """Every file the figures and tables will read, for the steps that wrote their part of summary.json."""
    s = ctx.summary
    needed = [p for spec in s["figures"] for p in figure_inputs(ctx, spec)]
    if "open_loop" in s:
        needed.append(ctx.data("open_loop_eigenvalues.csv"))
    if "designs" in s:
        needed.append(ctx.data("closed_loop_eigenvalues.csv"))
    if "sizing" in s:
        needed.append(ctx.data("coil_worked_example.json"))
    return needed


# The context the worker processes render from: set before they are forked, so that it is inherited, not pickled.
_WORKER_CONTEXT = None


def _render_one(spec):
    """(PNG, SVG, None) of one figure, or (None, None, message) for bad input."""
    try:
        png, svg = render_figure(figure_draw(spec), _WORKER_CONTEXT)
    except InputError as e:
        return None, None, str(e)
    return png, svg, None


def default_jobs():
    """The processes to render with: the cores this process may run on (EMFF_REPORT_JOBS overrides)."""
    given = os.environ.get("EMFF_REPORT_JOBS", "")
    if given:
        if not given.isdigit() or int(given) < 1:
            raise InputError(f"EMFF_REPORT_JOBS={given!r}: give a whole number of processes, 1 or more")
        return int(given)
    return max(1, len(os.sched_getaffinity(0)))


def _render_figures(ctx, specs, jobs):
    """Every figure's (PNG, SVG, error), in the order of `specs`. With jobs > 1 the figures are drawn by that many
    forked processes, each with matplotlib already imported (by this module, before the fork); each figure's bytes
    are the same whichever process draws it (fixed fonts, fixed SVG hash salt)."""
    global _WORKER_CONTEXT
    jobs = min(jobs, len(specs))
    if jobs <= 1:
        _WORKER_CONTEXT = ctx
        return [_render_one(spec) for spec in specs]
    _WORKER_CONTEXT = ctx
    try:
        with multiprocessing.get_context("fork").Pool(jobs) as pool:
            return pool.map(_render_one, specs, chunksize=1)
    finally:
        _WORKER_CONTEXT = None


def render(out, log=print, jobs=None):
    """Render figures and reports into `out`; returns the list of files written. Raises InputError.
    `jobs`: processes drawing the figures (default: default_jobs())."""
    if jobs is None:
        jobs = default_jobs()
    out = pathlib.Path(out)
    if not out.is_dir():
        raise InputError(f"missing input folder: {out}")
    spath = out / "summary.json"
    summary = load_json(spath)
    check_summary(summary, spath)
    ctx = Context(out, summary)

    # Every file the figures and tables read, checked up front so that all missing ones are named at once.
    missing = [str(p) for p in dict.fromkeys(_needed_inputs(ctx)) if not pathlib.Path(p).is_file()]
    if missing:
        raise InputError("missing input file(s):\n  " + "\n  ".join(missing))

    figures, files, errors = [], {}, []
    for spec, (png, svg, error) in zip(summary["figures"], _render_figures(ctx, summary["figures"], jobs)):
        if error is not None:
            errors.append(f"{spec['name']}: {error}")
            continue
        figures.append((spec, png))
        files[out / "figures" / f"{spec['name']}.png"] = png
        files[out / "figures" / f"{spec['name']}.svg"] = svg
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
