"""Figures of emff's ensembles, drawn from the JSON that `emff roa`, `emff sweep` and `emff montecarlo` write.

    python3 -m emff_report.ensemble_figures RESULT.json OUT_STEM

writes OUT_STEM.png and OUT_STEM.svg atomically, under the report's fixed style (figures.STYLE). The kind of figure
follows the JSON's "kind": a verdict map (roa), the critical offset against the parameter (sweep), or histograms of
every dispersion split by verdict (montecarlo).
"""
import json
import math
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


def _unit_label(name, unit):
    if "." in name or name == "expansion_percent":  # a formation's start coordinate: plain text, not paper notation
        return f"{name.replace('_percent', '')} ({unit})"
    label, _ = state_label(name)
    return f"{label} ({unit})" if unit else name


def fig_roa(result):
    x = result["x"]
    y = result.get("y")
    points = result["points"]
    fig = Figure(figsize=(6.4, 4.8 if y else 3.4))
    ax = fig.add_subplot()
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
        for p in points:
            i, j = p["index"] % len(xs), p["index"] // len(xs)
            color, label = OUTCOME_STYLE.get(p["outcome"], ("#cccccc", p["outcome"]))
            ax.fill_between([ex[i], ex[i + 1]], ey[j], ey[j + 1], color=color, linewidth=0,
                            label=None if label in seen else label)
            seen[label] = True
        ax.set_ylabel(_unit_label(y["name"], y["unit"]))
        ax.set_xlim(ex[0], ex[-1])
        ax.set_ylim(ey[0], ey[-1])
        ax.grid(False)
    else:
        for p in points:
            color, label = OUTCOME_STYLE.get(p["outcome"], ("#cccccc", p["outcome"]))
            t = p.get("settling_time_s")
            ax.scatter([p[x["name"]]], [t / 3600.0 if t is not None else 0.0], color=color, s=18,
                       marker="o" if t is not None else "x", label=None if label in seen else label)
            seen[label] = True
        ax.set_ylabel("settling time (h); × not settled")
    ax.set_xlabel(_unit_label(x["name"], x["unit"]))
    ax.set_title(f"Region of attraction{' of ' + result['formation'] if result.get('formation') else ''}, cost \"{result['cost']}\": {result['converged_count']} of "
                 f"{result['points_count']} converge")
    ax.legend(loc="best")
    return fig


def fig_sweep(result):
    param = result["parameter"]
    values = result["values"]
    fig = Figure(figsize=(6.4, 4.0))
    ax = fig.add_subplot()
    xs, crit, pred = [], [], []
    for r in values:
        if r.get("design") != "ok":
            ax.axvline(r["value"], color=OUTCOME_STYLE["design_failed"][0], linestyle=":", linewidth=1.0)
            continue
        xs.append(r["value"])
        crit.append(r["critical_offset_percent"] if r["critical_offset_percent"] is not None else math.nan)
        p = r.get("predicted_first_unstable_outward_percent")
        pred.append(p if p is not None else math.nan)
        for t in r["transitions"]:
            mid = 0.5 * (t["below_percent"] + t["above_percent"])
            ax.plot([r["value"]], [mid], linestyle="none", marker="_", markersize=9, color="#7f7f7f")
    ax.plot(xs, crit, marker="o", color="#1f77b4", label="critical offset (simulated)")
    ax.plot(xs, pred, marker="^", linestyle="--", color="#ff7f0e", label="first unstable final equilibrium (predicted)")
    ax.plot([], [], linestyle="none", marker="_", markersize=9, color="#7f7f7f", label="every verdict change")
    if param.get("geometric"):
        ax.set_xscale("log")
    ax.set_xlabel(param["name"])
    ax.set_ylabel("initial radial offset (% of r0)")
    ax.set_title(f"Stability boundary against {param['name']}, cost \"{result['cost']}\"")
    ax.legend(loc="best")
    return fig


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
        ax.set_xlabel(key.replace("simulation.initial.", "initial ") if key != "settling_time_s" else "settling time (s)",
                      fontsize=8)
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
