"""The reproduction's tables, next to the paper's numbers, as Markdown and CSV.

Values are means over seeds with the standard deviation over seeds after ``±``.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.experiments.paper import paper_numbers as paper
from agents.experiments.paper.claims import INIT_NAMES, INITS, Claim
from agents.experiments.paper.records import Series
from agents.files import atomic_write_text


def pm(values: NDArray[np.float64] | list[float], digits: int = 2) -> str:
    """``mean ± std`` over seeds (just the mean for one seed)."""
    v = np.asarray(values, dtype=float)
    if v.size == 1:
        return f"{v.item():.{digits}f}"
    return f"{v.mean():.{digits}f} ± {v.std(ddof=1):.{digits}f}"


def csv_text(rows: list[list[Any]]) -> str:
    """``rows`` as CSV text."""
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerows(rows)
    return buffer.getvalue()


@dataclass
class Table:
    """A table as header + rows of strings, written as Markdown and CSV."""

    header: list[str]
    rows: list[list[str]]

    def markdown(self) -> str:
        """GitHub-flavoured Markdown."""
        lines = ["| " + " | ".join(self.header) + " |", "|" + "---|" * len(self.header)]
        lines += ["| " + " | ".join(row) + " |" for row in self.rows]
        return "\n".join(lines) + "\n"

    def write(self, stem: Path) -> None:
        """``stem.md`` and ``stem.csv``, each atomically."""
        atomic_write_text(stem.with_suffix(".md"), self.markdown())
        atomic_write_text(stem.with_suffix(".csv"), csv_text([self.header, *self.rows]))


def _paper_cells(values: tuple[float, ...] | None) -> str:
    return " / ".join(f"{p:.2f}" for p in values) if values else "–"


def table1(series: dict[str, Series]) -> Table:
    """FF vs CT (and PD): RMS joint error (deg) per joint and average over the fixed runs."""
    rows = []
    for label in ("ff", "ct", "pd"):
        per_seed = series[label].joint.mean(axis=1)  # (S, 3): mean over cycles
        cells = [pm(per_seed[:, j]) for j in range(3)] + [pm(per_seed.mean(axis=1))]
        rows.append([label.upper(), *cells, _paper_cells(paper.TABLE1.get(label))])
    header = ["controller", "joint 1", "joint 2", "joint 3", "avg", "paper (1 / 2 / 3 / avg)"]
    return Table(header, rows)


def table2(series: dict[str, Series]) -> Table:
    """LWPR-FF by initialisation: task-space RMS (mm) in the first and the last cycle."""
    rows = []
    for init in ("rbd", "gravity", "mb"):
        s = series[f"lwpr-{init}"]
        for when, c in (("first", 0), ("last", -1)):
            task = s.task[:, c, :]
            cells = [pm(task[:, a]) for a in range(3)] + [pm(task.mean(axis=1))]
            name = f"{INIT_NAMES[init]} {'Initial' if when == 'first' else 'Final'}"
            rows.append([name, *cells, _paper_cells(paper.TABLE2[(init, when)])])
    for label in ("ff", "pd"):
        task = series[label].task.mean(axis=1)
        cells = [pm(task[:, a]) for a in range(3)] + [pm(task.mean(axis=1))]
        rows.append([f"{label.upper()} (fixed)", *cells, "–"])
    return Table(["RMS error (mm)", "x", "y", "z", "avg", "paper (x / y / z / avg)"], rows)


def _margin(c: Claim) -> str:
    return f"{c.margin:+.3f}" + ("" if c.unit == "ratio" else f" {c.unit}")


def claims_table(items: list[Claim]) -> Table:
    """Claim / paper / this run / criterion / holds? / margin (positive: holds)."""
    return Table(
        ["claim", "paper", "this run", "criterion", "holds?", "margin"],
        [
            [c.claim, c.paper, c.measured, c.criterion, "yes" if c.holds else "**no**", _margin(c)]
            for c in items
        ],
    )


def _versus(run: float, ref: float) -> str:
    return f"{run:.2f} vs {ref:.2f} ({(run - ref) / ref:+.0%})"


def paper_vs_run(series: dict[str, Series]) -> Table:
    """This run against the paper, seed means: each cell ``run vs paper (relative
    difference)``; Table 1 per joint (deg), Table 2 per axis (mm)."""
    rows = []
    for label in ("ff", "ct"):
        run = series[label].joint.mean(axis=(0, 1))
        run = [*run, run.mean()]
        rows.append(
            [f"Table 1 {label.upper()} (deg)"]
            + [_versus(r, p) for r, p in zip(run, paper.TABLE1[label], strict=True)]
        )
    for init in ("rbd", "gravity", "mb"):
        for when, c in (("first", 0), ("last", -1)):
            run = series[f"lwpr-{init}"].task[:, c, :].mean(axis=0)
            run = [*run, run.mean()]
            name = f"Table 2 {INIT_NAMES[init]} {'Initial' if when == 'first' else 'Final'} (mm)"
            rows.append(
                [name]
                + [_versus(r, p) for r, p in zip(run, paper.TABLE2[(init, when)], strict=True)]
            )
    header = ["this run vs paper", "joint 1 / x", "joint 2 / y", "joint 3 / z", "avg"]
    return Table(header, rows)


def payload_table(series: dict[str, Series], payload_cycle: int, payload_kg: float) -> Table:
    """Average task error (mm) before the payload, in its first cycle, and at the end."""
    k = payload_cycle
    rows = []
    for label, name in (("ff-payload", "FF"), ("lwpr-rbd-payload", "LWPR-FF (RBD)")):
        t = series[label].task_avg
        rows.append([name, pm(t[:, k - 1]), pm(t[:, k]), pm(t[:, -1])])
        last = t.shape[1] - 1
    header = [
        "controller",
        f"cycle {k - 1} (no load)",
        f"cycle {k} (+{payload_kg:g} kg)",
        f"cycle {last}",
    ]
    return Table(header, rows)


def _residual_cost(info: dict[str, Any]) -> str:
    config = info.get("config", {})
    if "steps" in info and "wall_time_s" in info:
        return (
            f"{str(config.get('algo', 'rl')).upper()}, {info['steps']:,} steps, "
            f"{info['wall_time_s'] / 60:.0f} min offline"
        )
    return "offline RL"


def comparison_table(series: dict[str, Series], residual_training: dict[str, Any]) -> Table:
    """Every controller side by side: avg joint (deg) and task (mm) error, and what it cost.

    :param residual_training: by run label, the ``train.json`` of each residual policy run.
    """
    rows = []
    for label, name in (("pd", "PD"), ("ff", "FF"), ("ct", "CT")):
        s = series[label]
        rows.append(
            [name, pm(s.joint_avg.mean(axis=1), 3), pm(s.task_avg.mean(axis=1)), "none (fixed)"]
        )
    for init in INITS:
        s = series[f"lwpr-{init}"]
        cost = f"online, {s.joint.shape[1]} cycles" + (" + motor babbling" if init == "mb" else "")
        name = f"LWPR-FF ({INIT_NAMES[init]})"
        rows.append([f"{name} first cycle", pm(s.joint_avg[:, 0], 3), pm(s.task_avg[:, 0]), "–"])
        rows.append([f"{name} last cycle", pm(s.joint_avg[:, -1], 3), pm(s.task_avg[:, -1]), cost])
    for label, info in residual_training.items():
        if label not in series:
            continue
        s = series[label]
        config = info.get("config", {})
        what = " (reference only)" if config.get("reference_only") else ""
        rows.append(
            [
                f"residual over {str(config.get('base', '?')).upper()}{what}",
                pm(s.joint_avg.mean(axis=1), 3),
                pm(s.task_avg.mean(axis=1)),
                _residual_cost(info),
            ]
        )
    return Table(["controller", "joint RMS avg (deg)", "task RMS avg (mm)", "learning cost"], rows)


def sensing_table(series: dict[str, Series]) -> Table:
    """What the encoders measured (the scores of every other table, as the paper's) beside the
    simulator's truth: avg joint (deg) and task (mm) error over all cycles, per run label."""
    rows = []
    for label, s in series.items():
        rows.append(
            [
                label,
                pm(s.joint.mean(axis=(1, 2)), 3),
                pm(s.joint_link.mean(axis=(1, 2)), 3),
                pm(s.task.mean(axis=(1, 2))),
                pm(s.task_link.mean(axis=(1, 2))),
            ]
        )
    header = ["run", "joint, encoders (deg)", "joint, true link (deg)", "task, encoders (mm)"]
    return Table([*header, "task, true tool (mm)"], rows)


#: Per-cycle CSV columns: encoder-side errors, then the true link-side ones, then RF counts.
PER_CYCLE_HEADER = [
    "label",
    "seed_index",
    "cycle",
    *(f"{side}{name}" for side in ("", "link_") for name in (
        "joint1_deg", "joint2_deg", "joint3_deg", "joint_avg_deg",
        "x_mm", "y_mm", "z_mm", "task_avg_mm",
    )),
    "rfs_1",
    "rfs_2",
    "rfs_3",
]  # fmt: skip


def per_cycle_rows(series: dict[str, Series]) -> list[list[Any]]:
    """Long-format rows (header first): label, seed index, cycle, joint and task errors from the
    encoders, the same of the true link state, RF counts."""
    rows: list[list[Any]] = [PER_CYCLE_HEADER]
    for label, s in series.items():
        for i in range(s.joint.shape[0]):
            for c in range(s.joint.shape[1]):
                rfs = [""] * 3 if s.num_rfs is None else [int(v) for v in s.num_rfs[i, c]]
                errors = []
                for joint, task in ((s.joint, s.task), (s.joint_link, s.task_link)):
                    errors += [*np.round(joint[i, c], 5), round(joint[i, c].mean(), 5)]
                    errors += [*np.round(task[i, c], 4), round(task[i, c].mean(), 4)]
                rows.append([label, i, c, *errors, *rfs])
    return rows
