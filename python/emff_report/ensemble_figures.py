"""Figures of emff's ensembles, drawn from the JSON that `emff roa`, `emff sweep` and `emff montecarlo` write.

    python3 -m emff_report.ensemble_figures RESULT.json OUT_STEM

writes OUT_STEM.png and OUT_STEM.svg atomically, under the report's fixed style (figures.STYLE). The kind of figure
follows the JSON's "kind": a verdict map (roa), the critical offset against the parameter (sweep), or histograms of
every dispersion split by verdict (montecarlo).
"""
import json
import math
import re
import sys

from . import figures
from .atomic import write_bytes
from .figures import Figure, np, state_label

# One colour per outcome, the same in every ensemble figure.
OUTCOME_STYLE = {
    "converged": ("#2ca02c", "converged"),
    "diverged": ("#d62728", "diverged"),
    "unstable_equilibrium": ("#ff7f0e", "settled on an unstable equilibrium"),
    "not_settled": ("#9467bd", "not settled"),
    "step_limit": ("#7f7f7f", "step limit"),
    "time_limit": ("#7f7f7f", "wall-time limit"),
    "solver_failure": ("#000000", "solver failure"),
    "invalid_sample": ("#bcbd22", "refused sample"),
    "design_failed": ("#8c564b", "design failed"),
}


# One colour per cause of a failure (docs/simulation.md, "Causes"), the report's own (figures.CAUSE_STYLE): a map
# colours its failing points by why they fail.
CAUSE_STYLE = {kind: (style["color"], style["label"]) for kind, style in figures.CAUSE_STYLE.items()}


def _point_style(p):
    """A map point's colour and legend label: converged, its failure's cause, or its other outcome."""
    cause = p.get("cause")
    if p.get("verdict_class") == "fail" and cause and cause.get("kind") in CAUSE_STYLE:
        return CAUSE_STYLE[cause["kind"]]
    return OUTCOME_STYLE.get(p["outcome"], ("#cccccc", p["outcome"]))


def _unit_label(name, unit):
    if "." in name or name == "expansion_percent":  # a formation's start coordinate: plain text, not paper notation
        return f"{name.replace('_percent', '')} ({unit})"
    label, _ = state_label(name)
    return f"{label} ({unit})" if unit else name


def fig_roa(result):
    """The map's points coloured by verdict and, for a failure, by its cause; beside a 2-D map, the settling time of
    every converging point. The nominal (every start coordinate 0) is marked where it lies in the map."""
    x = result["x"]
    y = result.get("y")
    points = result["points"]
    base = result.get("base_start") or {}
    fig = Figure(figsize=(10.4, 4.6) if y else (6.4, 3.4))
    ax = fig.add_subplot(1, 2, 1) if y else fig.add_subplot()
    seen = {}
    if y:
        xs, ys = np.array(x["values"]), np.array(y["values"])
        # Cell edges halfway between the grid values, so that every point is one coloured cell.
        def edges(v):
            if len(v) == 1:
                return np.array([v[0] - 0.5, v[0] + 0.5])
            mid = 0.5 * (v[1:] + v[:-1])
            return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])
        ex, ey = edges(xs), edges(ys)
        settling = np.full((len(ys), len(xs)), np.nan)
        for p in points:
            i, j = p["index"] % len(xs), p["index"] // len(xs)
            color, label = _point_style(p)
            ax.fill_between([ex[i], ex[i + 1]], ey[j], ey[j + 1], color=color, linewidth=0,
                            label=None if label in seen else label)
            seen[label] = True
            if p["outcome"] == "converged" and p.get("settling_time_s") is not None:
                settling[j, i] = p["settling_time_s"]
        for a in (ax,):
            a.set_ylabel(_unit_label(y["name"], y["unit"]))
            a.set_xlim(ex[0], ex[-1])
            a.set_ylim(ey[0], ey[-1])
            a.grid(False)
        nominal = (base.get(x["name"], 0.0), base.get(y["name"], 0.0))
        ts = fig.add_subplot(1, 2, 2)
        mesh = ts.pcolormesh(ex, ey, settling / 3600.0, cmap="viridis", shading="flat")
        fig.colorbar(mesh, ax=ts, label="settling time (h); blank: not converged")
        ts.set_xlabel(_unit_label(x["name"], x["unit"]))
        ts.set_ylabel(_unit_label(y["name"], y["unit"]))
        ts.set_title("settling time of the converging starts", fontsize=9)
        ts.grid(False)
        for a in (ax, ts):
            if ex[0] <= nominal[0] <= ex[-1] and ey[0] <= nominal[1] <= ey[-1]:
                a.plot([nominal[0]], [nominal[1]], marker="+", color="black", markersize=10, linestyle="none",
                       label="nominal" if a is ax else None)
    else:
        for p in points:
            color, label = _point_style(p)
            t = p.get("settling_time_s")
            ax.scatter([p[x["name"]]], [t / 3600.0 if t is not None else 0.0], color=color, s=18,
                       marker="o" if t is not None else "x", label=None if label in seen else label)
            seen[label] = True
        ax.set_ylabel("settling time (h); × not settled")
        nominal = base.get(x["name"], 0.0)
        if x["values"][0] <= nominal <= x["values"][-1]:
            ax.axvline(nominal, color="black", linewidth=0.8, linestyle=":", label="nominal")
    ax.set_xlabel(_unit_label(x["name"], x["unit"]))
    _percent_axes(result, x, y, fig.axes[:2] if y else [ax])
    ax.set_title(f"Region of attraction{' of ' + result['formation'] if result.get('formation') else ''}, cost \"{result['cost']}\": {result['converged_count']} of "
                 f"{result['points_count']} converge", fontsize=9)
    ax.legend(loc="best", fontsize=7)
    if y:
        fig.tight_layout()
    return fig


