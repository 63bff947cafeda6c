"""The report's figures (paper Figs. 4-12 and the stability boundary), each drawn from emff's data folder.

Each figure function takes a Context and returns a matplotlib Figure; no pyplot state is used. `render_figure`
draws one under a fixed style and returns its PNG and SVG bytes (deterministic: fixed fonts, fixed SVG hash salt,
no date in the SVG metadata).
"""
import io
import math

import matplotlib

matplotlib.use("Agg")
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402
from matplotlib.ticker import ScalarFormatter  # noqa: E402
import numpy as np  # noqa: E402

from .inputs import STATE_NAMES, INPUT_NAMES, InputError, as_float, order_levels, read_csv  # noqa: E402

PNG_DPI = 130

STYLE = {
    "font.family": "DejaVu Sans",
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "axes.grid": True,
    "grid.alpha": 0.35,
    "grid.linewidth": 0.6,
    "legend.fontsize": 8,
    "legend.framealpha": 0.9,
    "lines.linewidth": 1.3,
    "savefig.facecolor": "white",
    "figure.facecolor": "white",
    "svg.hashsalt": "emff-report",
    "svg.fonttype": "path",
    "path.simplify": True,
}

LEVEL_STYLE = {
    "cheap": {"color": "#d62728", "marker": "o"},
    "reasonable": {"color": "#1f77b4", "marker": "s"},
    "expensive": {"color": "#2ca02c", "marker": "^"},
}
_EXTRA_COLORS = ("#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")

POLE_CLASS_STYLE = {
    "unstable real": {"color": "#d62728", "marker": "x", "s": 70},
    "stable real": {"color": "#1f77b4", "marker": "x", "s": 70},
    "imaginary axis": {"color": "#000000", "marker": "x", "s": 55},
    "zero": {"color": "#7f7f7f", "marker": "o", "s": 60, "facecolors": "none"},
}

NONLINEAR_COLOR = "#1f77b4"
LINEAR_COLOR = "#ff7f0e"

# Paper notation of every name emff writes: the 18 states (and the two RW-3 rates) and the 12 inputs.
_SYMBOL = {"r": ("r", "r"), "phi": (r"\phi", "φ"), "psi": (r"\psi", "ψ"), "alpha1": (r"\alpha_1", "α1"),
           "alpha2": (r"\alpha_2", "α2"), "alpha3": (r"\alpha_3", "α3"), "beta1": (r"\beta_1", "β1"),
           "beta2": (r"\beta_2", "β2"), "beta3": (r"\beta_3", "β3"), "delta3": (r"\delta_3", "δ3"),
           "epsilon3": (r"\varepsilon_3", "ε3")}


def _split(name):
    """('alpha3', True) for 'alpha3_dot'; the base must be a known symbol."""
    base, dot = (name[:-4], True) if name.endswith("_dot") else (name, False)
    return base, dot


def state_label(name):
    """Paper notation for a state deviation, e.g. alpha3_dot -> $\\Delta\\dot{\\alpha}_3$, and its unit."""
    base, dot = _split(name)
    tex, _ = _SYMBOL.get(base, (base, base))
    if dot:
        head, _, index = tex.partition("_")
        tex = r"\dot{%s}" % head + (f"_{index}" if index else "")
    unit = ("m/s" if dot else "m") if base == "r" else ("rad/s" if dot else "rad")
    return r"$\Delta %s$" % tex, unit


def input_label(name):
    """Paper notation for an actuator signal, e.g. mu_A1 -> $\\mu_{A1}$ [A·m²], T_Bm3 -> $T_{Bm3}$ [N·m]."""
    if name.startswith("mu_"):
        return r"$\mu_{%s}$" % name[3:], "A·m²"
    if name.startswith("T_"):
        return r"$T_{%s}$" % name[2:], "N·m"
    return name, ""


def dof_label(name):
    """Plain-text label of a state name for titles, e.g. alpha3 -> Δα3, alpha3_dot -> Δα̇3."""
    if not name:
        return "—"
    base, dot = _split(name)
    if base not in _SYMBOL:
        return name
    text = _SYMBOL[base][1]
    return "Δ" + (text[0] + "\u0307" + text[1:] if dot else text)


def attitude_text(deviation):
    """The non-zero entries of an initial-deviation object, e.g. 'Δα1 = 0.01 rad, Δβ2 = -0.01 rad'."""
    if not isinstance(deviation, dict):
        return "an attitude error"
    parts = []
    for name, value in deviation.items():
        v = as_float(value)
        if math.isfinite(v) and v != 0:
            _, unit = state_label(name) if name in STATE_NAMES else (name, "rad/s")
            parts.append(f"{dof_label(name)} = {fmt_sig(v)} {unit}")
    return ", ".join(parts) or "no attitude error"


def run_status(run):
    """One line on a run's verdict (summary.json runs[] entry), for captions and tables."""
    if run is None:
        return "no run entry in summary.json"
    outcome = run.get("outcome")
    div_t = as_float(run.get("diverged_at_s"))
    if outcome == "diverged" or (outcome is None and math.isfinite(div_t)):
        return f"nonlinear loop diverged at t = {fmt_sig(div_t)} s, first in {dof_label(run.get('first_failing_dof'))}"
    if outcome == "unstable_equilibrium":
        return "nonlinear loop settled on an equilibrium whose closed loop is unstable: not converged"
    if outcome == "converged" or (outcome is None and run.get("converged")):
        return "nonlinear loop converged (to a closed-loop-stable equilibrium)"
    if outcome == "not_settled":
        return "nonlinear loop did not settle within the horizon"
    return f"nonlinear loop: {outcome or 'unknown outcome'}"


