"""Identification of the ``paper`` plant against the paper's fixed-controller measurements.

The only targets are Table 1's six numbers: the RMS joint error (deg) of FF and of CT per joint
on the figure-8 at Tc = 8 s (FF 1.75 / 0.88 / 1.51, CT 1.82 / 1.05 / 1.78), from the encoders.
A handful of physically bounded parameters and the per-joint position gains are fitted with
CMA-ES (Hansen's ``cma``) from the ``literature`` preset, the population's runs in parallel
processes. Table 2, Figs. 2-3 and the learning claims are held out: nothing here reads them.
The controllers' nominal model stays as it is.

Which parameters are free is an identification
(:data:`agents.experiments.identifications.IDENTIFICATIONS`): ``friction`` (link-side Coulomb
friction, dead zone and loss; the shipped ``paper`` preset is its fit) or one of the
alternatives of the identifiability map (:mod:`agents.experiments.paper.identifiability`), in
some of which effects a ``(q, q̇, q̈)`` map cannot represent (LuGre's presliding memory, the
flexspline's elastic mode, the amplifier's lag) carry part of Table 1. Every bound lies in the
typical range the ``literature`` preset documents for its parameter.

Effects not fitted stay at the base preset's values; :func:`calibrate` measures each
:data:`UNFITTED` change at the fitted point for the report, which shows how much of Table 1
each effect carries.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents import ControlSpec, make_agent
from agents.experiments.backends import exit_with_parent
from agents.experiments.identifications import (
    DEFAULT_IDENTIFICATION,
    JOINTS,
    KP_MAX,
    PARAMETERS,
    UNFITTED,
    Bound,
    identification,
    parameters,
)
from agents.experiments.runner import run_agent
from agents.optional import require
from crs_gym.presets import PRESETS, load_plant, preset_path, read_plant_file

ENV_ID = "crs_gym/A460Figure8-v0"
#: The preset the fit starts from and leaves unfitted parameters at.
BASE_PRESET = "literature"
#: Table 1 of the paper: avg RMS joint error (deg) per joint, figure-8, Tc = 8 s.
TARGETS: dict[str, tuple[float, float, float]] = {
    "ff": (1.75, 0.88, 1.51),
    "ct": (1.82, 1.05, 1.78),
}
#: The velocity gain of FF's and CT's PD (V s/rad), not fitted (see the module docstring).
KD = 4.0
#: Cost of a run that ends early (a joint limit or overspeed): far above any finished run's.
FAILED_COST = 1e3
#: Table 1's tolerance: a plant fits Table 1 when each of its six errors is within this
#: relative distance of the paper's (the identifiability map's and the sensitivity study's).
TABLE1_TOLERANCE = 0.15
#: Weight of a residual's squared excess over the tolerance in :func:`cost_of`: an excess of
#: 0.01 costs 0.1, above the whole cost of the shipped fit (0.079).
EXCESS_WEIGHT = 1000.0


def physical(
    x: Sequence[float] | NDArray[np.float64], bounds: tuple[Bound, ...] = PARAMETERS
) -> dict[str, float]:
    """Parameter name -> value for a point ``x`` of the unit cube (CMA-ES's search space)."""
    unit = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)
    if unit.shape != (len(bounds),):
        raise ValueError(f"x must hold {len(bounds)} numbers, got shape {unit.shape}")
    return {b.name: b.low + u * (b.high - b.low) for b, u in zip(bounds, unit, strict=True)}


def plant_of(values: dict[str, float], bounds: tuple[Bound, ...] = PARAMETERS) -> dict[str, Any]:
    """The plant mapping (``base`` :data:`BASE_PRESET`) for fitted ``values`` (:func:`physical`
    of ``bounds``): each plant parameter one number, or a list per joint."""
    plant: dict[str, Any] = {"base": BASE_PRESET}
    for b in bounds:
        if b.parameter is None:
            continue
        if b.joint is None:
            plant[b.parameter] = values[b.name]
        else:
            plant.setdefault(b.parameter, [0.0] * len(JOINTS))[b.joint] = values[b.name]
    return plant


def gains_of(values: dict[str, float]) -> dict[str, list[float]]:
    """FF's and CT's PD gains for fitted ``values``: per-joint ``kp`` (4 significant digits, as
    the controllers' defaults quote them) and the fixed :data:`KD`."""
    return {"kp": [float(f"{values[f'kp_{j}']:.4g}") for j in (1, 2, 3)], "kd": [KD] * 3}


