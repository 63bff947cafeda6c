"""emff: dynamics and control of electromagnetic formation flight, from Python.

The functions and classes are the C++ library's own (emff._core, built with pybind11): the same scenario reader, trim,
AutoDiff linearization, SLICOT Riccati solver, CVODE runs and ensembles as the ``emff`` command line, with NumPy arrays
in and out. Every closed-loop function takes a scenario of either kind (the paper's pair, ``Scenario``, or a
closed-loop formation, ``FormationScenario``) or its ``Design``. Long computations release the GIL, and Ctrl-C stops
them (KeyboardInterrupt). See docs/python.md.

    >>> import emff
    >>> s = emff.paper_scenario()
    >>> d = emff.design(s, cost="reasonable")
    >>> run = emff.simulate(d, initial={"alpha1": 0.05}, horizon_s=3600)
    >>> run.converged, run.x.shape
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Optional, Sequence, Union

import numpy as np

from ._core import (  # noqa: F401  (re-exported)
    INITIAL_NAMES,
    INPUT_NAMES,
    PAPER_SCENARIO_TEXT,
    PAPER_WIRE_TECHNOLOGY_A_m_per_kg,
    STATE_NAMES,
    ClosedLoop,
    Design,
    DesignError,
    FormationRun,
    FormationScenario,
    Linearization,
    NCraftModel,
    Scenario,
    ScenarioError,
    Simulation,
    SteadySpin,
    __version__,
    analyze,
    axial_force_N,
    coil_dipole_Am2,
    ctrb,
    design,
    formation_model,
    linearize,
    load_scenario,
    lqr,
    paper_scenario,
    parse_scenario,
    separation_for_force_m,
    simulate_formation,
    trim,
)
from . import _core

__all__ = [
    "INITIAL_NAMES", "INPUT_NAMES", "PAPER_SCENARIO_TEXT", "PAPER_WIRE_TECHNOLOGY_A_m_per_kg", "STATE_NAMES",
    "ClosedLoop", "Design", "DesignError", "FormationClosedLoopRun", "FormationDesign", "FormationRun",
    "FormationScenario", "Linearization", "MonteCarloResult", "NCraftModel", "RoaResult", "Scenario", "ScenarioError",
    "Simulation", "SteadySpin", "SweepResult", "analyze", "axial_force_N", "boundary", "closed_loop", "coil_dipole_Am2",
    "ctrb", "design", "design_formation", "formation_boundary", "formation_model", "formation_roa", "linearize",
    "load_scenario", "lqr", "montecarlo", "paper_scenario", "parse_scenario", "roa", "separation_for_force_m",
    "simulate", "simulate_formation", "simulate_formation_closed_loop", "sweep", "trim",
]

Axis = Union[str, Sequence[Any]]
AnyScenario = Union[Scenario, FormationScenario, Design]

# A formation's design and closed-loop run are the same types as the pair's; the older names stay for one release.
FormationDesign = Design
FormationClosedLoopRun = Simulation


def design_formation(scenario: FormationScenario, cost: Optional[str] = None) -> Design:
    """The older name of design() for a formation (for one release): design() takes either kind."""
    return design(scenario, cost)


def closed_loop(scenario: AnyScenario, cost: Optional[str] = None) -> ClosedLoop:
    """The nonlinear closed loop of a scenario's design (or of a design) as an ODE: ``rhs(t, x)``, ``jacobian(t, x)``."""
    if isinstance(scenario, Design):
        if cost is not None and cost != scenario.cost:
            raise ValueError(f'cost "{cost}" given with a design at "{scenario.cost}"')
        return scenario.closed_loop
    return design(scenario, cost).closed_loop


