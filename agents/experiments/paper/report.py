"""Tables and claim checks of the reproduction, next to the paper's own numbers (Sec. 5.3).

Every figure here is computed from the runs' per-cycle metrics; nothing is tuned per claim.
Values are means over seeds, with the standard deviation over seeds after ``±``.
"""

from __future__ import annotations

import csv
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.experiments.paper.runs import INITS, JobResult, Settings

#: Table 1 of the paper: RMS joint error (deg), joints 1-3 and average.
PAPER_TABLE1 = {"ff": (1.75, 0.88, 1.51, 1.38), "ct": (1.82, 1.05, 1.78, 1.55)}
#: Table 2 of the paper: task-space RMS error (mm), x, y, z and average, first/last cycle.
PAPER_TABLE2 = {
    ("rbd", "first"): (5.21, 19.45, 0.51, 8.39),
    ("rbd", "last"): (4.17, 14.33, 0.35, 6.28),
    ("gravity", "first"): (6.55, 19.91, 0.78, 9.08),
    ("gravity", "last"): (4.21, 15.12, 0.37, 6.57),
    ("mb", "first"): (4.78, 16.54, 0.52, 7.28),
    ("mb", "last"): (4.20, 14.25, 0.33, 6.26),
}
INIT_NAMES = {"mb": "MB", "rbd": "RBD", "gravity": "Grav"}
#: "All converge": the last cycles' average errors lie within this fraction of their mean.
CONVERGENCE_SPREAD = 0.25


@dataclass
class Series:
    """Per-cycle metrics of one run label, stacked over seeds: arrays ``(seeds, cycles, ...)``."""

    joint: NDArray[np.float64]  # (S, C, 3) deg
    task: NDArray[np.float64]  # (S, C, 3) mm
    num_rfs: NDArray[np.float64] | None  # (S, C, 3) or None
    wall_time_s: NDArray[np.float64]  # (S,)
    terminations: list[str]

    @property
    def joint_avg(self) -> NDArray[np.float64]:
        """(S, C) average over joints."""
        return self.joint.mean(axis=2)

    @property
    def task_avg(self) -> NDArray[np.float64]:
        """(S, C) average over axes."""
        return self.task.mean(axis=2)


def collect(results: list[JobResult]) -> dict[str, Series]:
    """Group the runs by label; seeds in ascending order. A terminated run keeps its cycles."""
    grouped: dict[str, list[JobResult]] = defaultdict(list)
    for r in results:
        grouped[r.job.label].append(r)
    series = {}
    for label, runs in grouped.items():
        runs.sort(key=lambda r: r.job.seed)
        n = min(len(r.run["cycles"]) for r in runs)
        joint = np.array([[c["rms_joint_deg"] for c in r.run["cycles"][:n]] for r in runs])
        task = np.array([[c["rms_task_mm"] for c in r.run["cycles"][:n]] for r in runs])
        rfs = [[c["num_rfs"] for c in r.run["cycles"][:n]] for r in runs]
        series[label] = Series(
            joint=joint.reshape(len(runs), n, 3),
            task=task.reshape(len(runs), n, 3),
            num_rfs=None if rfs[0][0] is None else np.array(rfs, dtype=float),
            wall_time_s=np.array([r.run["wall_time_s"] for r in runs]),
            terminations=[r.run["termination"] for r in runs if r.run["termination"]],
        )
    return series


def pm(values: NDArray[np.float64] | list[float], digits: int = 2) -> str:
    """``mean ± std`` over seeds (just the mean for one seed)."""
    v = np.asarray(values, dtype=float)
    if v.size == 1:
        return f"{v.item():.{digits}f}"
    return f"{v.mean():.{digits}f} ± {v.std(ddof=1):.{digits}f}"