def _percent_axes(result, x, y, axes):
    """For the pair, an axis over r (m) also in % of r0, the unit of the boundary and the sweep."""
    r0 = result.get("r0_m")
    if not r0:
        return
    for a in axes:
        if x["name"] == "r":
            top = a.secondary_xaxis("top", functions=(lambda v: 100.0 * v / r0, lambda p: p * r0 / 100.0))
            top.set_xlabel("Δr (% of r0)", fontsize=8)
        if y is not None and y["name"] == "r":
            right = a.secondary_yaxis("right", functions=(lambda v: 100.0 * v / r0, lambda p: p * r0 / 100.0))
            right.set_ylabel("Δr (% of r0)", fontsize=8)


def _converging_intervals(record, low, high):
    """The offsets (% of r0) from which a sweep value's scan converges: the stretches of [low, high] between its
    verdict changes whose class is pass."""
    transitions = record.get("transitions") or []
    if not transitions:
        return [(low, high)] if record.get("nothing_fails") else []
    out, start = [], low
    cls = transitions[0]["below"]
    for t in transitions:
        if cls == "pass":
            out.append((start, t["at_percent"]))
        start, cls = t["at_percent"], t["above"]
    if cls == "pass":
        out.append((start, high))
    return out


def fig_sweep(result):
    """For each value of the parameter, the offsets from which the loop converges (vertical bars, from the value's
    scan and its verdict changes), with the critical offset and the predicted first unstable final equilibrium as
    markers: a boundary that jumps between values shows as bars that change, not as a line through the jumps."""
    param = result["parameter"]
    values = result["values"]
    scan = result.get("scan") or {}
    fig = Figure(figsize=(6.4, 4.0))
    ax = fig.add_subplot()
    ok = [r for r in values if r.get("design") == "ok"]
    xs = [r["value"] for r in ok]
    # Bar width: a third of the spacing to the neighbouring value (in log space for a geometric sweep).
    def span(k):
        if len(xs) < 2:
            return (xs[k] * 0.9, xs[k] * 1.1) if xs[k] else (-0.5, 0.5)
        if param.get("geometric"):
            step = math.log(xs[1] / xs[0]) / 6
            return xs[k] * math.exp(-step), xs[k] * math.exp(step)
        step = (xs[1] - xs[0]) / 6
        return xs[k] - step, xs[k] + step
    labelled = False
    for k, r in enumerate(ok):
        low = r.get("low_percent", scan.get("low_percent"))
        high = r.get("high_percent", scan.get("high_percent"))
        if low is None or high is None:
            continue
        left, right = span(k)
        for a, b in _converging_intervals(r, low, high):
            ax.fill_between([left, right], a, b, color=OUTCOME_STYLE["converged"][0], alpha=0.6, linewidth=0,
                            label=None if labelled else "converges from these offsets")
            labelled = True
    for r in values:
        if r.get("design") != "ok":
            ax.axvline(r["value"], color=OUTCOME_STYLE["design_failed"][0], linestyle=":", linewidth=1.0)
    crit = [r["critical_offset_percent"] if r["critical_offset_percent"] is not None else math.nan for r in ok]
    pred = [r.get("predicted_first_unstable_outward_percent") for r in ok]
    pred = [p if p is not None else math.nan for p in pred]
    ax.plot(xs, crit, marker="o", linestyle="none", color="#1f77b4", label="critical offset (simulated)")
    ax.plot(xs, pred, marker="^", linestyle="none", color="#ff7f0e", label="first unstable final equilibrium (predicted)")
    if param.get("geometric"):
        ax.set_xscale("log")
    ax.set_xlabel(param["name"])
    ax.set_ylabel("initial radial offset (% of r0)")
    ax.set_title(f"Where the loop converges against {param['name']}, cost \"{result['cost']}\"", fontsize=9)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, fontsize=7)
    fig.tight_layout()
    return fig


