"""What the claims depend on: every claim of Sec. 5.3 re-checked with one choice changed.

The paper leaves some choices unstated (the prior's strength, ``init_D``, whether the model
learns during the lead-in), the task has free sizes (Tc, the figure-8's size, the encoder
noise), and the plant's effects are this project's model of the real arm. :data:`VARIANTS`
changes one of them at a time from the defaults; each variant runs the reproduction's PD, FF,
CT and LWPR-FF runs (:func:`agents.experiments.paper.runs.plan`, without the payload and
residual runs) in one sweep, and :func:`agents.experiments.paper.claims.claims` checks every
claim on each. The result is claim x variant -> holds / fails with its margin
(:func:`sensitivity_table`, :func:`sensitivity_figure`), so a reader sees which outcome comes
from the arm and which from an unstated choice. The defaults themselves stay as they are.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from agents.experiments.calibrate import TABLE1_TOLERANCE
from agents.experiments.paper import paper_numbers as paper
from agents.experiments.paper.claims import Claim, claims
from agents.experiments.paper.records import Series, collect
from agents.experiments.paper.runs import Settings, plan
from agents.experiments.paper.tables import Table
from agents.experiments.plotting import OKABE_ITO, save_figure
from agents.experiments.runspec import RunSpec, digest
from agents.experiments.sweep import RunRecord, run_sweep
from crs_gym.presets import PRESETS

#: Separates a variant's name from a run's label in the sweep (``tc-6~lwpr-rbd``).
SEP = "~"


@dataclass(frozen=True)
class Variant:
    """One change from the defaults.

    :param name: file-safe name (``tc-6``).
    :param group: ``baseline``, ``learner`` (an unstated LWPR-FF choice), ``task`` or
        ``plant`` (one effect of the plant switched off).
    :param meaning: what changes, and the default it replaces.
    :param env_kwargs: ``gym.make`` arguments over the experiment's.
    :param plant: plant parameters over the experiment's preset.
    :param lwpr_ff: LWPR-FF options (:attr:`Settings.lwpr_ff`).
    """

    name: str
    group: str
    meaning: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    plant: dict[str, Any] = field(default_factory=dict)
    lwpr_ff: dict[str, Any] = field(default_factory=dict)


def _off(name: str, meaning: str, **plant: float) -> Variant:
    return Variant(name, "plant", meaning, plant=plant)


def _lwpr(name: str, meaning: str, **params: float) -> Variant:
    return Variant(name, "learner", meaning, lwpr_ff={"lwpr": params})


#: The variants, the defaults first.
VARIANTS: tuple[Variant, ...] = (
    Variant("default", "baseline", "the defaults"),
    _lwpr(
        "prior-weight-5",
        "a prior RF counts as 5 pseudo-points (default 2 n_in + 1 = 19)",
        prior_weight=5.0,
    ),
    _lwpr(
        "prior-weight-200",
        "a prior RF counts as 200 pseudo-points (default 19)",
        prior_weight=200.0,
    ),
    _lwpr(
        "previous-settings",
        "init_D 4, w_gen 0.2, init_alpha 10: the settings before 0.2 (default: the reference "
        "library's 25, 0.1, 50)",
        init_D=4.0,
        w_gen=0.2,
        init_alpha=10.0,
    ),
    _lwpr("init-D-8", "init_D 8: wider new RFs (default 25)", init_D=8.0),
    Variant(
        "every-sample",
        "learner",
        "the model updated at every 1 ms sample (default 100 Hz, the paper's)",
        lwpr_ff={"update_every": 1},
    ),
    Variant(
        "no-lead-in-learning",
        "learner",
        "learning starts at cycle 0 (default: during the 1 s lead-in too)",
        lwpr_ff={"learn_from_s": 1.0},
    ),
    Variant("tc-6", "task", "Tc 6 s (default 8)", env_kwargs={"Tc": 6.0}),
    Variant("tc-12", "task", "Tc 12 s (default 8)", env_kwargs={"Tc": 12.0}),
    Variant(
        "small-figure-8",
        "task",
        "figure-8 half-widths 0.07 m (default 0.10)",
        env_kwargs={"path_params": {"a": 0.07, "b": 0.07}},
    ),
    Variant(
        "noise-0",
        "task",
        "encoder quantisation only (default noise 1 count)",
        env_kwargs={"sensor_noise": 0.0},
    ),
    Variant(
        "noise-3", "task", "encoder noise 3 counts (default 1)", env_kwargs={"sensor_noise": 3.0}
    ),
    _off("rigid", "rigid joints, link-side encoders (no flexspline)", stiffness=0.0),
    _off("no-lugre", "tanh Coulomb friction instead of LuGre/Stribeck", lugre_sigma0=0.0),
    _off("no-ripple", "no wave-generator ripple", ripple_amplitude=0.0),
    _off("no-delay", "no compute delay", delay_steps=0.0),
    _off("ideal-amplifier", "no amplifier lag or gain error", amp_bandwidth=0.0, gain_error=0.0),
    _off("no-thermal", "no winding heating", temp_coeff=0.0),
    _off("no-brush-drop", "no brush drop / dead zone", brush_drop=0.0),
    _off("no-link-friction", "no link-side Coulomb friction", joint_coulomb=0.0),
    _off("no-load-loss", "no load-dependent transmission loss", load_loss=0.0),
)


def variant_settings(base: Settings, variant: Variant) -> Settings:
    """``base`` with ``variant``'s changes.

    :raises ValueError: for a plant change on a plant that is not a preset.
    """
    plant: str | dict[str, Any] = base.plant
    if variant.plant:
        if not (isinstance(base.plant, str) and base.plant in PRESETS):
            raise ValueError(f"plant variants need a preset plant ({list(PRESETS)}), "
                             f"not {base.plant!r}")  # fmt: skip
        plant = {"base": base.plant, **variant.plant}
    return replace(
        base,
        env_kwargs={**base.env_kwargs, **variant.env_kwargs},
        plant=plant,
        lwpr_ff={**base.lwpr_ff, **variant.lwpr_ff},
    )


@dataclass
class SensitivityPlan:
    """The sweep of a sensitivity study.

    :param specs: every distinct run, labelled ``<variant>~<run label>`` by the first variant
        that needs it; a run a later variant does not change (e.g. PD under a learner variant)
        is run once and shared.
    :param members: variant name -> (run label, label of the sweep run that stands for it).
    """

    specs: list[RunSpec]
    members: dict[str, list[tuple[str, str]]]


def sensitivity_plan(base: Settings, variants: Sequence[Variant] = VARIANTS) -> SensitivityPlan:
    """Every run of every variant (no payload, residual or learner-comparison runs, no
    traces), each distinct run once."""
    names = [v.name for v in variants]
    if len(set(names)) != len(names):
        raise ValueError(f"variant names must be distinct: {names}")
    return study_plan({v.name: variant_settings(base, v) for v in variants})


def study_plan(settings: dict[str, Settings]) -> SensitivityPlan:
    """Every run of the reproduction under each named settings (no payload, residual or
    learner-comparison runs, no traces), each distinct run once: the runs the claims need.

    :raises ValueError: for a name holding :data:`SEP`.
    """
    if any(SEP in n for n in settings):
        raise ValueError(f"variant names must be free of {SEP!r}: {list(settings)}")
    specs: list[RunSpec] = []
    members: dict[str, list[tuple[str, str]]] = {}
    first: dict[str, str] = {}  # digest of a run's description -> its sweep label
    for name, chosen in settings.items():
        members[name] = []
        for spec in plan(replace(chosen, learners=False)):
            if spec.label.endswith("-payload"):
                continue
            spec = replace(spec, trace_cycles=())
            key = digest(spec.description())
            if key not in first:
                first[key] = f"{name}{SEP}{spec.label}"
                specs.append(replace(spec, label=first[key]))
            members[name].append((spec.label, first[key]))
    return SensitivityPlan(specs, members)


def member_series(
    records: list[RunRecord], members: dict[str, list[tuple[str, str]]]
) -> dict[str, dict[str, Series]]:
    """Each variant's runs as arrays under their own run labels (``members`` of a
    :class:`SensitivityPlan`)."""
    by_label: dict[str, list[RunRecord]] = defaultdict(list)
    for record in records:
        by_label[record.spec.label].append(record)
    return {
        name: collect([replace(r, spec=replace(r.spec, label=label))
                       for label, sweep_label in runs for r in by_label[sweep_label]])
        for name, runs in members.items()
    }  # fmt: skip


def run_study(
    study: SensitivityPlan,
    out: Path,
    workers: int = 2,
    backend: str = "local",
    address: str | None = None,
    resume: bool = False,
) -> dict[str, dict[str, Series]]:
    """Run a study's runs in one sweep into ``out`` (records only, no store) and return each
    member's runs as arrays (:func:`member_series`).

    :raises RuntimeError: naming the runs that failed, after the rest finished and were saved.
    """
    sweep = run_sweep(study.specs, out, backend, workers, address, resume=resume, store=False)
    if sweep.failures:
        raise RuntimeError(
            f"{len(sweep.failures)} of {len(study.specs)} runs failed:\n"
            + "\n".join(sweep.failures)
        )
    return member_series(sweep.records, study.members)


def _cell(c: Claim) -> str:
    unit = "" if c.unit == "ratio" else f" {c.unit}"
    return ("yes " if c.holds else "**no** ") + f"{c.margin:+.3g}{unit}"


def sensitivity_table(
    checked: dict[str, list[Claim]],
    variants: Sequence[Variant],
    table1: Mapping[str, Sequence[float]] | None = None,
) -> Table:
    """Claims as rows, variants as columns: ``yes +0.12 deg`` / ``**no** -0.05 mm``; with
    ``table1``, whether each variant still fits Table 1 (:func:`claims_grid`)."""
    return claims_grid(checked, [v.name for v in variants if v.name in checked], table1)


def table1_residuals(series: dict[str, Series]) -> list[float]:
    """Relative residuals of a study's own Table 1 on the paper's: FF then CT, joints 1-3, each
    the fixed run's encoder joint error averaged over its cycles and seeds."""
    return [float(series[k].joint[:, :, j].mean()) / paper.TABLE1[k][j] - 1.0
            for k in ("ff", "ct") for j in range(3)]  # fmt: skip