def measure(
    values: dict[str, float],
    seed: int = 0,
    change: dict[str, Any] | None = None,
    bounds: tuple[Bound, ...] = PARAMETERS,
) -> dict[str, list[float] | None]:
    """RMS joint error (deg, from the encoders) per joint of FF and CT on the fitted plant, one
    cycle each; None for a run that terminated.

    :param change: plant parameters to override, and/or ``kd`` (an :data:`UNFITTED` entry).
    :param bounds: what ``values`` are (:func:`parameters`).
    """
    change = dict(change or {})
    gains = gains_of(values)
    if "kd" in change:
        gains["kd"] = [float(change.pop("kd"))] * 3
    kwargs = {"plant": {**plant_of(values, bounds), **change}}
    spec = ControlSpec(dt=1e-3, v_max=np.full(3, 32.0))  # the env's period and supply
    out: dict[str, list[float] | None] = {}
    for name in TARGETS:
        agent = make_agent(name, spec, **gains)
        result = run_agent(agent, ENV_ID, n_cycles=1, seed=seed, env_kwargs=kwargs, progress=False)
        out[name] = None if result.termination else list(result.cycles[-1].rms_joint_deg)
    return out


def cost_of(rms: dict[str, list[float] | None]) -> float:
    """Sum of squared relative residuals ``r`` of measured errors ``rms`` on Table 1's six
    numbers, plus :data:`EXCESS_WEIGHT` times the square of each ``|r|``'s excess over
    :data:`TABLE1_TOLERANCE`: a plant inside the tolerance costs its plain sum, one outside it
    more than any inside one that fits as well elsewhere."""
    total = 0.0
    for name, target in TARGETS.items():
        got = rms[name]
        if got is None:
            return FAILED_COST
        r = (np.asarray(got) - target) / np.asarray(target)
        excess = np.maximum(np.abs(r) - TABLE1_TOLERANCE, 0.0)
        total += float(np.sum(r**2) + EXCESS_WEIGHT * np.sum(excess**2))
    return total


def cost(x: Sequence[float] | NDArray[np.float64], bounds: tuple[Bound, ...] = PARAMETERS) -> float:
    """:func:`cost_of` at unit-cube point ``x`` of ``bounds``."""
    return cost_of(measure(physical(x, bounds), bounds=bounds))


def plant_values(
    plant: str, bounds: tuple[Bound, ...] = PARAMETERS, label: str = "plant"
) -> dict[str, float]:
    """Plant ``plant``'s own values of ``bounds`` (a preset name or a plant file): each plant
    parameter from the plant, each gain from its ``gains`` entry.

    :param label: names the argument in the message.
    :raises ValueError: for a plant without a ``gains`` entry of three finite ``kp``.
    """
    _, values = load_plant(plant)
    doc = read_plant_file(preset_path(plant) if plant in PRESETS else plant)
    kp = doc.get("gains", {}).get("kp") if isinstance(doc.get("gains"), dict) else None
    if not (isinstance(kp, list) and len(kp) == len(JOINTS)
            and all(not isinstance(k, bool) and isinstance(k, int | float) and np.isfinite(k)
                    for k in kp)):  # fmt: skip
        raise ValueError(f"{label}={plant!r} needs a gains entry with {len(JOINTS)} kp values")
    out = {}
    for b in bounds:
        j = b.joint if b.joint is not None else 0
        out[b.name] = float(kp[j] if b.parameter is None else values[b.parameter][j])
    return out


def start_point(plant: str, bounds: tuple[Bound, ...] = PARAMETERS) -> NDArray[np.float64]:
    """The unit-cube point of :func:`plant_values`, clipped to the bounds: a fit started there
    begins at an earlier identification.

    :raises ValueError: for a plant without a ``gains`` entry of three ``kp``.
    """
    values = plant_values(plant, bounds, label="start")
    unit = [(values[b.name] - b.low) / (b.high - b.low) for b in bounds]
    point: NDArray[np.float64] = np.clip(np.array(unit, dtype=np.float64), 0.0, 1.0)
    return point


def _measure_change(
    args: tuple[dict[str, float], dict[str, Any], tuple[Bound, ...]],
) -> dict[str, list[float] | None]:
    return measure(args[0], change=args[1], bounds=args[2])


@dataclass
class Calibration:
    """The fit: best values, their cost, the measured errors there, the cost per generation,
    and the errors with each :data:`UNFITTED` change at the best values, for identification
    ``identification`` (:data:`IDENTIFICATIONS`) with ``bounds``."""

    values: dict[str, float]
    cost: float
    rms: dict[str, list[float] | None]
    history: list[float]
    evaluations: int
    sensitivity: dict[str, dict[str, list[float] | None]]
    bounds: tuple[Bound, ...] = PARAMETERS
    identification: str = DEFAULT_IDENTIFICATION
    start: str = ""


