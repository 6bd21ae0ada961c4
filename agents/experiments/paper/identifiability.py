"""What Table 1 determines: the held-out results on several plants that each fit Table 1.

Table 1's six numbers (FF's and CT's joint errors) are the only measurements the plant is
fitted to. Several plants fit them, each with other effects free (an
:class:`~agents.experiments.identifications.Identification`: ``crs-gym calibrate --identification
NAME``): friction alone, LuGre's presliding memory, the flexspline's compliance, the
amplifier's lag... Some of those effects a ``(q, q̇, q̈)`` map cannot represent, so a learner
such as LWPR-FF may remove more or less of the error on one plant than on another.

:func:`run_identifiability` runs the held-out part of the reproduction on each fitted plant
(PD, FF, CT and LWPR-FF with the three initialisations, the runs of
:func:`agents.experiments.paper.sensitivity.study_plan`) and checks every claim of
:mod:`agents.experiments.paper.claims` on each. A claim with the same outcome on every
identification that fits Table 1 (each error within
:data:`agents.experiments.calibrate.TABLE1_TOLERANCE`, 15 %) is one Table 1 determines (on these
plants); one whose outcome differs is one Table 1 leaves open.

**The default preset's criterion** (:func:`choose_default`), written before any held-out run of
the alternatives: the lowest Table 1 cost (:func:`agents.experiments.calibrate.cost_of`) among
the identifications with all six Table 1 errors within ±15 % and every fitted parameter inside
its bound. Nothing here reads a held-out result to choose it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from agents.experiments import calibrate as cal
from agents.experiments import identifications as ids
from agents.experiments.paper import paper_numbers as paper
from agents.experiments.paper.claims import INITS, Claim, claims
from agents.experiments.paper.records import Series
from agents.experiments.paper.runs import Settings, plant_gains
from agents.experiments.paper.sensitivity import (
    SEP,
    claims_figure,
    claims_grid,
    run_study,
    study_plan,
    table1_residuals,
)
from agents.experiments.paper.tables import Table
from agents.experiments.plotting import OKABE_ITO, save_figure
from agents.files import atomic_write_text
from crs_gym.presets import PRESETS, preset_path, read_plant_file

#: What the study writes into its folder, besides the sweep's runs.
OUTPUTS = (
    "identifications.csv",
    "identifications.md",
    "claims.csv",
    "claims_grid.md",
    "table2.md",
    "claims.png",
    "curves.png",
)


@dataclass(frozen=True)
class Identified:
    """A plant fitted to Table 1 (a plant file written by ``crs-gym calibrate``).

    :param name: its identification (:data:`agents.experiments.identifications.IDENTIFICATIONS`).
    :param plant: the env's ``plant`` argument: a preset name or the file's path.
    :param values: fitted parameter -> value, in the identification's order (gains last).
    :param cost: Table 1 cost at the fit.
    :param rms: Table 1's errors at the fit (deg, encoders, seed 0, one cycle), ``ff``/``ct``.
    """

    name: str
    plant: str
    values: dict[str, float]
    cost: float
    rms: dict[str, list[float]]

    @property
    def bounds(self) -> tuple[ids.Bound, ...]:
        """The fitted parameters' bounds (the default gain bound)."""
        return ids.parameters(name=self.name)

    @property
    def residuals(self) -> list[float]:
        """Relative residuals on Table 1's six numbers: FF 1-3, then CT 1-3."""
        return [(got - want) / want for key, target in cal.TARGETS.items()
                for got, want in zip(self.rms[key], target, strict=True)]  # fmt: skip

    @property
    def fits_table1(self) -> bool:
        """All six Table 1 errors within :data:`cal.TABLE1_TOLERANCE`."""
        return all(abs(r) <= cal.TABLE1_TOLERANCE for r in self.residuals)

    @property
    def in_bounds(self) -> bool:
        """Every fitted parameter inside its bound."""
        return all(b.low <= self.values[b.name] <= b.high for b in self.bounds)