def _markdown(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


@dataclass
class Table:
    """A table as header + rows of strings, written as Markdown and CSV."""

    header: list[str]
    rows: list[list[str]]

    def markdown(self) -> str:
        """GitHub-flavoured Markdown."""
        return _markdown(self.header, self.rows)

    def write(self, stem: Path) -> None:
        """``stem.md`` and ``stem.csv``."""
        stem.with_suffix(".md").write_text(self.markdown())
        with stem.with_suffix(".csv").open("w", newline="") as f:
            csv.writer(f).writerows([self.header, *self.rows])


def table1(series: dict[str, Series]) -> Table:
    """FF vs CT (and PD): RMS joint error (deg) per joint and average over the fixed runs."""
    rows = []
    for label in ("ff", "ct", "pd"):
        s = series[label]
        per_seed = s.joint.mean(axis=1)  # (S, 3): mean over cycles
        cells = [pm(per_seed[:, j]) for j in range(3)] + [pm(per_seed.mean(axis=1))]
        paper = PAPER_TABLE1.get(label)
        rows.append(
            [label.upper(), *cells, " / ".join(f"{p:.2f}" for p in paper) if paper else "–"]
        )
    return Table(
        ["controller", "joint 1", "joint 2", "joint 3", "avg", "paper (1 / 2 / 3 / avg)"], rows
    )


def table2(series: dict[str, Series]) -> Table:
    """LWPR-FF by initialisation: task-space RMS (mm) in the first and the last cycle."""
    rows = []
    for init in ("rbd", "gravity", "mb"):
        s = series[f"lwpr-{init}"]
        for when, c in (("first", 0), ("last", -1)):
            task = s.task[:, c, :]
            cells = [pm(task[:, a]) for a in range(3)] + [pm(task.mean(axis=1))]
            paper = PAPER_TABLE2[(init, when)]
            rows.append(
                [
                    f"{INIT_NAMES[init]} {'Initial' if when == 'first' else 'Final'}",
                    *cells,
                    " / ".join(f"{p:.2f}" for p in paper),
                ]
            )
    for label in ("ff", "pd"):
        task = series[label].task.mean(axis=1)
        rows.append(
            [
                f"{label.upper()} (fixed)",
                *[pm(task[:, a]) for a in range(3)],
                pm(task.mean(axis=1)),
                "–",
            ]
        )
    return Table(["RMS error (mm)", "x", "y", "z", "avg", "paper (x / y / z / avg)"], rows)


@dataclass
class Claim:
    """One of the paper's Sec. 5.3 statements, checked on the measured numbers."""

    claim: str
    paper: str
    measured: str
    holds: bool


def _first_last(s: Series) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    return s.joint_avg[:, 0], s.joint_avg[:, -1]


def claims(series: dict[str, Series]) -> list[Claim]:
    """The paper's claims, each with its measured evidence (seed means)."""
    out = []
    ff, ct, pd = (series[k].joint_avg.mean() for k in ("ff", "ct", "pd"))
    out.append(
        Claim(
            "FF beats CT (avg joint RMS)", "1.38 < 1.55 deg", f"{ff:.3f} vs {ct:.3f} deg", ff < ct
        )
    )
    first = {i: _first_last(series[f"lwpr-{i}"])[0].mean() for i in INITS}
    last = {i: _first_last(series[f"lwpr-{i}"])[1].mean() for i in INITS}
    fmt = ", ".join
    out.append(
        Claim(
            "MB is best in the first cycle",
            "MB < RBD, Grav (Fig. 2)",
            fmt(f"{INIT_NAMES[i]} {first[i]:.3f}" for i in INITS) + " deg",
            first["mb"] < min(first["rbd"], first["gravity"]),
        )
    )
    out.append(
        Claim(
            "RBD beats gravity-only in the first cycle",
            "RBD < Grav (Fig. 2)",
            f"{first['rbd']:.3f} vs {first['gravity']:.3f} deg",
            first["rbd"] < first["gravity"],
        )
    )
    spread = (max(last.values()) - min(last.values())) / np.mean(list(last.values()))
    out.append(
        Claim(
            f"all initialisations converge (last cycles within {CONVERGENCE_SPREAD:.0%})",
            "6.26-6.57 mm (5 %)",
            fmt(f"{INIT_NAMES[i]} {last[i]:.3f}" for i in INITS) + f" deg; spread {spread:.0%}",
            spread < CONVERGENCE_SPREAD,
        )
    )
    out.append(
        Claim(
            "every LWPR-FF ends below FF",
            "Fig. 2",
            f"max last {max(last.values()):.3f} vs FF {ff:.3f} deg",
            max(last.values()) < ff,
        )
    )
    out.append(
        Claim(
            "FF beats LWPR-FF (RBD) in the first cycle",
            "Sec. 5.3",
            f"{ff:.3f} vs {first['rbd']:.3f} deg",
            ff < first["rbd"],
        )
    )
    out.append(
        Claim(
            "FF beats LWPR-FF (MB) in the first cycle",
            "Sec. 5.3",
            f"{ff:.3f} vs {first['mb']:.3f} deg",
            ff < first["mb"],
        )
    )
    y_largest = []
    for init in INITS:
        task = series[f"lwpr-{init}"].task.mean(axis=0)  # (C, 3)
        y_largest += [bool(np.argmax(task[0]) == 1), bool(np.argmax(task[-1]) == 1)]
    out.append(
        Claim(
            "y error is the largest task axis (LWPR rows of Table 2)",
            "6 of 6 rows",
            f"{sum(y_largest)} of {len(y_largest)} rows",
            all(y_largest),
        )
    )
    pd_task = series["pd"].task.mean(axis=(0, 1))
    out.append(
        Claim(
            "PD's worst axis is z (no gravity compensation)",
            "Fig. 3",
            "PD x/y/z " + " / ".join(f"{v:.2f}" for v in pd_task) + " mm",
            bool(np.argmax(pd_task) == 2),
        )
    )
    rbd_z = series["lwpr-rbd"].task[:, 0, 2].mean()
    out.append(
        Claim(
            "LWPR-FF (RBD) has a much smaller z error than PD from the first cycle",
            "Fig. 3",
            f"{rbd_z:.2f} vs {pd_task[2]:.2f} mm",
            rbd_z < 0.5 * pd_task[2],
        )
    )
    out.append(
        Claim(
            "PD is the worst controller",
            "Sec. 5.3, Fig. 3",
            f"PD {pd:.3f} deg vs FF {ff:.3f}, CT {ct:.3f}",
            pd > max(ff, ct),
        )
    )
    return out


def payload_claims(series: dict[str, Series], settings: Settings) -> list[Claim]:
    """The robustness experiment's expectations (issue text, not the paper's): a payload the
    nominal model does not know changes FF's error for good, and LWPR-FF learns it away.

    "Re-adapts" means the last cycle has recovered more than half of the error jump that the
    payload caused; "changes for good" that FF's last cycle differs from its unloaded one by
    more than 10 %.
    """
    k = settings.payload_cycle
    ff = series["ff-payload"].task_avg.mean(axis=0)
    lw = series["lwpr-rbd-payload"].task_avg.mean(axis=0)
    jump = lw[k] - lw[k - 1]
    recovered = (lw[k] - lw[-1]) / jump if jump > 0 else float("nan")
    return [
        Claim(
            "a payload changes FF's error and it stays changed",
            "(issue: jumps and stays)",
            f"{ff[k - 1]:.2f} -> {ff[k]:.2f} -> {ff[-1]:.2f} mm",
            abs(ff[-1] - ff[k - 1]) > 0.1 * ff[k - 1],
        ),
        Claim(
            "FF's error grows with the payload",
            "(issue: jumps)",
            f"{ff[k - 1]:.2f} -> {ff[k]:.2f} mm",
            ff[k] > ff[k - 1],
        ),
        Claim(
            "LWPR-FF re-adapts to the payload (recovers > 50 % of the jump)",
            "(issue: re-adapts)",
            f"{lw[k - 1]:.2f} -> {lw[k]:.2f} -> {lw[-1]:.2f} mm ({recovered:.0%} recovered)",
            bool(recovered > 0.5),
        ),
    ]


def claims_table(items: list[Claim]) -> Table:
    """Claim / paper / this run / holds?"""
    return Table(
        ["claim", "paper", "this run", "holds?"],
        [[c.claim, c.paper, c.measured, "yes" if c.holds else "**no**"] for c in items],
    )


def payload_table(series: dict[str, Series], settings: Settings) -> Table:
    """Average task error (mm) before the payload, in its first cycle, and at the end."""
    k = settings.payload_cycle
    rows = []
    for label, name in (("ff-payload", "FF"), ("lwpr-rbd-payload", "LWPR-FF (RBD)")):
        t = series[label].task_avg
        rows.append([name, pm(t[:, k - 1]), pm(t[:, k]), pm(t[:, -1])])
    header = [
        "controller",
        f"cycle {k - 1} (no load)",
        f"cycle {k} (+{settings.payload_kg:g} kg)",
        f"cycle {settings.cycles - 1}",
    ]
    return Table(header, rows)


def comparison_table(series: dict[str, Series], residual_training: dict[str, Any]) -> Table:
    """Every controller side by side: avg joint (deg) and task (mm) error, and what it cost."""
    rows = []
    for label, name in (("pd", "PD"), ("ff", "FF"), ("ct", "CT")):
        s = series[label]
        rows.append(
            [name, pm(s.joint_avg.mean(axis=1), 3), pm(s.task_avg.mean(axis=1)), "none (fixed)"]
        )
    for init in INITS:
        s = series[f"lwpr-{init}"]
        n = s.joint.shape[1]
        cost = f"online, {n} cycles" + (" + motor babbling" if init == "mb" else "")
        rows.append(
            [
                f"LWPR-FF ({INIT_NAMES[init]}) first cycle",
                pm(s.joint_avg[:, 0], 3),
                pm(s.task_avg[:, 0]),
                "–",
            ]
        )
        rows.append(
            [
                f"LWPR-FF ({INIT_NAMES[init]}) last cycle",
                pm(s.joint_avg[:, -1], 3),
                pm(s.task_avg[:, -1]),
                cost,
            ]
        )
    for label, info in residual_training.items():
        if label not in series:
            continue
        s = series[label]
        config = info.get("config", {})
        base = str(config.get("base", "?")).upper()
        what = " (reference only)" if config.get("reference_only") else ""
        cost = (
            f"{str(config.get('algo', 'rl')).upper()}, {info['steps']:,} steps, "
            f"{info['wall_time_s'] / 60:.0f} min offline"
            if "steps" in info and "wall_time_s" in info
            else "offline RL"
        )
        rows.append(
            [
                f"residual over {base}{what}",
                pm(s.joint_avg.mean(axis=1), 3),
                pm(s.task_avg.mean(axis=1)),
                cost,
            ]
        )
    return Table(["controller", "joint RMS avg (deg)", "task RMS avg (mm)", "learning cost"], rows)


def per_cycle_rows(series: dict[str, Series]) -> list[list[Any]]:
    """Long-format rows: label, seed index, cycle, joint errors, task errors, RF counts."""
    rows: list[list[Any]] = [
        [
            "label",
            "seed_index",
            "cycle",
            "joint1_deg",
            "joint2_deg",
            "joint3_deg",
            "joint_avg_deg",
            "x_mm",
            "y_mm",
            "z_mm",
            "task_avg_mm",
            "rfs_1",
            "rfs_2",
            "rfs_3",
        ]
    ]
    for label, s in series.items():
        for i in range(s.joint.shape[0]):
            for c in range(s.joint.shape[1]):
                rfs = [""] * 3 if s.num_rfs is None else [int(v) for v in s.num_rfs[i, c]]
                rows.append(
                    [
                        label,
                        i,
                        c,
                        *np.round(s.joint[i, c], 5),
                        round(s.joint_avg[i, c], 5),
                        *np.round(s.task[i, c], 4),
                        round(s.task_avg[i, c], 4),
                        *rfs,
                    ]
                )
    return rows