# Units from a scenario key's name: the keys carry them as suffixes (body_mass_kg, body_inertia_kg_m2, radius_m);
# the pair's start coordinates are named by the paper's symbols (docs/scenarios.md, [simulation.initial]).
_UNIT_SUFFIXES = (("_kg_m2", "kg·m²"), ("_A_m_per_kg", "A·m/kg"), ("_Am2", "A·m²"), ("_Nms", "N·m·s"), ("_Nm", "N·m"),
                  ("_rad_s", "rad/s"), ("_m_s", "m/s"), ("_rpm", "rpm"), ("_rad", "rad"), ("_kg", "kg"), ("_m", "m"),
                  ("_s", "s"), ("_A", "A"), ("_percent", "%"))
_PAIR_START_UNITS = {"r": "m", "r_dot": "m/s", "expansion_percent": "%"}


def unit_of_key(key):
    """The unit of a dispersed scenario key (or of an ensemble metric), '' when its name does not say."""
    name = re.sub(r"\[\d+\]", "", key).split(".")[-1]
    if key.startswith("simulation.initial.") and "." not in key[len("simulation.initial."):]:
        if name in _PAIR_START_UNITS:
            return _PAIR_START_UNITS[name]
        if name.endswith("_dot"):
            return "rad/s"
        return "rad"  # the pair's angles: phi, psi, alpha1..3, beta1..3
    for suffix, unit in _UNIT_SUFFIXES:
        if name.endswith(suffix):
            return unit
    return ""


def fig_montecarlo(result):
    hists = result["histograms"]
    keys = list(hists)
    cols = 2 if len(keys) > 1 else 1
    rows = math.ceil(len(keys) / cols)
    fig = Figure(figsize=(6.4, 2.2 * rows + 0.6))
    ci = result["converged_fraction_interval"]
    fig.suptitle(f"Monte Carlo, {result['sample_count']} samples, cost \"{result['cost']}\": converged "
                 f"{result['converged_fraction']:.3f} (95 % [{ci['low']:.3f}, {ci['high']:.3f}])", fontsize=9)
    for k, key in enumerate(keys):
        h = hists[key]
        ax = fig.add_subplot(rows, cols, k + 1)
        edges = np.array(h["edges"])
        width = np.diff(edges)
        ax.bar(edges[:-1], h["converged"], width=width, align="edge", color=OUTCOME_STYLE["converged"][0],
               label="converged")
        ax.bar(edges[:-1], h["not_converged"], width=width, align="edge", bottom=h["converged"],
               color=OUTCOME_STYLE["diverged"][0], label="not converged")
        label = key.replace("simulation.initial.", "initial ") if key != "settling_time_s" else "settling time"
        unit = unit_of_key(key)
        ax.set_xlabel(f"{label} ({unit})" if unit else label, fontsize=8)
        ax.set_ylabel("samples", fontsize=8)
        ax.tick_params(labelsize=7)
        if k == 0:
            ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


DRAW = {"roa": fig_roa, "sweep": fig_sweep, "montecarlo": fig_montecarlo}


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print("usage: python3 -m emff_report.ensemble_figures RESULT.json OUT_STEM", file=sys.stderr)
        return 2
    with open(argv[0], encoding="utf-8") as f:
        result = json.load(f)
    draw = DRAW.get(result.get("kind"))
    if draw is None:
        print(f"ensemble_figures: {argv[0]} is not an emff ensemble result", file=sys.stderr)
        return 2
    png, svg = figures.render_figure(lambda ctx: draw(result), None)
    write_bytes(argv[1] + ".png", png)
    write_bytes(argv[1] + ".svg", svg)
    return 0


if __name__ == "__main__":
    sys.exit(main())