def _number(where: str, field: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{where}: {field}={value!r} must be a finite number")
    return float(value)


def read_identified(plant: str | Path) -> Identified:
    """The fit in a plant file (or a preset's): which identification, its values, cost and
    Table 1 errors. A file without an ``identification`` entry is the ``friction`` one (fits
    made before the entry existed were of that set).

    :raises ValueError: for a file whose fit or values are missing or malformed, naming it.
    """
    path = preset_path(str(plant)) if str(plant) in PRESETS else Path(plant)
    doc = read_plant_file(path)
    where = f"plant file {str(path)!r}"
    entry = doc.get("identification", {"name": ids.DEFAULT_IDENTIFICATION})
    if not (isinstance(entry, dict) and entry.get("name") in ids.IDENTIFICATIONS):
        raise ValueError(f"{where}: identification={entry!r} must name one of "
                         f"{list(ids.IDENTIFICATIONS)}")  # fmt: skip
    name = str(entry["name"])
    fit, gains = doc.get("fit"), doc.get("gains")
    if not (isinstance(fit, dict) and isinstance(gains, dict)):
        raise ValueError(f"{where}: a fitted plant needs its 'fit' and 'gains' entries")
    rms: dict[str, list[float]] = {}
    for key in cal.TARGETS:
        got = fit.get("rms", {}).get(key) if isinstance(fit.get("rms"), dict) else None
        if not (isinstance(got, list) and len(got) == 3):
            raise ValueError(f"{where}: fit.rms.{key}={got!r} must be 3 numbers (deg)")
        rms[key] = [_number(where, f"fit.rms.{key}[{j}]", v) for j, v in enumerate(got)]
    values = cal.plant_values(str(path), ids.parameters(name=name))
    return Identified(name, str(plant), values, _number(where, "fit.cost", fit.get("cost")), rms)


def choose_default(items: Sequence[Identified]) -> Identified:
    """The default preset's identification by the criterion of the module docstring: the
    lowest Table 1 cost among those that fit Table 1 within :data:`cal.TABLE1_TOLERANCE`, in bounds.

    :raises ValueError: if none qualifies.
    """
    qualified = [i for i in items if i.fits_table1 and i.in_bounds]
    if not qualified:
        raise ValueError(
            f"no identification fits Table 1 within ±{cal.TABLE1_TOLERANCE:.0%} in bounds"
        )
    return min(qualified, key=lambda i: i.cost)


def identifications_table(items: Sequence[Identified]) -> Table:
    """One row per identification: its free parameters, cost, fitted values (blank where a
    parameter is not free), its Table 1 errors (deg) and whether it fits within ±15 %."""
    columns = list(dict.fromkeys(name for i in items for name in i.values))
    errors = [f"{key}_{j}" for key in cal.TARGETS for j in (1, 2, 3)]
    header = ["name", "free_parameters", "cost", *columns, *errors, "within_15pct"]
    rows = []
    for i in items:
        fitted = [f"{i.values[c]:.6g}" if c in i.values else "" for c in columns]
        table1 = [f"{v:.4f}" for key in cal.TARGETS for v in i.rms[key]]
        rows.append([i.name, " ".join(i.values), f"{i.cost:.4f}", *fitted, *table1,
                     "yes" if i.fits_table1 else "no"])  # fmt: skip
    return Table(header, rows)


def claims_long(checked: Mapping[str, list[Claim]]) -> Table:
    """Claim x identification -> holds, margin: one row per pair."""
    rows = [[c.claim, c.source, name, "yes" if c.holds else "no", f"{c.margin:.6g}", c.unit]
            for name, claims in checked.items() for c in claims]  # fmt: skip
    return Table(["claim", "source", "identification", "holds", "margin", "unit"], rows)


def determined(checked: Mapping[str, list[Claim]]) -> list[bool]:
    """Per claim: whether its outcome is the same on every identification in ``checked``."""
    rows = zip(*checked.values(), strict=True)
    return [len({c.holds for c in row}) == 1 for row in rows]


def table2_rows(series_by: Mapping[str, dict[str, Series]]) -> Table:
    """Table 2 (task RMS, mm, first and last cycle of LWPR-FF per initialisation) on each
    identification, with the paper's row beside it."""
    rows = []
    for init in INITS:
        for when, c in (("Initial", 0), ("Final", -1)):
            ref = paper.TABLE2[(init, "first" if c == 0 else "last")]
            row = [f"{init} {when}", " / ".join(f"{v:.2f}" for v in ref)]
            for series in series_by.values():
                task = series[f"lwpr-{init}"].task[:, c, :].mean(axis=0)
                row.append(" / ".join(f"{v:.2f}" for v in (*task, task.mean())))
            rows.append(row)
    header = ["LWPR-FF", "paper (x / y / z / avg)", *series_by]
    return Table(header, rows)


def curves_figure(series_by: Mapping[str, dict[str, Series]], path: Path) -> Path:
    """Learning curves: average task error per cycle of LWPR-FF, one panel per initialisation,
    one line per identification; the paper's first and last Table 2 averages as markers."""
    fig, axes = plt.subplots(1, len(INITS), figsize=(13, 4), sharey=True)
    colors = list(OKABE_ITO.values())
    for ax, init in zip(axes, INITS, strict=True):
        for k, (name, series) in enumerate(series_by.items()):
            e = series[f"lwpr-{init}"].task_avg.mean(axis=0)
            ax.plot(np.arange(e.size), e, color=colors[k % len(colors)], label=name)
        first, last = paper.TABLE2[(init, "first")][3], paper.TABLE2[(init, "last")][3]
        cycles = max(s[f"lwpr-{init}"].task.shape[1] for s in series_by.values())
        ax.plot([0, cycles - 1], [first, last], "k*", ms=9, label="paper (Table 2)")
        ax.set_title(f"LWPR-FF ({init})", fontsize=9)
        ax.set_xlabel("cycle")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("RMS task error, mean of x, y, z (mm, encoders)")
    axes[-1].legend(fontsize=7)
    fig.suptitle("Held-out learning curves on plants that each fit Table 1", fontsize=10)
    return save_figure(fig, path)


def summary_markdown(items: Sequence[Identified], checked: Mapping[str, list[Claim]]) -> str:
    """``identifiability.md``: the identifications, the default the criterion selects, and the
    claims each fitting identification agrees on or not (``checked``: name -> claims)."""
    default = choose_default(items)
    fitting = {i.name: checked[i.name] for i in items if i.fits_table1}
    outside = [i.name for i in items if not i.fits_table1]
    same = determined(fitting)
    first = next(iter(fitting.values()))
    fixed = [f"- {'holds' if c.holds else 'fails'} everywhere: {c.claim}"
             for c, s in zip(first, same, strict=True) if s]  # fmt: skip
    moving = [f"- {c.claim}: holds on "
              + (", ".join(n for n, cs in fitting.items() if cs[k].holds) or "none")
              for k, (c, s) in enumerate(zip(first, same, strict=True)) if not s]  # fmt: skip
    lines = [
        "# Identifiability: what Table 1 determines",
        "",
        f"{len(items)} identifications, each fitted to Table 1 alone by `crs-gym calibrate "
        "--identification NAME` with other effects free; the held-out runs (PD, FF, CT, "
        "LWPR-FF x 3 initialisations) on each. Criterion for the default preset, written "
        "before these runs: the lowest Table 1 cost with all six errors within ±15 % and every "
        f"parameter inside its bound. It selects `{default.name}` (cost {default.cost:.4f}).",
        "",
        identifications_table(items).markdown(),
        f"Outside ±{cal.TABLE1_TOLERANCE:.0%} on Table 1, so left out of what follows: "
        f"{', '.join(outside) or 'none'}.",
        "",
        f"Claims with the same outcome on every identification that fits Table 1 (Table 1 "
        f"determines them, on these plants: {', '.join(fitting)}): {len(fixed)} of "
        f"{len(first)}.",
        "",
        *fixed,
        "",
        f"Claims whose outcome differs between identifications (Table 1 leaves them open): "
        f"{len(moving)}.",
        "",
        *moving,
    ]
    return "\n".join(lines) + "\n"


def run_identifiability(
    items: Sequence[Identified],
    base: Settings,
    out: Path,
    workers: int = 2,
    backend: str = "local",
    address: str | None = None,
    resume: bool = False,
) -> dict[str, list[Claim]]:
    """Run the held-out runs on each identification's plant (sized by ``base``, with its own
    gains) in one sweep into ``out`` and write :data:`OUTPUTS` and ``identifiability.md``.

    :return: identification name -> its checked claims.
    :raises ValueError: for no identification, or two of the same name.
    :raises RuntimeError: naming the runs that failed, after the rest finished and were saved.
    """
    names = [i.name for i in items]
    if not items or len(set(names)) != len(names) or any(SEP in n for n in names):
        raise ValueError(f"identifications must be distinct and at least one: {names}")
    settings = {i.name: replace(base, plant=i.plant, gains=plant_gains(i.plant)) for i in items}
    series_by = run_study(study_plan(settings), out, workers, backend, address, resume)
    checked = {name: claims(series) for name, series in series_by.items()}
    identifications_table(items).write(out / "identifications")
    claims_long(checked).write(out / "claims")
    table1 = {name: table1_residuals(series) for name, series in series_by.items()}
    grid = claims_grid(checked, names, table1)
    grid.write(out / "claims_grid")
    table2 = table2_rows(series_by)
    table2.write(out / "table2")
    claims_figure(checked, names, out / "claims.png", "identification (each fits Table 1)",
                  "Claims (rows) on each identification (columns)")  # fmt: skip
    curves_figure(series_by, out / "curves.png")
    sections = [
        summary_markdown(items, checked),
        "## Table 2 on each identification (task RMS, mm, x / y / z / avg, from the encoders)",
        "",
        table2.markdown(),
        "![learning curves](curves.png)",
        "",
        "## Every claim on each identification (margin in the claim's unit)",
        "",
        "The first row: the largest of the six Table 1 residuals of the held-out runs' own FF "
        f"and CT (their {base.fixed_cycles} cycles, seeds {list(base.seeds)}).",
        "",
        grid.markdown(),
        "![claims](claims.png)",
    ]
    atomic_write_text(out / "identifiability.md", "\n".join(sections) + "\n")
    return checked