def level_style(level, i=0):
    return LEVEL_STYLE.get(level, {"color": _EXTRA_COLORS[i % len(_EXTRA_COLORS)], "marker": "D"})


def fmt_sig(x, sig=4):
    """A number with `sig` significant digits: plain for 1e-2 <= |x| < 1e5, else mantissa e exponent."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—" if x is None else str(x)
    if x == 0:
        return "0"
    e = math.floor(math.log10(abs(x)))
    if -2 <= e < 5:
        digits = max(sig - 1 - e, 0)
        s = f"{x:.{digits}f}"
        if "." in s:
            s = s.rstrip("0").rstrip(".")
        return s
    m = f"{x / 10**e:.{sig - 1}f}".rstrip("0").rstrip(".")
    if m in ("10", "-10"):
        m, e = m[:-1], e + 1
    return f"{m}e{e}"


# ----------------------------------------------------------------------------------------------------------
# Pole maps (Figs. 4 and 5)
# ----------------------------------------------------------------------------------------------------------

def _symlog_threshold(values):
    """Linear threshold for a symlog pole map: the decade below the smallest magnitude that is not numerical
    noise (not below 1e-7 of the largest), so poles from 1e-4 to 10 1/s are all on a log scale."""
    mags = np.abs(np.asarray(values, dtype=float))
    mags = mags[np.isfinite(mags) & (mags > 0)]
    if mags.size == 0:
        return 1e-3, 1.0
    big = mags.max()
    sig = mags[mags > 1e-7 * big]
    lo = sig.min()
    thresh = 10.0 ** math.floor(math.log10(lo))
    if thresh >= big:
        thresh = big / 10
    top = 10.0 ** math.ceil(math.log10(big * 1.5))
    return thresh, top


def _setup_pole_axes(ax, thresh, top):
    ax.set_xscale("symlog", linthresh=thresh, linscale=0.6)
    ax.set_yscale("symlog", linthresh=thresh, linscale=0.6)
    ax.set_xlim(-top, top)
    ax.set_ylim(-top, top)
    ax.axhline(0, color="0.3", lw=0.8, zorder=1)
    ax.axvline(0, color="0.3", lw=0.8, zorder=1)
    ax.axvspan(0, top, color="#d62728", alpha=0.05, zorder=0)
    ax.set_xlabel("real part Re λ [1/s]  (symmetric log scale)")
    ax.set_ylabel("imaginary part Im λ [rad/s]  (symmetric log scale)")
    ax.text(0.98, 0.02, f"linear within ±{fmt_sig(thresh)}", transform=ax.transAxes, ha="right", va="bottom",
            fontsize=7, color="0.35")


def _distinct(eigs, rel=1e-3):
    """Distinct eigenvalues (upper half-plane representatives) with their multiplicity, conjugates merged."""
    out = []
    for z in sorted(eigs, key=lambda z: (abs(z), z.real, z.imag)):
        w = complex(z.real, abs(z.imag))
        for item in out:
            if abs(item[0] - w) <= rel * max(abs(w), 1e-12) + 1e-12:
                item[1] += 1
                break
        else:
            out.append([w, 1])
    return out


def _mult(n):
    return f" ×{n}" if n > 1 else ""


def fig_open_loop(ctx):
    data = read_csv(ctx.data("open_loop_eigenvalues.csv"), required=("re", "im", "class"))
    re_, im_ = data["re"], data["im"]
    cls = data["class"] if isinstance(data["class"], list) else [str(c) for c in data["class"]]
    fig = Figure(figsize=(10.5, 6.2))
    ax = fig.add_axes([0.09, 0.1, 0.55, 0.78])
    thresh, top = _symlog_threshold(np.r_[re_, im_])
    _setup_pole_axes(ax, thresh, top)
    classes = list(dict.fromkeys(cls))
    extra = iter(_EXTRA_COLORS)
    lines = []
    for c in classes:
        sel = np.array([k == c for k in cls])
        st = dict(POLE_CLASS_STYLE.get(c) or {"color": next(extra, "k"), "marker": "+", "s": 60})
        face = st.pop("facecolors", None)
        kw = {"facecolors": face, "edgecolors": st["color"]} if face else {"c": st["color"]}
        ax.scatter(re_[sel], im_[sel], marker=st["marker"], s=st["s"], linewidths=1.5, zorder=3,
                   label=f"{c} ({int(sel.sum())})", **kw)
    fig.legend(*ax.get_legend_handles_labels(), loc="lower left", bbox_to_anchor=(0.67, 0.1),
               title="class (count)")
    ax.set_title("Open-loop eigenvalues of the linearized two-craft model")
    lines += ["Distinct eigenvalues λ [1/s]", "(×n: n eigenvalues / pairs)", ""]
    for c in classes:
        sel = np.array([k == c for k in cls])
        eigs = [complex(a, b) for a, b in zip(re_[sel], im_[sel])]
        if c == "zero":
            lines.append(f"0{_mult(len(eigs))}  (|λ| ≤ {fmt_sig(max(abs(z) for z in eigs), 2)})  [{c}]")
            continue
        for w, n in _distinct(eigs):
            if c == "imaginary axis":
                s, n = f"±{fmt_sig(w.imag)} i", max(n // 2, 1)
            elif abs(w.imag) > 1e-7 * abs(w):
                s, n = f"{fmt_sig(w.real)} ± {fmt_sig(w.imag)} i", max(n // 2, 1)
            else:
                s = f"{'+' if w.real > 0 else ''}{fmt_sig(w.real)}"
            lines.append(f"{s}{_mult(n)}  [{c}]")
    fig.text(0.67, 0.88, "\n".join(lines), va="top", ha="left", fontsize=8, family="DejaVu Sans Mono")
    fig.suptitle("Fig. 4 — open-loop pole map", fontsize=12, x=0.09, ha="left")
    fig.text(0.09, 0.935, f"scenario: {ctx.summary['scenario'].get('source', '?')}", fontsize=8, color="0.35")
    return fig


def fig_closed_loop(ctx):
    cl = read_csv(ctx.data("closed_loop_eigenvalues.csv"), required=("cost_level", "re", "im"),
                    text=("cost_level",))
    ol = read_csv(ctx.data("open_loop_eigenvalues.csv"), required=("re", "im"))
    lev = cl["cost_level"]
    fig = Figure(figsize=(10.5, 6.2))
    ax = fig.add_axes([0.09, 0.1, 0.6, 0.78])
    thresh, top = _symlog_threshold(np.r_[cl["re"], cl["im"], ol["re"], ol["im"]])
    _setup_pole_axes(ax, thresh, top)
    ax.scatter(ol["re"], ol["im"], marker="x", s=45, c="0.6", linewidths=1.2, zorder=2,
               label=f"open loop ({len(ol['re'])})")
    lines = ["Slowest closed-loop pole", "max Re λ [1/s]", ""]
    for i, level in enumerate(order_levels(lev)):
        sel = np.array([v == level for v in lev])
        st = level_style(level, i)
        ax.scatter(cl["re"][sel], cl["im"][sel], marker=st["marker"], s=40, facecolors="none",
                   edgecolors=st["color"], linewidths=1.3, zorder=3, label=f"{level} ({int(sel.sum())})")
        if sel.any():
            worst = float(np.max(cl["re"][sel]))
            lines.append(f"{level:<11s}{fmt_sig(worst)}")
            if worst >= 0:
                lines[-1] += "  NOT STABLE"
    fig.legend(*ax.get_legend_handles_labels(), loc="lower left", bbox_to_anchor=(0.72, 0.1),
               title="LQR cost level (count)")
    ax.set_title("Closed-loop eigenvalues of A − BK for the three LQR designs")
    fig.text(0.72, 0.88, "\n".join(lines), va="top", ha="left", fontsize=8.5, family="DejaVu Sans Mono")
    fig.suptitle("Fig. 5 — open-loop (grey) and closed-loop eigenvalues", fontsize=12, x=0.09, ha="left")
    return fig


# ----------------------------------------------------------------------------------------------------------
# Time responses (Figs. 6-11)
# ----------------------------------------------------------------------------------------------------------

def _time_unit(t_end):
    """(unit, seconds per unit) for a time axis ending at t_end seconds."""
    if t_end >= 2 * 3600:
        return "h", 3600.0
    if t_end >= 20 * 60:
        return "min", 60.0
    return "s", 1.0


SETTLE_FRACTION = 0.02  # a signal is settled once it stays within 2 % of its largest excursion from its final value
SETTLE_MARGIN = 1.5     # the plotted window is this many times the last settling time
FULL_WINDOW = 0.5       # show the whole run when the window would cover more than half of it anyway


def settle_window(t, series):
    """End time of the plotted window: SETTLE_MARGIN × the time after which every series stays within
    SETTLE_FRACTION of its largest excursion from its final value; None when the whole run should be shown."""
    if len(t) < 3:
        return None
    last = 0.0
    for y in series:
        y = np.asarray(y, dtype=float)
        ok = np.isfinite(y)
        if ok.sum() < 2:
            continue
        dev = np.abs(y - y[ok][-1])
        peak = np.nanmax(dev)
        if peak == 0:
            continue
        idx = np.nonzero(dev > SETTLE_FRACTION * peak)[0]
        if idx.size:
            last = max(last, float(t[min(idx[-1] + 1, len(t) - 1)]))
    end = float(t[-1])
    if last <= 0 or SETTLE_MARGIN * last >= FULL_WINDOW * end:
        return None
    step = 10.0 ** math.floor(math.log10(SETTLE_MARGIN * last))
    return min(math.ceil(SETTLE_MARGIN * last / step) * step, end)


LIMIT_COLOR = "#9467bd"  # not the linear loop's orange


def _sci_formatter():
    f = ScalarFormatter(useMathText=True)
    f.set_powerlimits((-3, 4))
    return f


def fig_response(ctx, spec):
    """States (9 DOF deviations) or inputs (12 actuator signals) of one run: nonlinear solid, linear dashed."""
    kind, offset, level, start = spec["signals"], spec["offset_percent"], spec["cost_level"], spec["start"]
    path, run = ctx.out / spec["csv"], ctx.run(level, offset, start)
    names = STATE_NAMES[:9] if kind == "states" else INPUT_NAMES
    prefix = "d_" if kind == "states" else "u_"
    cols = [prefix + n for n in names]
    data = read_csv(path, required=["time_s"] + cols)
    have_lin = all(("lin_" + c) in data for c in cols)
    series = [data[c] for c in cols] + ([data["lin_" + c] for c in cols] if have_lin else [])
    window = settle_window(data["time_s"], series)
    t_all = data["time_s"]
    if window is not None:
        # One sample past the window so that lines reach the right edge.
        keep = np.arange(len(t_all)) <= np.searchsorted(t_all, window, side="right")
    else:
        keep = np.ones(len(t_all), dtype=bool)
    t_end = float(t_all[-1]) if len(t_all) else 0.0
    unit, scale = _time_unit(window if window is not None else t_end)
    t = t_all[keep] / scale
    nrows, ncols = (3, 3) if kind == "states" else (4, 3)
    fig = Figure(figsize=(11, 7.6 if kind == "states" else 9.2))
    axes = fig.subplots(nrows, ncols, sharex=True, squeeze=False)
    div_t = as_float(run.get("diverged_at_s")) if run else math.nan
    failing = (run or {}).get("first_failing_dof")
    # The actuators' limits as the run used them: drawn on the inputs they clamp.
    limits = (((run or {}).get("plant") or {}).get("limits")) or {}
    drew_limit = False
    for k, (name, col) in enumerate(zip(names, cols)):
        ax = axes[k // ncols][k % ncols]
        label, u = state_label(name) if kind == "states" else input_label(name)
        ax.plot(t, data[col][keep], color=NONLINEAR_COLOR, ls="-", zorder=3)
        if have_lin:
            ax.plot(t, data["lin_" + col][keep], color=LINEAR_COLOR, ls="--", zorder=4)
        limit = None
        if kind != "states":
            limit = limits.get("dipole_Am2") if name.startswith("mu") else limits.get("torque_Nm")
        if limit is not None:
            for sign in (1, -1):
                ax.axhline(sign * float(limit), color=LIMIT_COLOR, ls="-.", lw=1.0, zorder=2)
            drew_limit = True
        if window is not None:
            ax.set_xlim(0, window / scale)
        if not np.any(data[col]) and not (have_lin and np.any(data["lin_" + col])):
            ax.text(0.5, 0.62, "≡ 0 (nonlinear and linear)", transform=ax.transAxes, ha="center", fontsize=8,
                    color="0.35")
        ax.set_title(label, pad=3)
        ax.set_ylabel(f"[{u}]")
        ax.yaxis.set_major_formatter(_sci_formatter())
        if math.isfinite(div_t):
            ax.axvline(div_t / scale, color="#d62728", ls=":", lw=1.2, zorder=5)
        if kind == "states" and failing == name:
            for s in ax.spines.values():
                s.set_edgecolor("#d62728")
                s.set_linewidth(1.8)
        if k // ncols == nrows - 1:
            ax.set_xlabel(f"time [{unit}]")
    handles = [Line2D([], [], color=NONLINEAR_COLOR, ls="-", label="nonlinear closed loop")]
    if have_lin:
        handles.append(Line2D([], [], color=LINEAR_COLOR, ls="--", label="linearized closed loop"))
    if math.isfinite(div_t):
        handles.append(Line2D([], [], color="#d62728", ls=":", label="nonlinear divergence"))
    if drew_limit:
        handles.append(Line2D([], [], color=LIMIT_COLOR, ls="-.", label="actuator limit (the linear loop is not clamped)"))
    fig.legend(handles=handles, loc="upper right", ncol=len(handles), bbox_to_anchor=(0.99, 0.94))
    what = "state response: deviations from the nominal spin" if kind == "states" else \
        "actuator response: applied dipoles and wheel-motor torques (actual values)"
    head = f"Fig. {spec['number']} — " if spec.get("number") else ""
    start_text = f"{fmt_sig(offset)} % initial Δr"
    if start == "attitude":
        start_text += " and " + attitude_text(ctx.summary.get("attitude_error"))
    fig.suptitle(f"{head}{start_text}, “{level}” LQR: {what}", fontsize=11.5, x=0.01, ha="left", y=0.995)
    status = run_status(run)
    if run is not None and math.isfinite(div_t) and kind == "states" and failing in names:
        status += " (red frame)"
    peaks = []
    if run and run.get("peak_dipole_Am2") is not None:
        peaks.append(f"peak |μ| = {fmt_sig(as_float(run['peak_dipole_Am2']), 3)} A·m²")
    if run and run.get("peak_torque_Nm") is not None:
        peaks.append(f"peak |T| = {fmt_sig(as_float(run['peak_torque_Nm']), 3)} N·m")
    notes = [] if have_lin else ["no linear columns in the CSV"]
    if window is not None:
        tu, ts = _time_unit(t_end)
        notes.append(f"first {fmt_sig(window / scale, 3)} {unit} of {fmt_sig(t_end / ts, 3)} {tu} shown "
                     f"(settled afterwards)")
    sub = "; ".join([status] + peaks + notes)
    fig.text(0.01, 0.962, sub, ha="left", va="center", fontsize=9,
             color="#d62728" if math.isfinite(div_t) else "0.2")
    fig.subplots_adjust(left=0.07, right=0.985, bottom=0.07, top=0.865 if kind == "states" else 0.875,
                        hspace=0.42, wspace=0.3)
    return fig


def fig_near_field_error(ctx):
    """The far field's relative force error against the exact coils, over the separation."""
    data = read_csv(ctx.data("near_field_error.csv"),
                    required=["separation_m", "axial_force_error", "equatorial_force_error"])
    near = ctx.summary["sizing"].get("near_field") or {}
    radius = as_float(near.get("coil_radius_m"))
    fig = Figure(figsize=(8.5, 5.2))
    ax = fig.subplots()
    d = data["separation_m"]
    ax.plot(d, 100 * data["axial_force_error"], color=NONLINEAR_COLOR, lw=1.8,
            label="axial: both dipoles along the line of centres (the trim)")
    ax.plot(d, 100 * data["equatorial_force_error"], color=LINEAR_COLOR, lw=1.5, ls="--",
            label="side by side: parallel dipoles across the line")
    ax.set_xscale("log")
    ax.set_yscale("log")
    for c in near.get("crossings", []):
        fraction = as_float(c.get("fraction"))
        s = as_float(c.get("axial_separation_over_radius")) * radius
        ax.axhline(100 * fraction, color="0.6", lw=0.7, ls=":")
        if math.isfinite(s):
            ax.plot([s], [100 * fraction], marker="o", ms=5, color=NONLINEAR_COLOR, zorder=5)
            ax.annotate(f"{fmt_sig(100 * fraction)} % at {fmt_sig(s, 3)} m", xy=(s, 100 * fraction), xytext=(6, 4),
                        textcoords="offset points", fontsize=8.5, color="0.2")
    ax.axvline(15.0, color="#d62728", ls="-.", lw=1.0, label="the paper's separation, 15 m")
    ax.set_xlabel("separation d between the craft's centres [m]")
    ax.set_ylabel("|F_far − F_coils| / |F_far| [%]")
    ax.set_title(f"Where the point dipoles fail: coils of R = {fmt_sig(radius)} m "
                 f"(the error falls as 5 (R/d)² on the axis)", fontsize=10.5)
    ax.grid(True, which="minor", alpha=0.15)
    ax.legend(loc="upper right", fontsize=9)
    fig.subplots_adjust(left=0.1, right=0.98, bottom=0.11, top=0.92)
    return fig