def simulate(scenario: AnyScenario, cost: Optional[str] = None, *, initial: Optional[Mapping[str, float]] = None,
             offset_percent: Optional[float] = None, start: Optional[Sequence[float]] = None,
             horizon_s: Optional[float] = None, t_eval: Optional[Sequence[float]] = None, rtol: Optional[float] = None,
             perturbation: Optional[float] = None, seed: Optional[int] = None,
             linear: bool = True) -> Union[Simulation, FormationRun]:
    """Runs the closed loop from a start, nonlinear (CVODE BDF, exact Jacobian) beside linear (matrix exponential).

    ``scenario``: a Scenario or closed-loop FormationScenario (designed at ``cost``, default its default_cost_level)
    or a Design. An open-loop FormationScenario runs with its constant inputs instead (simulate_formation; only
    horizon_s and rtol apply).
    ``initial``: the start by coordinate name (SI units: m, rad, m/s, rad/s): the pair's INITIAL_NAMES, a formation's
    ``<craft>.offset_x_m``, ``.velocity_y_m_s``, ``.attitude_z_rad``, ``.rate_x_rad_s``, ``.wheel_rate_3_rad_s``, and
    ``expansion_percent`` for both; ``offset_percent`` is expansion_percent (for the pair Δr in % of r0); ``start`` the
    start vector itself (Simulation.start_names order). With none of them the start is the scenario's, else for the
    pair Δr = 10 % of r0, as for ``emff simulate``. ``t_eval``: the output times (from 0 to the horizon; default the
    CLI's grid: 1 s for 600 s, then 20 s). ``perturbation``/``seed``: the small seeded perturbation every run adds
    (default 1e-6, seed 1; 0: off).
    Returns a Simulation: .t, .x (deviations × k), .u (inputs × k), .wheel_momenta_Nms, .x_linear, .converged,
    .outcome, .peaks, .summary (the CLI's JSON).
    """
    if isinstance(scenario, FormationScenario) and not scenario.closed_loop:
        closed_loop_only = dict(cost=cost, initial=initial, offset_percent=offset_percent, start=start, t_eval=t_eval,
                                perturbation=perturbation, seed=seed)
        given = [k for k, v in closed_loop_only.items() if v is not None] + ([] if linear else ["linear"])
        if given:
            raise ValueError(f"the formation is open loop (no [spin] table) and runs with its constant inputs: "
                             f"{', '.join(given)} {'does' if len(given) == 1 else 'do'} not apply")
        return simulate_formation(scenario, horizon_s=horizon_s, rtol=rtol)
    times = None if t_eval is None else [float(t) for t in np.asarray(t_eval, dtype=float).ravel()]
    vector = None if start is None else np.asarray(start, dtype=float).ravel()
    return _core._simulate_closed_loop(scenario, cost, initial, offset_percent, vector, horizon_s, times, rtol,
                                       perturbation, seed, linear)


def simulate_formation_closed_loop(scenario: AnyScenario, cost: Optional[str] = None, *,
                                   start: Optional[Sequence[float]] = None, horizon_s: Optional[float] = None,
                                   rtol: Optional[float] = None, perturbation: Optional[float] = None,
                                   seed: Optional[int] = None, linear: bool = True) -> Simulation:
    """The older name of simulate() for a closed-loop formation (for one release)."""
    return simulate(scenario, cost, start=start, horizon_s=horizon_s, rtol=rtol, perturbation=perturbation, seed=seed,
                    linear=linear)


def boundary(scenario: AnyScenario, cost: Optional[str] = None, *, along: str = "expansion",
             initial: Optional[Mapping[str, float]] = None, low_percent: Optional[float] = None,
             high_percent: Optional[float] = None, step_percent: float = 2.5, precision_percent: float = 0.5,
             horizon_s: Optional[float] = None, rtol: Optional[float] = None, perturbation: Optional[float] = None,
             seed: Optional[int] = None, threads: int = 0) -> dict:
    """The stability boundary (``emff boundary --json`` as a dict): along the expansion about the centre of mass (for
    the pair the paper's radial offset; ``initial`` fixes the other start coordinates) or along a start scaled
    (``along="start"``: ``initial``, else the scenario's), every change of verdict bisected, beside the
    final-equilibrium prediction where the plant has one. The trials run on ``threads`` threads (0: all cores); the
    result does not depend on it."""
    return _core._boundary(scenario, cost, along, initial, low_percent, high_percent, step_percent, precision_percent,
                           horizon_s, rtol, perturbation, seed, threads)


