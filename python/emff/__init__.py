"""emff: dynamics and control of electromagnetic formation flight, from Python.

The functions and classes are the C++ library's own (emff._core, built with pybind11): the same scenario reader, trim,
AutoDiff linearization, SLICOT Riccati solver, CVODE runs and ensembles as the ``emff`` command line, with NumPy arrays
in and out. Long computations release the GIL, and Ctrl-C stops them (KeyboardInterrupt). See docs/python.md.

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
    FormationClosedLoopRun,
    FormationDesign,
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
    boundary,
    coil_dipole_Am2,
    ctrb,
    design,
    design_formation,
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
    "FormationScenario", "Linearization", "MonteCarloResult",
    "NCraftModel", "RoaResult", "Scenario", "ScenarioError", "Simulation", "SteadySpin", "analyze", "axial_force_N",
    "boundary", "closed_loop", "coil_dipole_Am2", "ctrb", "design", "design_formation", "formation_boundary",
    "formation_model", "formation_roa", "linearize", "load_scenario",
    "lqr", "montecarlo", "paper_scenario", "parse_scenario", "roa", "separation_for_force_m", "simulate",
    "simulate_formation", "simulate_formation_closed_loop", "trim",
]

Axis = Union[str, Sequence[Any]]


def closed_loop(scenario: Union[Scenario, Design], cost: Optional[str] = None) -> ClosedLoop:
    """The nonlinear closed loop of a scenario's design (or of a design) as an ODE: ``rhs(t, x)``, ``jacobian(t, x)``."""
    if isinstance(scenario, Design):
        if cost is not None and cost != scenario.cost:
            raise ValueError(f'cost "{cost}" given with a design at "{scenario.cost}"')
        return scenario.closed_loop
    return design(scenario, cost).closed_loop


def simulate(scenario: Union[Scenario, Design, FormationScenario, FormationDesign], cost: Optional[str] = None, *,
             initial: Optional[Mapping[str, float]] = None, offset_percent: Optional[float] = None,
             horizon_s: Optional[float] = None, t_eval: Optional[Sequence[float]] = None,
             rtol: Optional[float] = None, perturbation: Optional[float] = None, seed: Optional[int] = None,
             linear: bool = True) -> Union[Simulation, FormationRun, FormationClosedLoopRun]:
    """Runs the closed loop from a start, nonlinear (CVODE BDF, exact Jacobian) beside linear (matrix exponential).

    ``scenario``: a paper-kind Scenario (designed at ``cost``, default its default_cost_level) or a Design. A
    FormationScenario runs open loop instead (simulate_formation; only horizon_s and rtol apply), unless it is a
    closed-loop one (a [spin] table) or a FormationDesign: then simulate_formation_closed_loop runs it from its start.
    ``initial``: deviations from the steady spin by name (INITIAL_NAMES, SI units: m, rad, m/s, rad/s); with neither it
    nor ``offset_percent`` the start is the scenario's [simulation.initial], else Δr = 10 % of r0, as for
    ``emff simulate``. ``t_eval``: the output times (from 0 to the horizon; default the CLI's grid: 1 s for 600 s,
    then 20 s). ``perturbation``/``seed``: the small seeded perturbation every run adds (default 1e-6, seed 1; 0: off).
    Returns a Simulation: .t, .x (18 × k, STATE_NAMES order), .u (12 × k), .wheel_momenta_Nms, .x_linear, .converged,
    .outcome, .peaks, .summary (the CLI's JSON).
    """
    if isinstance(scenario, FormationDesign) or (isinstance(scenario, FormationScenario) and scenario.closed_loop):
        given = [k for k, v in dict(initial=initial, offset_percent=offset_percent, t_eval=t_eval).items()
                 if v is not None]
        if given:
            raise ValueError(f"a formation's start is each craft's initial_* keys (or start=, in "
                             f"simulate_formation_closed_loop): {', '.join(given)} do not apply")
        return simulate_formation_closed_loop(scenario, cost, horizon_s=horizon_s, rtol=rtol,
                                              perturbation=perturbation, seed=seed, linear=linear)
    if isinstance(scenario, FormationScenario):
        closed_loop_only = dict(cost=cost, initial=initial, offset_percent=offset_percent, t_eval=t_eval,
                                perturbation=perturbation, seed=seed)
        given = [k for k, v in closed_loop_only.items() if v is not None] + ([] if linear else ["linear"])
        if given:
            raise ValueError(f"a formation scenario runs open loop: {', '.join(given)} do not apply")
        return simulate_formation(scenario, horizon_s=horizon_s, rtol=rtol)
    times = None if t_eval is None else [float(t) for t in np.asarray(t_eval, dtype=float).ravel()]
    return _core._simulate_closed_loop(scenario, cost, initial, offset_percent, horizon_s, times, rtol, perturbation,
                                       seed, linear)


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