# ----------------------------------------------------------------------------------------------------------
# Coil sizing (Fig. 12) and stability boundary
# ----------------------------------------------------------------------------------------------------------

def fig_coil_force(ctx):
    path = ctx.data("coil_force_vs_separation.csv")
    curves = ctx.summary["sizing"]["curves"]
    data = read_csv(path, required=["separation_m"] + [c["column"] for c in curves])
    ex = ctx.worked_example()
    groups = {}
    for c in curves:
        groups.setdefault(float(c["technology_factor"]), []).append((float(c["McRc_kg_m"]), c["column"]))
    groups = {k: sorted(v) for k, v in sorted(groups.items())}
    d = data["separation_m"]
    all_mcrc = sorted({m for v in groups.values() for m, _ in v})
    cmap = matplotlib.colormaps["viridis"]
    color = {m: cmap(0.85 * i / max(len(all_mcrc) - 1, 1)) for i, m in enumerate(all_mcrc)}
    techs = list(groups)
    fig = Figure(figsize=(11, 5.2))
    axes = fig.subplots(1, len(techs), sharey=True, squeeze=False)[0]
    f_ex = as_float(ex.get("force_N"))
    mcrc_ex = as_float(ex.get("McRc_kg_m"))
    sep_ex = {1.0: as_float(ex.get("separation_today_m")), 3.0: as_float(ex.get("separation_3x_m"))}
    for i, (tech, ax) in enumerate(zip(techs, axes)):
        for mcrc, col in groups[tech]:
            f = data[col]
            ok = (d > 0) & (f > 0)
            lw = 2.2 if math.isclose(mcrc, mcrc_ex) else 1.3
            ax.plot(d[ok], f[ok], color=color[mcrc], lw=lw, label=f"$M_cR_c$ = {fmt_sig(mcrc)} kg·m")
        ax.set_xscale("log")
        ax.set_yscale("log")
        letter = "abcdefgh"[i]
        tech_value = as_float(ex.get("technology_A_m_per_kg"))
        today = f"today's HTS wire ($I_c/\\rho_c$ = {fmt_sig(tech_value)} A·m/kg)" if math.isfinite(tech_value) \
            else "today's HTS wire"
        name = today if tech == 1 else \
            f"{fmt_sig(tech)}× better wire ($I_c/\\rho_c$ × {fmt_sig(tech)})"
        ax.set_title(f"{letter}) {name}")
        ax.set_xlabel("separation distance d [m]")
        if i == 0:
            ax.set_ylabel("axial force F [N]")
        ax.grid(True, which="minor", alpha=0.15)
        s = sep_ex.get(tech, math.nan)
        if math.isfinite(s) and math.isfinite(f_ex):
            ax.axhline(f_ex, color="0.4", ls="--", lw=0.9)
            ax.plot([s], [f_ex], marker="o", ms=16, mfc="none", mec="#d62728", mew=2, zorder=5)
            ax.annotate(f"{fmt_sig(f_ex * 1e3)} mN at d = {fmt_sig(s, 3)} m\n($M_cR_c$ = {fmt_sig(mcrc_ex)} kg·m)",
                        xy=(s, f_ex), xytext=(-14, -48), textcoords="offset points", fontsize=8.5, ha="right",
                        color="#d62728", arrowprops={"arrowstyle": "-", "color": "#d62728", "lw": 0.8},
                        bbox={"boxstyle": "round,pad=0.25", "fc": "white", "ec": "#d62728", "lw": 0.6})
        ax.legend(title="coil design (mass × radius)", loc="upper right")
    fig.suptitle("Fig. 12 — axial force between two aligned coils vs separation (Eq. 83); worked example circled",
                 fontsize=11.5, x=0.01, ha="left")
    fig.subplots_adjust(left=0.07, right=0.985, bottom=0.11, top=0.88, wspace=0.08)
    return fig