def table1_table(table1: Mapping[str, Sequence[float]], names: Sequence[str]) -> Table:
    """Each of ``names``' own Table 1 (:func:`table1_residuals`, the paper's Table 1 beside):
    FF and CT per joint in degrees with the residual, and whether all six stay within
    :data:`TABLE1_TOLERANCE`."""
    targets = [paper.TABLE1[k][j] for k in ("ff", "ct") for j in range(3)]
    header = ["variant", *(f"{k.upper()} {j + 1} (deg)" for k in ("ff", "ct") for j in range(3))]
    rows = [["Table 1 (the paper)", *(f"{t:.2f}" for t in targets), ""]]
    for name in names:
        pairs = zip(targets, table1[name], strict=True)
        cells = [f"{t * (1 + r):.3f} ({r:+.0%})" for t, r in pairs]
        fits = max(abs(r) for r in table1[name]) <= TABLE1_TOLERANCE
        rows.append([name, *cells, "yes" if fits else "**no**"])
    return Table([*header, f"fits (within ±{TABLE1_TOLERANCE:.0%})"], rows)


def _table1_cell(residuals: Sequence[float]) -> str:
    worst = max(residuals, key=abs)
    if abs(worst) <= TABLE1_TOLERANCE:
        return f"{worst:+.0%} (fits)"
    return f"**{worst:+.0%} (leaves Table 1)**"