def calibrate(
    generations: int = 30,
    popsize: int = 10,
    seed: int = 0,
    workers: int = 2,
    report: Callable[[int, float], None] | None = None,
    kp_max: float = KP_MAX,
    identification: str = DEFAULT_IDENTIFICATION,
    start: str | None = None,
    sigma: float = 0.25,
) -> Calibration:
    """Fit :func:`parameters` of ``identification`` to :data:`TARGETS` with CMA-ES from the
    middle of the bounds (or from plant ``start``'s values, which are evaluated first, so the fit
    ends no worse than they are), then measure each :data:`UNFITTED` change at the best point.

    :param generations: CMA-ES iterations.
    :param popsize: candidates per generation, evaluated ``workers`` at a time in processes.
    :param seed: CMA-ES's seed (the runs themselves use encoder-noise seed 0).
    :param report: called after each generation with its index and the best cost so far.
    :param kp_max: the gains' upper bound (V/rad).
    :param identification: which effects are free (:data:`IDENTIFICATIONS`).
    :param start: a plant (preset or file with gains) whose values start the search
        (:func:`start_point`); None: the middle of the bounds.
    :param sigma: CMA-ES's initial step, in units of each bound's width.
    :raises ValueError: for a count below 1, a ``sigma`` outside (0, 1], an unknown
        identification or a start plant without gains.
    :raises RuntimeError: if no candidate had a finite cost.
    """
    cma = require("cma", "crs-gym calibrate")

    for name, value in (("generations", generations), ("popsize", popsize), ("workers", workers)):
        if not (isinstance(value, int) and value >= 1):
            raise ValueError(f"{name}={value!r} must be an int >= 1")
    if not (isinstance(sigma, int | float) and 0.0 < sigma <= 1.0):
        raise ValueError(f"sigma={sigma!r} must be in (0, 1] (a fraction of each bound's width)")
    bounds = parameters(kp_max, identification)
    x0 = np.full(len(bounds), 0.5) if start is None else start_point(start, bounds)
    es = cma.CMAEvolutionStrategy(
        list(x0),
        float(sigma),
        {"bounds": [0.0, 1.0], "popsize": popsize, "seed": seed + 1, "verbose": -9},
    )
    history: list[float] = []
    best_x: NDArray[np.float64] | None = None
    best_f = np.inf
    evaluations = generations * popsize
    with ProcessPoolExecutor(max_workers=workers, initializer=exit_with_parent) as pool:
        if start is not None:
            best_x, best_f = x0, cost(x0, bounds)
            evaluations += 1
        for g in range(generations):
            xs = es.ask()
            fs = list(pool.map(partial(cost, bounds=bounds), xs))
            es.tell(xs, fs)
            i = int(np.argmin(fs))
            if fs[i] < best_f:
                best_x, best_f = np.asarray(xs[i]), float(fs[i])
            history.append(best_f)
            if report is not None:
                report(g, best_f)
        if best_x is None:
            raise RuntimeError(
                f"no CMA-ES candidate in {generations} generations had a finite cost"
            )
        values = physical(best_x, bounds)
        changes = [{}, *UNFITTED.values()]
        measured = list(pool.map(_measure_change, [(values, c, bounds) for c in changes]))
    sensitivity = dict(zip(UNFITTED, measured[1:], strict=True))
    return Calibration(
        values,
        best_f,
        measured[0],
        history,
        evaluations,
        sensitivity,
        bounds,
        identification,
        start or "",
    )