VERDICT_STYLE = {
    "converged": {"color": "#2ca02c", "marker": "o", "label": "converged"},
    "diverged": {"color": "#d62728", "marker": "x", "label": "diverged"},
    "unstable_equilibrium": {"color": "#9467bd", "marker": "D", "label": "settled on an unstable equilibrium"},
    "not_settled": {"color": "#7f7f7f", "marker": "s", "label": "unresolved: not settled"},
    "step_limit": {"color": "#7f7f7f", "marker": "^", "label": "unresolved: step limit"},
    "time_limit": {"color": "#7f7f7f", "marker": "<", "label": "unresolved: wall-time limit"},
    "solver_failure": {"color": "#000000", "marker": "v", "label": "unresolved: solver failure"},
    "limit_exceeded": {"color": "#e377c2", "marker": "P", "label": "a limit made a criterion"},
}

# A failing point of a map by its cause (docs/simulation.md, "Causes"), where its record names one.
CAUSE_STYLE = {
    "runaway": {"color": "#d62728", "label": "fails: runaway"},
    "collision": {"color": "#67000d", "label": "fails: collision"},
    "escape": {"color": "#bcbd22", "label": "fails: escape"},
    "unstable_equilibrium": {"color": "#9467bd", "label": "fails: unstable final equilibrium"},
    "saturation": {"color": "#8c564b", "label": "fails: actuator saturation"},
    "criterion": {"color": "#e377c2", "label": "fails: a limit made a criterion"},
}