def claims_grid(
    checked: dict[str, list[Claim]],
    names: Sequence[str],
    table1: Mapping[str, Sequence[float]] | None = None,
) -> Table:
    """Claims as rows, ``names`` (keys of ``checked``) as columns, each cell ``yes +0.12 deg``
    or ``**no** -0.05 mm``, and a last row counting the claims that hold.

    :param table1: name -> :func:`table1_residuals`; adds a first row with the largest of the
        six, marked where it is beyond :data:`TABLE1_TOLERANCE` (the variant leaves Table 1).
    """
    first = checked[names[0]]
    rows = []
    if table1 is not None:
        label = f"Table 1: the largest of the six residuals (fits: within ±{TABLE1_TOLERANCE:.0%})"
        rows.append([label, *(_table1_cell(table1[n]) for n in names)])
    for i, c in enumerate(first):
        rows.append([c.claim, *(_cell(checked[n][i]) for n in names)])
    held = [str(sum(c.holds for c in checked[n])) for n in names]
    rows.append([f"claims that hold (of {len(first)})", *held])
    return Table(["claim", *names], rows)


def variants_table(variants: Sequence[Variant]) -> Table:
    """The variants: name, group and what changes."""
    return Table(["variant", "group", "change"], [[v.name, v.group, v.meaning] for v in variants])