def formation_boundary(scenario: AnyScenario, cost: Optional[str] = None, **arguments: Any) -> dict:
    """The older name of boundary() for a formation (for one release)."""
    return boundary(scenario, cost, **arguments)


@dataclass
class RoaResult:
    """A region-of-attraction map (``emff roa``): one closed-loop run per grid point.

    Arrays are indexed [j, i] for y value j and x value i (a 1-D map has one row).
    """

    x_name: str
    x_values: np.ndarray
    y_name: Optional[str]
    y_values: np.ndarray
    converged: np.ndarray  # bool
    outcome: np.ndarray  # str
    settling_time_s: np.ndarray  # NaN where the run did not settle
    points: list = field(repr=False)  # the CLI's records, by index
    summary: dict = field(repr=False)  # the CLI's JSON (without journal and files)

    @property
    def converged_fraction(self) -> float:
        return float(np.mean(self.converged))


def roa(scenario: AnyScenario, x: Axis, y: Optional[Axis] = None, cost: Optional[str] = None, *,
        initial: Optional[Mapping[str, float]] = None, threads: int = 0, horizon_s: Optional[float] = None,
        rtol: Optional[float] = None, perturbation: Optional[float] = None, seed: Optional[int] = None) -> RoaResult:
    """Maps the region of attraction over one or two start coordinates, on ``threads`` threads (0: all cores).

    ``x``, ``y``: ``(name, low, high, points)`` or ``"name:low:high:points"``: the pair's INITIAL_NAMES, a formation's
    ``<craft>.offset_x_m``, ..., and ``expansion_percent`` for both, in SI units (% for the expansion), inside the
    divergence bounds. ``initial`` fixes the other coordinates (default the scenario's start). The records are those
    of ``emff roa``.
    """
    summary = _core._roa(scenario, x, y, cost, initial, threads, horizon_s, rtol, perturbation, seed)
    xs = np.asarray(summary["x"]["values"], dtype=float)
    ys = np.asarray(summary["y"]["values"], dtype=float) if summary["y"] else np.zeros(1)
    shape = (len(ys), len(xs))
    points = summary["points"]
    settling = [np.nan if p["settling_time_s"] is None else p["settling_time_s"] for p in points]
    return RoaResult(
        x_name=summary["x"]["name"], x_values=xs, y_name=summary["y"]["name"] if summary["y"] else None, y_values=ys,
        converged=np.array([p["converged"] for p in points], dtype=bool).reshape(shape),
        outcome=np.array([p["outcome"] for p in points], dtype=object).reshape(shape),
        settling_time_s=np.array(settling, dtype=float).reshape(shape), points=points, summary=summary)


def formation_roa(scenario: AnyScenario, x: Axis, y: Optional[Axis] = None, cost: Optional[str] = None,
                  **arguments: Any) -> RoaResult:
    """The older name of roa() for a formation (for one release)."""
    return roa(scenario, x, y, cost, **arguments)


@dataclass
class SweepResult:
    """The critical offset against one scenario parameter (``emff sweep``): one boundary scan per value."""

    parameter: str
    values: np.ndarray
    designed: np.ndarray  # bool: False where the design failed at that value
    critical_offset_percent: np.ndarray  # NaN where nothing fails outward (or the design failed)
    records: list = field(repr=False)  # the CLI's records, by index
    summary: dict = field(repr=False)


def sweep(scenario: Union[Scenario, FormationScenario], param: str, cost: Optional[str] = None, *, log: bool = False,
          initial: Optional[Mapping[str, float]] = None, low_percent: Optional[float] = None,
          high_percent: Optional[float] = None, step_percent: float = 2.5, precision_percent: float = 0.5,
          threads: int = 0, horizon_s: Optional[float] = None, rtol: Optional[float] = None,
          perturbation: Optional[float] = None, seed: Optional[int] = None) -> SweepResult:
    """Scans the boundary along the expansion at every value of ``param``, ``"KEY:LO:HI:N"`` with KEY a dotted
    scenario key as for ``set`` (several keys joined by commas take the same value; ``log`` spaces the values
    geometrically). Each value is designed anew; the values run on ``threads`` threads. The records are those of
    ``emff sweep``."""
    summary = _core._sweep(scenario, param, log, cost, initial, low_percent, high_percent, step_percent,
                           precision_percent, threads, horizon_s, rtol, perturbation, seed)
    records = summary["values"]
    critical = [np.nan if r.get("critical_offset_percent") is None else r["critical_offset_percent"] for r in records]
    return SweepResult(
        parameter=summary["parameter"]["name"], values=np.array([r["value"] for r in records], dtype=float),
        designed=np.array([r["design"] == "ok" for r in records], dtype=bool),
        critical_offset_percent=np.array(critical, dtype=float), records=records, summary=summary)