def fig_boundary(ctx):
    """One panel per design: every trial of the scan by verdict, the transitions, the critical offset, and the
    offsets whose final equilibrium is predicted closed-loop stable (shaded)."""
    levels = ctx.boundary_levels()
    n = max(len(levels), 1)
    fig = Figure(figsize=(11, 1.0 + 1.55 * n))
    axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
    seen = set()
    lo_all, hi_all = -90.0, 90.0
    for ax, level in zip(axes, levels):
        b = ctx.summary["boundary"].get(level, {}) or {}
        data = read_csv(ctx.data(f"boundary_{level}.csv"), required=("offset_percent", "outcome"), text=("outcome",))
        x = data["offset_percent"]
        outcome = data["outcome"]
        lo_all, hi_all = as_float(b.get("low_percent")), as_float(b.get("high_percent"))
        ax.axvspan(35, 40, color="0.88", zorder=0, label=None if "paper" in seen else "paper: 35 % converges, 40 % not")
        seen.add("paper")
        for a, c in (b.get("prediction", {}) or {}).get("stable_intervals_percent", []) or []:
            ax.fill_between([a, c], -0.45, -0.15, color="#2ca02c", alpha=0.25, lw=0, zorder=1,
                            label=None if "pred" in seen else "prediction: final equilibrium stable")
            seen.add("pred")
        for key, st in VERDICT_STYLE.items():
            sel = np.array([o == key for o in outcome])
            if sel.any():
                ax.scatter(x[sel], np.zeros(int(sel.sum())), marker=st["marker"], s=34, c=st["color"], zorder=3,
                           linewidths=1.4, label=None if key in seen else st["label"])
                seen.add(key)
        for t in b.get("transitions", []) or []:
            ax.axvline(as_float(t.get("at_percent")), color="0.35", lw=0.8, ls=":", zorder=2)
        crit = as_float(b.get("critical_offset_percent"))
        if math.isfinite(crit):
            ax.axvline(crit, color="k", lw=2.0, zorder=4, label=None if "crit" in seen else "critical offset")
            seen.add("crit")
            how = b.get("failure_outcome") or ""
            detail = " ".join(dof_label(d) for d in (b.get("first_failing_dof") or b.get("unstable_mode_dofs") or
                                                     "").split())
            ax.annotate(f"{fmt_sig(crit)} % ({how.replace('_', ' ')}{' in ' + detail if detail else ''})",
                        xy=(crit, 0.25), xytext=(5, 0), textcoords="offset points", fontsize=8, va="bottom")
        else:
            ax.text(0.99, 0.8, "no outward offset fails in range", transform=ax.transAxes, ha="right", fontsize=8)
        ax.set_ylim(-0.6, 0.8)
        ax.set_yticks([])
        ax.set_ylabel(level, rotation=0, ha="right", va="center", fontsize=9)
        ax.grid(True, axis="x")
    if math.isfinite(lo_all) and math.isfinite(hi_all):
        axes[-1].set_xlim(lo_all - 2, hi_all + 2)
    axes[-1].set_xlabel("initial radial offset Δr(0) [% of r0]  (negative: inward)")
    handles, labels = [], []
    for ax in axes:
        h, lab = ax.get_legend_handles_labels()
        handles += h
        labels += lab
    fig.legend(handles, labels, loc="lower center", ncol=4, frameon=False, fontsize=7.5)
    fig.suptitle("Stability boundary: the scan of every design (trials by verdict, transitions dotted), beside "
                 "the final-equilibrium prediction", fontsize=11, x=0.01, ha="left")
    fig.subplots_adjust(left=0.11, right=0.985, top=0.9, bottom=0.1 + 0.12 / n * 3, hspace=0.15)
    return fig


