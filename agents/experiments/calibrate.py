"""Identification of the ``paper`` plant against the paper's fixed-controller measurements.

The only targets are Table 1's six numbers: the RMS joint error (deg) of FF and of CT per joint
on the figure-8 at Tc = 8 s (FF 1.75 / 0.88 / 1.51, CT 1.82 / 1.05 / 1.78). A handful of
physically bounded parameters (:data:`PARAMETERS`) are fitted with CMA-ES (Hansen's ``cma``),
the population's runs in parallel processes. Table 2, Figs. 2-3 and the learning claims are
held out: nothing here reads them. The controllers' nominal model stays as it is.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents import ControlSpec, make_agent
from agents.experiments.runner import run_agent
from crs_gym.presets import load_plant, preset_path

ENV_ID = "crs_gym/A460Figure8-v0"
#: Table 1 of the paper: avg RMS joint error (deg) per joint, figure-8, Tc = 8 s.
TARGETS: dict[str, tuple[float, float, float]] = {
    "ff": (1.75, 0.88, 1.51),
    "ct": (1.82, 1.05, 1.78),
}
#: Cost of a run that ends early (a joint limit or overspeed): far above any finished run's.
FAILED_COST = 1e3


@dataclass(frozen=True)
class Bound:
    """One fitted parameter: its name, bounds and unit, and what it is."""

    name: str
    low: float
    high: float
    unit: str
    meaning: str


#: The fitted parameters (9), each within physical bounds.
PARAMETERS: tuple[Bound, ...] = (
    Bound("joint_coulomb_1", 0.0, 15.0, "N m", "link-side Coulomb friction, waist"),
    Bound("joint_coulomb_2", 0.0, 15.0, "N m", "link-side Coulomb friction, shoulder"),
    Bound("joint_coulomb_3", 0.0, 15.0, "N m", "link-side Coulomb friction, elbow"),
    Bound("stiffness_scale", 0.3, 3.0, "-", "flexspline stiffness relative to the paper preset"),
    Bound("brush_drop", 0.0, 2.0, "V", "brush drop / amplifier dead zone, all joints"),
    Bound("load_loss", 0.05, 0.4, "-", "transmission loss (1 - efficiency), all joints"),
    Bound("delay_steps", 0.0, 1.0, "samples", "compute delay, rounded to 0 or 1"),
    Bound("kp", 50.0, 400.0, "V/rad", "position gain of FF's and CT's PD (the paper's unknown)"),
    Bound("kd", 1.0, 10.0, "V s/rad", "velocity gain of FF's and CT's PD"),
)


def physical(x: Sequence[float]) -> dict[str, float]:
    """Parameter name -> value for a point ``x`` of the unit cube (CMA-ES's search space)."""
    unit = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0)
    if unit.shape != (len(PARAMETERS),):
        raise ValueError(f"x must hold {len(PARAMETERS)} numbers, got shape {unit.shape}")
    return {b.name: b.low + u * (b.high - b.low) for b, u in zip(PARAMETERS, unit, strict=True)}


def plant_of(values: dict[str, float]) -> dict[str, Any]:
    """The plant mapping (``base`` paper) for fitted ``values`` (:func:`physical`)."""
    _, paper = load_plant("paper")
    return {
        "base": "paper",
        "joint_coulomb": [values[f"joint_coulomb_{j}"] for j in (1, 2, 3)],
        "stiffness": (paper["stiffness"] * values["stiffness_scale"]).tolist(),
        "brush_drop": values["brush_drop"],
        "load_loss": values["load_loss"],
        "delay_steps": float(round(values["delay_steps"])),
    }


def measure(values: dict[str, float], seed: int = 0) -> dict[str, list[float] | None]:
    """RMS joint error (deg) per joint of FF and CT on the fitted plant, one cycle each; None
    for a run that terminated."""
    kwargs = {"plant": plant_of(values)}
    spec = ControlSpec(dt=1e-3, v_max=np.full(3, 32.0))  # the env's period and supply
    out: dict[str, list[float] | None] = {}
    for name in TARGETS:
        agent = make_agent(name, spec, kp=values["kp"], kd=values["kd"])
        result = run_agent(agent, ENV_ID, n_cycles=1, seed=seed, env_kwargs=kwargs, progress=False)
        out[name] = None if result.termination else list(result.cycles[-1].rms_joint_deg)
    return out


def cost(x: Sequence[float]) -> float:
    """Sum of squared relative residuals on Table 1's six numbers at unit-cube point ``x``."""
    rms = measure(physical(x))
    total = 0.0
    for name, target in TARGETS.items():
        if rms[name] is None:
            return FAILED_COST
        total += float(np.sum(((np.asarray(rms[name]) - target) / np.asarray(target)) ** 2))
    return total