def flips(checked: dict[str, list[Claim]], baseline: str = "default") -> dict[str, list[str]]:
    """Claim -> the variants under which its outcome differs from ``baseline``'s."""
    out: dict[str, list[str]] = {}
    for i, c in enumerate(checked[baseline]):
        changed = [n for n, cs in checked.items() if n != baseline and cs[i].holds != c.holds]
        if changed:
            out[c.claim] = changed
    return out


def sensitivity_figure(
    checked: dict[str, list[Claim]], variants: Sequence[Variant], path: Path
) -> Path:
    """Claim x variant grid: blue holds, orange (and ✗) fails, the margin written in each cell
    (its unit is the claim's: deg, mm or a ratio)."""
    return claims_figure(
        checked,
        [v.name for v in variants if v.name in checked],
        path,
        "the one choice changed (variant)",
        "Claims (rows) under one change each (columns)",
    )


def claims_figure(
    checked: dict[str, list[Claim]], names: Sequence[str], path: Path, xlabel: str, title: str
) -> Path:
    """Claim x ``names`` grid (keys of ``checked``): blue holds, orange (and ✗) fails, the
    margin in each cell in the claim's unit; ``title`` is followed by the colour key."""
    first = checked[names[0]]
    holds = np.array([[checked[n][i].holds for n in names] for i in range(len(first))])
    fig, ax = plt.subplots(figsize=(6.0 + 0.55 * len(names), 1.6 + 0.34 * len(first)))
    fails_holds = [OKABE_ITO["orange"], OKABE_ITO["sky blue"]]  # colour-blind safe, light
    ax.imshow(holds, cmap=matplotlib.colors.ListedColormap(fails_holds),
              vmin=0, vmax=1, aspect="auto")  # fmt: skip
    for i in range(len(first)):
        for j, n in enumerate(names):
            c = checked[n][i]  # the sign and a mark say it too, for print in grey
            mark = "" if c.holds else "✗ "
            ax.text(j, i, f"{mark}{c.margin:+.2g}", ha="center", va="center", fontsize=6)
    ax.set_xticks(range(len(names)), names, rotation=60, ha="right", fontsize=7)
    labels = [c.claim if len(c.claim) < 70 else c.claim[:67] + "..." for c in first]
    ax.set_yticks(range(len(first)), labels, fontsize=7)
    ax.set_xlabel(xlabel, fontsize=8)
    key = "blue holds, orange (✗) fails; margin in the claim's unit"
    ax.set_title(f"{title}\n{key}", fontsize=8)  # two lines: a few columns are narrow
    return save_figure(fig, path)


def run_sensitivity(
    base: Settings,
    out: Path,
    variants: Sequence[Variant] = VARIANTS,
    workers: int = 2,
    backend: str = "local",
    address: str | None = None,
    resume: bool = False,
) -> dict[str, list[Claim]]:
    """Run every variant's runs in one sweep into ``out`` and write ``sensitivity.md/.csv``,
    ``table1.md/.csv`` (each variant's own Table 1), ``variants.md/.csv`` and
    ``sensitivity.png``.

    :return: variant name -> its checked claims.
    :raises RuntimeError: naming the runs that failed, after the rest finished and were saved.
    """
    series_by = run_study(sensitivity_plan(base, variants), out, workers, backend, address, resume)
    checked = {name: claims(series) for name, series in series_by.items()}
    table1 = {name: table1_residuals(series) for name, series in series_by.items()}
    sensitivity_table(checked, variants, table1).write(out / "sensitivity")
    table1_table(table1, [v.name for v in variants if v.name in table1]).write(out / "table1")
    variants_table(variants).write(out / "variants")
    sensitivity_figure(checked, variants, out / "sensitivity.png")
    return checked