def fig_roa(ctx):
    """One panel per design: the verdict of every grid point over the initial Δr (% of r0) and Δα1, as cells, a
    failing point coloured by its cause; the nominal marked."""
    levels = ctx.roa_levels()
    n = max(len(levels), 1)
    fig = Figure(figsize=(3.6 * n + 0.8, 3.6))
    axes = fig.subplots(1, n, sharey=True, squeeze=False)[0]
    seen = set()
    for ax, level in zip(axes, levels):
        m = ctx.summary["roa"][level]
        r0 = as_float(m.get("r0_m"))
        y_name = m["y"]["name"]
        data = read_csv(ctx.out / m["csv"], required=("r_m", f"{y_name}_rad", "outcome"),
                        text=("outcome", "cause_kind"))
        xs = 100.0 * data["r_m"] / r0
        ys = data[f"{y_name}_rad"]
        ux, uy = np.unique(xs), np.unique(ys)
        dx = (ux[1] - ux[0]) / 2 if len(ux) > 1 else 1.0
        dy = (uy[1] - uy[0]) / 2 if len(uy) > 1 else 0.01
        causes = data["cause_kind"] if "cause_kind" in data else [""] * len(xs)
        for x, y, outcome, cause in zip(xs, ys, data["outcome"], causes):
            key = cause if cause in CAUSE_STYLE and outcome != "converged" else outcome
            st = CAUSE_STYLE.get(key) or VERDICT_STYLE.get(key, {"color": "#cccccc", "label": key})
            ax.add_patch(Rectangle((x - dx, y - dy), 2 * dx, 2 * dy, facecolor=st["color"], edgecolor="white",
                                   linewidth=0.5, label=None if key in seen else st["label"]))
            seen.add(key)
        if ux[0] - dx <= 0.0 <= ux[-1] + dx and uy[0] - dy <= 0.0 <= uy[-1] + dy:
            ax.plot([0.0], [0.0], marker="+", color="black", markersize=9, linestyle="none",
                    label=None if "nominal" in seen else "nominal")
            seen.add("nominal")
        ax.set_xlim(ux[0] - dx, ux[-1] + dx)
        ax.set_ylim(uy[0] - dy, uy[-1] + dy)
        ax.grid(False)
        ax.set_title(f"“{level}”: {m['converged']} of {m['points']} converge", fontsize=9)
        ax.set_xlabel("Δr(0) [% of r0]")
    axes[0].set_ylabel(r"$\Delta\alpha_1(0)$ [rad]")
    handles, labels = [], []
    for ax in axes:
        h, lab = ax.get_legend_handles_labels()
        handles += h
        labels += lab
    fig.legend(handles, labels, loc="lower center", ncol=min(4, max(1, len(labels))), frameon=False, fontsize=7.5)
    fig.subplots_adjust(left=0.08, right=0.985, top=0.88, bottom=0.27, wspace=0.08)
    fig.suptitle("Region of attraction: the nonlinear closed loop's verdict over the initial Δr and Δα1", fontsize=10,
                 x=0.01, ha="left")
    return fig