def roa(scenario: Union[Scenario, Design], x: Axis, y: Optional[Axis] = None, cost: Optional[str] = None, *,
        initial: Optional[Mapping[str, float]] = None, threads: int = 0, horizon_s: Optional[float] = None,
        rtol: Optional[float] = None, perturbation: Optional[float] = None, seed: Optional[int] = None) -> RoaResult:
    """Maps the region of attraction over one or two initial deviations, on ``threads`` threads (0: all cores).

    ``x``, ``y``: ``(name, low, high, points)`` or ``"name:low:high:points"``, names from INITIAL_NAMES, values in SI
    units strictly inside the divergence bounds. ``initial`` fixes the other deviations (default the scenario's
    [simulation.initial]). The records are those of ``emff roa``.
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


def simulate_formation_closed_loop(scenario: Union[FormationScenario, FormationDesign], cost: Optional[str] = None, *,
                                   start: Optional[Sequence[float]] = None, horizon_s: Optional[float] = None,
                                   rtol: Optional[float] = None, perturbation: Optional[float] = None,
                                   seed: Optional[int] = None, linear: bool = True) -> FormationClosedLoopRun:
    """Runs a closed-loop formation's nonlinear loop (CVODE BDF, exact Jacobian) beside the linear one.

    ``scenario``: a closed-loop FormationScenario (designed at ``cost``) or a FormationDesign. ``start``: a deviation
    in chart coordinates (FormationDesign.chart_names; default the scenario's initial_* keys). Returns .t, .z,
    .z_linear, .u, .states, .converged, .outcome and .summary (``emff simulate --json``'s).
    """
    z0 = None if start is None else np.asarray(start, dtype=float).ravel()
    return _core._simulate_formation_closed_loop(scenario, cost, z0, horizon_s, rtol, perturbation, seed, linear)


def formation_boundary(scenario: Union[FormationScenario, FormationDesign], cost: Optional[str] = None, *,
                       along: str = "expansion", low_percent: Optional[float] = None,
                       high_percent: Optional[float] = None, step_percent: float = 2.5, precision_percent: float = 0.5,
                       horizon_s: Optional[float] = None, rtol: Optional[float] = None,
                       perturbation: Optional[float] = None, seed: Optional[int] = None, threads: int = 0) -> dict:
    """The stability boundary of a formation (``emff boundary --json`` on it): along the expansion about the centre
    of mass (for the pair, the paper's Δr) or along the scenario's own start scaled (``along="start"``). The trials
    run on ``threads`` threads (0: all cores); the result does not depend on it."""
    return _core._formation_boundary(scenario, cost, along, low_percent, high_percent, step_percent, precision_percent,
                                     horizon_s, rtol, perturbation, seed, threads)


def formation_roa(scenario: Union[FormationScenario, FormationDesign], x: Axis, y: Optional[Axis] = None,
                  cost: Optional[str] = None, *, threads: int = 0, horizon_s: Optional[float] = None,
                  rtol: Optional[float] = None, perturbation: Optional[float] = None,
                  seed: Optional[int] = None) -> RoaResult:
    """A formation's region of attraction over one or two start coordinates (``emff roa`` on it):
    ``expansion_percent`` or ``<craft>.offset_x_m``, ``.velocity_y_m_s``, ``.attitude_z_rad``, ``.rate_x_rad_s``, …"""
    summary = _core._formation_roa(scenario, x, y, cost, threads, horizon_s, rtol, perturbation, seed)
    xs = np.asarray(summary["x"]["values"], dtype=float)
    ys = np.asarray(summary["y"]["values"], dtype=float) if summary["y"] else np.zeros(1)
    shape = (len(ys), len(xs))
    points = summary["points"]
    return RoaResult(
        x_name=summary["x"]["name"], x_values=xs, y_name=summary["y"]["name"] if summary["y"] else None, y_values=ys,
        converged=np.array([p["converged"] for p in points], dtype=bool).reshape(shape),
        outcome=np.array([p["outcome"] for p in points], dtype=object).reshape(shape),
        settling_time_s=np.full(shape, np.nan), points=points, summary=summary)


@dataclass
class MonteCarloResult:
    """A seeded Monte Carlo run (``emff montecarlo``) over the scenario's [montecarlo] dispersions."""

    converged_fraction: float
    interval: tuple  # the 95 % Wilson score interval of the converged fraction
    outcome_counts: dict
    values: dict  # dispersed key → the drawn values, by sample
    converged: np.ndarray  # bool, by sample
    outcome: np.ndarray  # str, by sample
    samples: list = field(repr=False)  # the CLI's records, by index
    summary: dict = field(repr=False)


def montecarlo(scenario: Scenario, cost: Optional[str] = None, *, samples: Optional[int] = None,
               seed: Optional[int] = None, threads: int = 0, horizon_s: Optional[float] = None,
               rtol: Optional[float] = None, perturbation: Optional[float] = None) -> MonteCarloResult:
    """Runs ``samples`` (default: the scenario's) Monte Carlo samples on ``threads`` threads (0: all cores).

    Sample i draws from (seed, i) alone, so the result does not depend on the thread count; the records are those of
    ``emff montecarlo`` with the same seed.
    """
    summary = _core._montecarlo(scenario, cost, samples, seed, threads, horizon_s, rtol, perturbation)
    records = summary["samples"]
    keys = [d["key"] for d in summary["dispersions"]]
    interval = summary["converged_fraction_interval"]
    return MonteCarloResult(
        converged_fraction=summary["converged_fraction"], interval=(interval["low"], interval["high"]),
        outcome_counts=summary["outcome_counts"],
        values={k: np.array([r["values"][k] for r in records], dtype=float) for k in keys},
        converged=np.array([r["converged"] for r in records], dtype=bool),
        outcome=np.array([r["outcome"] for r in records], dtype=object), samples=records, summary=summary)
