"""The report of a closed-loop formation, drawn from the folder `emff reproduce --scenario <formation>` writes.

    python3 -m emff_report.formation_report OUT [--quiet]

reads OUT/summary.json ("kind": "formation_report") and OUT/data/run_<level>.csv, and writes OUT/figures/*.png|svg,
OUT/report.md and OUT/report.html. As for the paper's report, everything is drawn in memory first and written
(atomically) only when every figure and both documents could be built.
"""
import math
import pathlib
import sys

from . import atomic
from .document import Doc, to_html, to_markdown
from .ensemble_figures import OUTCOME_STYLE
from .figures import Figure, fmt_sig, np, render_figure
from .inputs import InputError, load_json, read_csv


def _fmt(x, unit=""):
    if x is None:
        return "—"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        return fmt_sig(float(x)) + (f" {unit}" if unit else "")
    return str(x)


def _need(d, key, where):
    if key not in d:
        raise InputError(f"{where}: missing \"{key}\"")
    return d[key]


# --- figures -----------------------------------------------------------------------------------------------------

def fig_layout(summary):
    """The craft in the spinning frame with their trim dipoles (G components, the spin plane)."""
    trim = summary["levels"][0]["design"]["trim"]
    fig = Figure(figsize=(6.4, 3.6))
    ax = fig.add_subplot()
    craft = trim["spacecraft"]
    xs = [c["position_m"][0] for c in craft]
    ys = [c["position_m"][1] for c in craft]
    reach = max(1.0, max(math.hypot(x, y) for x, y in zip(xs, ys)))
    largest = max(c["dipole_magnitude_Am2"] for c in craft) or 1.0
    for c, x, y in zip(craft, xs, ys):
        mu = c["dipole_G_Am2"]
        scale = 0.35 * reach / largest
        ax.annotate("", xy=(x + scale * mu[0], y + scale * mu[1]), xytext=(x, y),
                    arrowprops=dict(arrowstyle="->", color="#1f77b4", lw=1.4))
        ax.plot([x], [y], "o", color="#333333")
        ax.annotate(f"{c['name']}\n|μ| {fmt_sig(c['dipole_magnitude_Am2'])} A·m²", (x, y),
                    textcoords="offset points", xytext=(4, -22), fontsize=8)
    ax.plot([0], [0], "+", color="#d62728", ms=10, label="centre of mass (spin axis)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlim(-1.5 * reach, 1.5 * reach)
    ax.set_xlabel("x_G (m)")
    ax.set_ylabel("y_G (m)")
    ax.set_title(f"Steady spin at {fmt_sig(trim['spin_rate_rad_s'])} rad/s: least-norm trim dipoles (arrows)")
    ax.legend(loc="upper right")
    return fig


def fig_spectrum(summary):
    fig = Figure(figsize=(6.4, 4.0))
    ax = fig.add_subplot()
    markers = "osd^v<>"
    for i, entry in enumerate(summary["levels"]):
        e = np.array(entry["design"]["designed_eigenvalues"], dtype=float).reshape(-1, 2)
        ax.scatter(e[:, 0], e[:, 1], s=14, marker=markers[i % len(markers)], label=f"designed, {entry['level']}")
    ol = np.array(summary["levels"][0]["design"]["linearization"]["open_loop_eigenvalues"], dtype=float).reshape(-1, 2)
    ax.scatter(ol[:, 0], ol[:, 1], s=18, facecolors="none", edgecolors="#333333", label="open loop (reduced)")
    ax.set_xscale("symlog", linthresh=1e-4)
    ax.set_yscale("symlog", linthresh=1e-4)
    ax.axvline(0.0, color="#999999", lw=0.8)
    ax.set_xlabel("Re λ (1/s)")
    ax.set_ylabel("Im λ (rad/s)")
    ax.set_title("Reduced loop's eigenvalues (the centre of mass's six and the dropped wheels' zeros apart)")
    ax.legend(loc="best")
    return fig


def _norms(columns, names, quantity, components, prefix="d_"):
    """|quantity| of each craft from the run CSV's columns (d_: nonlinear deviation, lin_d_: linear, u_: input)."""
    return {n: np.sqrt(sum(np.asarray(columns[f"{prefix}{n}.{quantity}{a}"], dtype=float) ** 2 for a in components))
            for n in names}


def fig_run(summary, entry, columns):
    names = summary["spacecraft"]
    t = np.asarray(columns["time_s"], dtype=float) / 3600.0
    fig = Figure(figsize=(6.4, 6.4))
    axes = fig.subplots(3, 1, sharex=True)
    position = _norms(columns, names, "drho_", "xyz")
    position_linear = _norms(columns, names, "drho_", "xyz", "lin_d_")
    theta, theta_linear = _norms(columns, names, "theta_", "123"), _norms(columns, names, "theta_", "123", "lin_d_")
    dipole = {n: np.sqrt(sum(np.asarray(columns[f"u_{n}.mu_{k}_Am2"], dtype=float) ** 2 for k in "123"))
              for n in names}
    colours = [f"C{i % 10}" for i in range(len(names))]
    for n, c in zip(names, colours):
        axes[0].plot(t, position[n], color=c, label=n)
        axes[0].plot(t, position_linear[n], color=c, ls="--", lw=0.9)
        axes[1].plot(t, theta[n], color=c)
        axes[1].plot(t, theta_linear[n], color=c, ls="--", lw=0.9)
        axes[2].plot(t, dipole[n], color=c)
    axes[0].set_ylabel("|δρ| (m)")
    axes[1].set_ylabel("|θ| (chart)")
    axes[2].set_ylabel("|μ| (A·m²)")
    axes[2].set_xlabel("t (h)")
    axes[0].legend(loc="upper right", ncol=min(5, len(names)))
    run = entry["run"]
    axes[0].set_title(f"Cost \"{entry['level']}\": {run['outcome']} (solid nonlinear, dashed linear)")
    return fig


def fig_boundary(summary):
    b = summary["boundary"]
    fig = Figure(figsize=(6.4, 3.4))
    ax = fig.add_subplot()
    seen = set()
    for trial in b["trials"]:
        colour, label = OUTCOME_STYLE.get(trial["outcome"], ("#cccccc", trial["outcome"]))
        y = trial["final_scaled_deviation"]
        ax.scatter([trial["offset_percent"]], [y if y else 1e-12], color=colour, s=16,
                   label=None if label in seen else label)
        seen.add(label)
    if b["critical_offset_percent"] is not None:
        ax.axvline(b["critical_offset_percent"], color="#d62728", lw=0.9, ls=":")
    ax.set_yscale("log")
    ax.set_xlabel("expansion at the start (% of each craft's distance from the centre of mass)")
    ax.set_ylabel("final scaled deviation")
    ax.set_title(f"Stability boundary, cost \"{b['cost_level']}\": critical expansion "
                 f"{_fmt(b['critical_offset_percent'], '%')}")
    ax.legend(loc="best")
    return fig


# --- the document -------------------------------------------------------------------------------------------------

def build(summary, figures):
    doc = Doc()
    name = summary["formation"]
    doc.h(1, f"Formation \"{name}\": {len(summary['spacecraft'])} spacecraft under LQR")
    doc.p(f"Scenario `{summary['scenario']['source']}` (SHA-256 `{summary['scenario']['sha256'][:16]}…`), emff "
          f"{summary['emff_version']}. How each number is computed: docs/n-craft-control.md.")
    if summary.get("partial"):
        doc.p("**Partial report.** " + "; ".join(f"{f['part']}: {f['message']}" for f in summary["failures"]))

    trim = summary["levels"][0]["design"]["trim"] if summary["levels"] else None
    if trim:
        doc.h(2, "Steady spin")
        doc.p(f"Spin {_fmt(trim['spin_rate_rad_s'], 'rad/s')}; {trim['dipole_solution']} ({trim['starts_at_minimum']} "
              f"of {trim['starts']} starts at the minimum); force residual {_fmt(trim['force_residual'])}, torque "
              f"residual {_fmt(trim['torque_residual'])}, relative-equilibrium residual "
              f"{_fmt(trim['relative_equilibrium_residual'])}.")
        doc.table(["craft", "place (m, G)", "|μ| (A·m²)", "wheel rates (rad/s)", "motor torques (N·m)"],
                  [[c["name"], ", ".join(fmt_sig(v) for v in c["position_m"]), fmt_sig(c["dipole_magnitude_Am2"]),
                    ", ".join(fmt_sig(v) for v in c["wheel_rate_rad_s"]),
                    ", ".join(fmt_sig(v) for v in c["motor_torque_Nm"])] for c in trim["spacecraft"]])
    for key, caption in figures:
        if key == "layout":
            doc.figure("layout", "figures/layout.png", "figures/layout.svg", caption, figures[(key, caption)])

    doc.h(2, "Designs")
    rows = []
    for entry in summary["levels"]:
        d = entry["design"]
        designed = np.array(d["designed_eigenvalues"], dtype=float).reshape(-1, 2)
        rows.append([entry["level"], str(d["linearization"]["reduced_state_count"]),
                     "yes" if d["controllability"]["controllable"] else "**no**",
                     _fmt(d["controllability"]["smallest_pbh_margin"]), _fmt(d["riccati_relative_residual"]),
                     _fmt(d["accounting_error"]), _fmt(float(designed[:, 0].max()), "1/s")])
    doc.table(["cost", "reduced states", "controllable (scaled PBH)", "smallest PBH margin", "Riccati residual",
               "accounting error", "slowest designed Re λ"], rows)

    doc.h(2, "Closed loop from the scenario's start")
    rows = []
    for entry in summary["levels"]:
        r = entry["run"]
        rows.append([entry["level"], r["outcome"], _fmt(r["diverged_at_s"], "s"), r["first_failing_bound"] or "—",
                     _fmt(r["settling_time_s"], "s"), _fmt(r["final_scaled_deviation"]),
                     _fmt(r["max_nonlinear_minus_linear"]), _fmt(r["angular_momentum_Nms"]["residual"], "N·m·s"),
                     str(r["statistics"]["steps"])])
    doc.table(["cost", "verdict", "diverged at", "first bound", "settling time", "final scaled deviation",
               "nonlinear − linear", "momentum budget residual", "steps"], rows)

    doc.h(2, "Stability boundary")
    b = summary.get("boundary")
    if b:
        changes = ", ".join(f"{fmt_sig(t['at_percent'])} % ({t['below']} → {t['above']})" for t in b["transitions"])
        doc.p(f"Along the expansion about the centre of mass at cost \"{b['cost_level']}\", from "
              f"{fmt_sig(b['low_percent'])} % to {fmt_sig(b['high_percent'])} % (the first bound, "
              f"{b['reach_bound']}, at ±{fmt_sig(b['reach_percent'])} %), grid {fmt_sig(b['grid_step_percent'])} %, "
              f"precision {fmt_sig(b['precision_percent'])} %: {len(b['trials'])} runs. Critical expansion "
              f"**{_fmt(b['critical_offset_percent'], '%')}**; verdict changes: {changes or 'none'}.")
    else:
        doc.p("Not computed (see above).")
    for (key, caption), png in figures.items():
        if key != "layout":
            doc.figure(key, f"figures/{key}.png", f"figures/{key}.svg", caption, png)
    return doc, f"emff: formation {name}"


def render(out, log=print):
    out = pathlib.Path(out)
    summary = load_json(out / "summary.json")
    if summary.get("kind") != "formation_report":
        raise InputError(f"{out / 'summary.json'} is not a formation report (\"kind\": \"formation_report\")")
    for key in ("formation", "spacecraft", "levels", "boundary", "scenario", "emff_version"):
        _need(summary, key, out / "summary.json")
    draws = []
    if summary["levels"]:
        draws.append((("layout", "The steady spin: each craft's place and trim dipole."), lambda: fig_layout(summary)))
        draws.append((("spectrum", "Designed and open-loop eigenvalues of the reduced loop, every cost level."),
                      lambda: fig_spectrum(summary)))
    for entry in summary["levels"]:
        columns = read_csv(out / entry["run_csv"])
        draws.append(((f"run_{entry['level']}", f"The closed loop from the scenario's start, cost "
                       f"\"{entry['level']}\": each craft's position and attitude deviation (nonlinear solid, "
                       f"linear dashed) and its dipole."),
                      lambda e=entry, c=columns: fig_run(summary, e, c)))
    if summary["boundary"]:
        draws.append((("boundary", "Every trial of the boundary scan, coloured by its verdict."),
                      lambda: fig_boundary(summary)))
    figures, files = {}, {}
    for (key, caption), draw in draws:
        png, svg = render_figure(lambda _ctx, d=draw: d(), None)
        figures[(key, caption)] = png
        files[out / "figures" / f"{key}.png"] = png
        files[out / "figures" / f"{key}.svg"] = svg
    doc, title = build(summary, figures)
    files[out / "report.md"] = to_markdown(doc).encode("utf-8")
    files[out / "report.html"] = to_html(doc, title).encode("utf-8")
    for path, data in files.items():
        atomic.write_bytes(path, data)
    log(f"emff_report.formation_report: wrote {len(figures)} figures, {out / 'report.md'} and {out / 'report.html'}")
    return list(files)


def main(argv=None):
    import argparse

    parser = argparse.ArgumentParser(prog="python3 -m emff_report.formation_report",
                                     description="Render a formation report folder written by emff reproduce.")
    parser.add_argument("out", metavar="OUT")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    try:
        render(args.out, log=(lambda *_: None) if args.quiet else print)
    except InputError as e:
        print(f"emff_report.formation_report: error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