def fig_stiffening(ctx):
    """The attitude-error start with RW-3 storing momentum (the paper's model) and lumped into the body, controller
    off (first 60 s and the whole run) and on (first 60 s)."""
    st = ctx.summary.get("stiffening") or {}
    runs = {(r.get("momentum"), r.get("loop")): r for r in st.get("runs", []) if isinstance(r, dict)}
    fig = Figure(figsize=(11, 7.4))
    axes = fig.subplots(3, 2, squeeze=False)
    panels = [("open", 60.0, "controller off, first 60 s"), ("open", None, "controller off, whole run"),
              ("closed", 5.0, "closed loop, first 5 s")]
    styles = {"stored": {"color": NONLINEAR_COLOR, "ls": "-", "label": "RW-3 stores momentum (paper)"},
              "lumped": {"color": LINEAR_COLOR, "ls": "--", "label": "RW-3 lumped into the body"}}
    for row, (loop, window, title) in enumerate(panels):
        for col, name in enumerate(("alpha1", "beta2")):
            ax = axes[row][col]
            for momentum, style in styles.items():
                run = runs.get((momentum, loop))
                if not run:
                    continue
                data = read_csv(ctx.out / run["csv"], required=("time_s", "d_" + name))
                t = data["time_s"]
                keep = t <= window if window else np.ones(len(t), dtype=bool)
                scale = 1.0 if window else 3600.0
                ax.plot(t[keep] / scale, data["d_" + name][keep], color=style["color"], ls=style["ls"],
                        lw=1.1, label=style["label"])
            label, unit = state_label(name)
            ax.set_title(f"{label}: {title}", pad=3)
            ax.set_ylabel(f"[{unit}]")
            ax.set_xlabel("time [h]" if window is None else "time [s]")
            ax.yaxis.set_major_formatter(_sci_formatter())
    lines = []
    for momentum in ("stored", "lumped"):
        run = runs.get((momentum, "open")) or {}
        closed = (runs.get((momentum, "closed")) or {}).get("fastest_closed_loop_eigenvalue") or [math.nan, math.nan]
        lines.append(f"{styles[momentum]['label']}: fastest open-loop frequency "
                     f"{fmt_sig(as_float(run.get('fastest_open_loop_frequency_rad_s')))} rad/s; fastest closed-loop "
                     f"pair {fmt_sig(as_float(closed[0]))} ± {fmt_sig(as_float(closed[1]))}i 1/s")
    fig.legend(*axes[0][0].get_legend_handles_labels(), loc="upper right", ncol=2, bbox_to_anchor=(0.99, 0.955))
    fig.text(0.01, 0.918, "\n".join(lines), fontsize=8, va="top", color="0.2")
    fig.suptitle("Gyroscopic stiffening: the same attitude error (" + attitude_text(st.get("initial_deviation")) +
                 ") with and without stored momentum", fontsize=11, x=0.01, ha="left", y=0.995)
    fig.subplots_adjust(left=0.08, right=0.985, bottom=0.07, top=0.85, hspace=0.55, wspace=0.22)
    return fig