def preset_document(cal: Calibration) -> dict[str, Any]:
    """The fitted plant in the preset format, every number with its origin, and the PD gains
    chosen with it (``gains``: read by the experiments, never by the controllers)."""
    doc = read_plant_file(preset_path(BASE_PRESET))
    fitted = plant_of(cal.values, cal.bounds)
    bounds = {b.name: b for b in cal.bounds}
    for key in identification(cal.identification).parameters:
        b = next(b for b in cal.bounds if b.parameter == key)
        what = key if b.joint is None else f"{key}_1..3"
        doc["parameters"][key] = {
            **doc["parameters"][key],
            "value": fitted[key],
            "source": "fitted by crs-gym calibrate (CMA-ES) to the paper's Table 1 only, "
            f"{what} within [{b.low:g}, {b.high:g}] {b.unit}",
        }
    gains = gains_of(cal.values)
    kp = bounds["kp_1"]
    doc["gains"] = {
        "kp": gains["kp"],
        "kd": gains["kd"],
        "unit": "kp V/rad, kd V s/rad, per joint",
        "source": "kp fitted by crs-gym calibrate with this plant to Table 1 only, within "
        f"[{kp.low:g}, {kp.high:g}] V/rad; kd fixed at {KD:g} (Table 1 does not identify it)",
    }
    doc["fit"] = {
        "targets": {name: list(t) for name, t in TARGETS.items()},
        "rms": cal.rms,
        "cost": cal.cost,
        "evaluations": cal.evaluations,
        "start": cal.start or "the middle of the bounds",
        "unit": "deg, RMS joint error of one figure-8 cycle at Tc 8 s, seed 0",
    }
    ident = identification(cal.identification)
    doc["name"] = f"paper-{ident.name}"  # a candidate: the shipped preset is chosen by the map
    doc["calibrated"] = True
    doc["identification"] = {
        "name": ident.name,
        "meaning": ident.meaning,
        "free_parameters": [b.name for b in cal.bounds],
    }
    doc["description"] = (
        f"The literature preset with {', '.join(ident.parameters)} fitted, with FF's and CT's "
        "per-joint position gains, to Table 1 (FF and CT joint RMS from the encoders, "
        f"figure-8, Tc 8 s) by crs-gym calibrate --identification {ident.name} (cost "
        f"{cal.cost:.4f}, {cal.evaluations} evaluations). Table 2 and Figs. 2-3 held out. "
        "Per-joint values are [waist, shoulder, elbow]; motor-side quantities are at the motor "
        "shaft (before the 100:1 gear)."
    )
    return doc


def _rows(rms: dict[str, list[float] | None], ref: dict[str, list[float] | None]) -> str:
    cells = []
    for name in TARGETS:
        got, base = rms[name], ref[name]
        for j in range(3):
            if got is None or base is None:
                cells.append("terminated")
            else:
                cells.append(f"{got[j]:.3f} ({(got[j] - base[j]) / base[j]:+.1%})")
    return " | ".join(cells)


def report_markdown(cal: Calibration) -> str:
    """The fit's report: each value with its bound, the residual on each target, and Table 1's
    sensitivity to what was not fitted."""
    lines = [
        "# Calibration of the paper plant against Table 1",
        "",
        f"Identification `{cal.identification}`: {identification(cal.identification).meaning}.",
        "",
        f"CMA-ES from the {BASE_PRESET} preset"
        + (f", started at plant {cal.start}'s values" if cal.start else "")
        + f", {cal.evaluations} evaluations; cost (sum of squared relative residuals, plus "
        f"{EXCESS_WEIGHT:g} x each one's squared excess over ±{TABLE1_TOLERANCE:.0%}) "
        f"{cal.cost:.4f}. Best cost per generation: " + ", ".join(f"{c:.3f}" for c in cal.history),
        "",
        "| parameter | value | bound | unit | meaning |",
        "|---|---|---|---|---|",
    ]
    for b in cal.bounds:
        lines.append(f"| {b.name} | {cal.values[b.name]:.4g} | [{b.low:g}, {b.high:g}] | "
                     f"{b.unit} | {b.meaning} |")  # fmt: skip
    lines += ["", f"kd = {KD:g} V s/rad on every joint (not fitted).", "",
              "| controller | joint | target (deg) | fitted (deg) | residual |",
              "|---|---|---|---|---|"]  # fmt: skip
    for name, target in TARGETS.items():
        rms = cal.rms[name]
        for j in range(3):
            got = "terminated" if rms is None else f"{rms[j]:.3f}"
            res = "-" if rms is None else f"{(rms[j] - target[j]) / target[j]:+.1%}"
            lines.append(f"| {name.upper()} | {j + 1} | {target[j]:.2f} | {got} | {res} |")
    lines += [
        "",
        "Not fitted: Table 1's errors (deg, change from the fitted row) with each effect "
        "switched off at the fitted values.",
        "",
        "| change | FF 1 | FF 2 | FF 3 | CT 1 | CT 2 | CT 3 |",
        "|---|---|---|---|---|---|---|",
    ]
    memory = identification(cal.identification).memory
    for label, changed in cal.sensitivity.items():
        name = f"**{label}**" if label == memory else label
        lines.append(f"| {name} | {_rows(changed, cal.rms)} |")
    if memory:
        lines += ["", "In bold: the change that removes what a (q, q̇, q̈) map cannot represent "
                  "in this identification; its row is that part's share of Table 1."]  # fmt: skip
    return "\n".join(lines) + "\n"