@dataclass
class Calibration:
    """The fit: best values, their cost, the measured errors there, and the cost per generation."""

    values: dict[str, float]
    cost: float
    rms: dict[str, list[float] | None]
    history: list[float]
    evaluations: int


def calibrate(
    generations: int = 12,
    popsize: int = 8,
    seed: int = 0,
    workers: int = 2,
    report: Callable[[int, float], None] | None = None,
) -> Calibration:
    """Fit :data:`PARAMETERS` to :data:`TARGETS` with CMA-ES from the middle of the bounds.

    :param generations: CMA-ES iterations.
    :param popsize: candidates per generation, evaluated ``workers`` at a time in processes.
    :param seed: CMA-ES's seed (the runs themselves use encoder-noise seed 0).
    :param report: called after each generation with its index and the best cost so far.
    """
    import cma

    for name, value in (("generations", generations), ("popsize", popsize), ("workers", workers)):
        if not (isinstance(value, int) and value >= 1):
            raise ValueError(f"{name}={value!r} must be an int >= 1")
    es = cma.CMAEvolutionStrategy(
        [0.5] * len(PARAMETERS),
        0.25,
        {"bounds": [0.0, 1.0], "popsize": popsize, "seed": seed + 1, "verbose": -9},
    )
    history: list[float] = []
    best_x, best_f = None, np.inf
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for g in range(generations):
            xs = es.ask()
            fs = list(pool.map(cost, xs))
            es.tell(xs, fs)
            i = int(np.argmin(fs))
            if fs[i] < best_f:
                best_x, best_f = np.asarray(xs[i]), float(fs[i])
            history.append(best_f)
            if report is not None:
                report(g, best_f)
    values = physical(best_x)
    return Calibration(values, best_f, measure(values), history, generations * popsize)


def preset_document(cal: Calibration) -> dict[str, Any]:
    """The fitted plant in the preset format, every number with its origin."""
    doc = json.loads(preset_path("paper").read_text())
    fitted = plant_of(cal.values)
    bounds = {b.name: b for b in PARAMETERS}
    # preset key -> the fitted parameter it comes from
    origin = {"joint_coulomb": "joint_coulomb_1", "stiffness": "stiffness_scale",
              "brush_drop": "brush_drop", "load_loss": "load_loss",
              "delay_steps": "delay_steps"}  # fmt: skip
    for key, name in origin.items():
        b = bounds[name]
        what = "joint_coulomb_1..3" if key == "joint_coulomb" else name
        doc["parameters"][key] = {
            **doc["parameters"][key],
            "value": fitted[key],
            "source": "fitted by crs-gym calibrate (CMA-ES) to the paper's Table 1 only, "
            f"{what} within [{b.low:g}, {b.high:g}] {b.unit}",
        }
    doc["name"] = "calibrated"
    doc["calibrated"] = True
    doc["description"] = (
        "The paper preset with friction, compliance, dead zone, transmission loss and delay "
        "fitted to Table 1 (FF and CT joint RMS, figure-8, Tc 8 s) by crs-gym calibrate; "
        f"the fit also chose the PD gains kp = {cal.values['kp']:.1f} V/rad, "
        f"kd = {cal.values['kd']:.2f} V s/rad for FF and CT. Table 2 and Figs. 2-3 held out."
    )
    return doc


def report_markdown(cal: Calibration) -> str:
    """The fit's report: each value with its bound, and the residual on each target."""
    lines = [
        "# Calibration of the paper plant against Table 1",
        "",
        f"CMA-ES, {cal.evaluations} evaluations; cost (sum of squared relative residuals) "
        f"{cal.cost:.4f}. Best cost per generation: " + ", ".join(f"{c:.3f}" for c in cal.history),
        "",
        "| parameter | value | bound | unit | meaning |",
        "|---|---|---|---|---|",
    ]
    for b in PARAMETERS:
        lines.append(f"| {b.name} | {cal.values[b.name]:.4g} | [{b.low:g}, {b.high:g}] | "
                     f"{b.unit} | {b.meaning} |")  # fmt: skip
    lines += ["", "| controller | joint | target (deg) | fitted (deg) | residual |",
              "|---|---|---|---|---|"]  # fmt: skip
    for name, target in TARGETS.items():
        rms = cal.rms[name]
        for j in range(3):
            got = "terminated" if rms is None else f"{rms[j]:.3f}"
            res = "-" if rms is None else f"{(rms[j] - target[j]) / target[j]:+.1%}"
            lines.append(f"| {name.upper()} | {j + 1} | {target[j]:.2f} | {got} | {res} |")
    return "\n".join(lines) + "\n"