# ----------------------------------------------------------------------------------------------------------
# Registry
# ----------------------------------------------------------------------------------------------------------

def figure_inputs(ctx, spec):
    """The files a figure reads, so that every missing one can be named before anything is drawn."""
    kind = spec["kind"]
    if kind == "open_loop_poles":
        return [ctx.data("open_loop_eigenvalues.csv")]
    if kind == "closed_loop_poles":
        return [ctx.data("closed_loop_eigenvalues.csv"), ctx.data("open_loop_eigenvalues.csv")]
    if kind == "response":
        return [ctx.out / spec["csv"]]
    if kind == "coil_force":
        return [ctx.data("coil_force_vs_separation.csv"), ctx.data("coil_worked_example.json")]
    if kind == "near_field_error":
        return [ctx.data("near_field_error.csv")]
    if kind == "boundary":
        return [ctx.data(f"boundary_{lev}.csv") for lev in ctx.boundary_levels()]
    if kind == "stiffening":
        return [ctx.out / r["csv"] for r in ctx.summary["stiffening"]["runs"]]
    if kind == "roa":
        return [ctx.out / ctx.summary["roa"][lev]["csv"] for lev in ctx.roa_levels()]
    if kind == "montecarlo":
        return [ctx.out / ctx.summary["robustness"]["json"]]
    raise InputError(f"figure {spec['name']}: unknown kind {kind!r}")


_DRAW = {"open_loop_poles": lambda ctx, spec: fig_open_loop(ctx),
         "closed_loop_poles": lambda ctx, spec: fig_closed_loop(ctx),
         "response": fig_response,
         "coil_force": lambda ctx, spec: fig_coil_force(ctx),
         "near_field_error": lambda ctx, spec: fig_near_field_error(ctx),
         "boundary": lambda ctx, spec: fig_boundary(ctx),
         "stiffening": lambda ctx, spec: fig_stiffening(ctx),
         "roa": lambda ctx, spec: fig_roa(ctx),
         "montecarlo": lambda ctx, spec: fig_robustness(ctx)}


def fig_robustness(ctx):
    """The robustness study's histograms: `emff montecarlo`'s own figure, drawn from its summary in data/."""
    import json

    from .ensemble_figures import fig_montecarlo

    with open(ctx.out / ctx.summary["robustness"]["json"]) as f:
        return fig_montecarlo(json.load(f))


def figure_draw(spec):
    """The function drawing one summary.json figures[] entry: draw(ctx) -> Figure."""
    draw = _DRAW[spec["kind"]]
    return lambda ctx: draw(ctx, spec)


def render_figure(draw, ctx):
    """PNG bytes and SVG bytes of one figure, under the fixed style."""
    with matplotlib.rc_context(STYLE):
        fig = draw(ctx)
        png, svg = io.BytesIO(), io.BytesIO()
        fig.savefig(png, format="png", dpi=PNG_DPI, metadata={"Software": None})
        fig.savefig(svg, format="svg", metadata={"Date": None})
    return png.getvalue(), svg.getvalue()