@dataclass
class MonteCarloResult:
    """A seeded Monte Carlo run (``emff montecarlo``) over the scenario's [montecarlo] dispersions."""

    converged_fraction: float
    interval: tuple  # the 95 % Wilson score interval of the converged fraction
    outcome_counts: dict
    values: dict  # dispersed key → the drawn values, by sample
    converged: np.ndarray  # bool, by sample
    outcome: np.ndarray  # str, by sample
    gain: str  # "nominal" (one design on every sample's spacecraft) or "redesigned"
    # metric → its value by sample (NaN where a sample has none: it never ran, or did not settle), units in the names
    metrics: dict
    # metric → {"unit", "count", "mean", "std", "q05", "q50", "q95", "min", "max", "edges", "counts"} (NumPy arrays for
    # the histogram), as the CLI's ``statistics``
    statistics: dict
    sensitivity: dict = field(repr=False)  # the CLI's ``sensitivity``: failure rate per decile, logistic fits
    samples: list = field(repr=False)  # the CLI's records, by index
    summary: dict = field(repr=False)


def montecarlo(scenario: Union[Scenario, FormationScenario], cost: Optional[str] = None, *,
               samples: Optional[int] = None, seed: Optional[int] = None, threads: int = 0,
               horizon_s: Optional[float] = None, rtol: Optional[float] = None, perturbation: Optional[float] = None,
               worst: int = 10, redesign: bool = False, sampling: Optional[str] = None) -> MonteCarloResult:
    """Runs ``samples`` (default: the scenario's) Monte Carlo samples on ``threads`` threads (0: all cores).

    Each sample runs the nominal scenario's design (its trim, reference and gain, computed once) on the sample's
    spacecraft; ``redesign=True`` trims and designs each sample anew (``emff montecarlo --redesign``).
    ``sampling``: "random" or "latin_hypercube" (default: the scenario's ``[montecarlo] sampling``).

    Sample i draws from (seed, i) alone, so the result does not depend on the thread count; the records and the
    statistics are those of ``emff montecarlo`` with the same seed.
    """
    summary = _core._montecarlo(scenario, cost, samples, seed, threads, horizon_s, rtol, perturbation, worst,
                                  redesign, sampling)
    records = summary["samples"]
    keys = [d["key"] for d in summary["dispersions"]]
    interval = summary["converged_fraction_interval"]
    metrics = {}
    for name in summary["statistics"]:
        metrics[name] = np.array([np.nan if "metrics" not in r or r["metrics"][name] is None else r["metrics"][name]
                                  for r in records], dtype=float)
    statistics = {}
    for name, st in summary["statistics"].items():
        entry = {k: v for k, v in st.items() if k != "histogram"}
        entry["edges"] = np.array(st["histogram"]["edges"], dtype=float)
        entry["counts"] = np.array(st["histogram"]["counts"], dtype=int)
        statistics[name] = entry
    return MonteCarloResult(
        converged_fraction=summary["converged_fraction"], interval=(interval["low"], interval["high"]),
        outcome_counts=summary["outcome_counts"],
        values={k: np.array([r["values"][k] for r in records], dtype=float) for k in keys},
        converged=np.array([r["converged"] for r in records], dtype=bool),
        outcome=np.array([r["outcome"] for r in records], dtype=object), gain=summary["gain"], metrics=metrics,
        statistics=statistics, sensitivity=summary["sensitivity"], samples=records, summary=summary)
