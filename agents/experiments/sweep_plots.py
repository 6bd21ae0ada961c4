"""The common views of a sweep's results store: error per cycle by group, and a heatmap of the
final error over two grid axes (means over seeds). Input: :func:`~agents.experiments.store.
load_results`; output: PNG files written atomically."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from agents.experiments.plotting import save_figure

if TYPE_CHECKING:
    import pandas as pd


def _check_columns(frame: pd.DataFrame, columns: Sequence[str]) -> None:
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        valid = sorted(frame.columns)
        raise ValueError(f"column(s) {missing} are not in the results; columns: {valid}")


def final_errors(frame: pd.DataFrame, metric: str) -> pd.DataFrame:
    """Each run's last scored cycle (one row per run)."""
    _check_columns(frame, ["name", "cycle", metric])
    last = frame.groupby("name")["cycle"].transform("max")
    return frame[frame["cycle"] == last]


def plot_cycles(
    frame: pd.DataFrame,
    path: str | Path,
    metric: str = "rms_task_mm_avg",
    group: Sequence[str] = ("label",),
) -> Path:
    """``metric`` per cycle, one line per group (mean over the group's runs, band: min-max).

    :param frame: the results store.
    :param path: the PNG to write.
    :param metric: a metric column (e.g. ``rms_joint_deg_avg``).
    :param group: the columns whose values make a group.
    """
    _check_columns(frame, [metric, "cycle", *group])
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for key, part in frame.groupby(list(group), sort=True, dropna=False):
        stats = part.groupby("cycle")[metric].agg(["mean", "min", "max"])
        name = ", ".join(str(k) for k in (key if isinstance(key, tuple) else (key,)))
        (line,) = ax.plot(stats.index, stats["mean"], marker=".", label=name)
        ax.fill_between(stats.index, stats["min"], stats["max"], color=line.get_color(), alpha=0.2)
    ax.set_xlabel("cycle")
    ax.set_ylabel(metric)
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7, ncol=2)
    ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    return save_figure(fig, Path(path))


def plot_heatmap(
    frame: pd.DataFrame, path: str | Path, x: str, y: str, metric: str = "rms_task_mm_avg"
) -> Path:
    """The final cycle's ``metric`` (mean over the runs of each cell) over grid axes ``x``, ``y``.

    :param frame: the results store.
    :param path: the PNG to write.
    :param x: column of the horizontal axis (e.g. ``env.Tc``).
    :param y: column of the vertical axis (e.g. ``opt.init``).
    :param metric: a metric column.
    """
    _check_columns(frame, [x, y, metric])
    table = final_errors(frame, metric).pivot_table(index=y, columns=x, values=metric)
    fig, ax = plt.subplots(figsize=(1.6 + 1.2 * table.shape[1], 1.4 + 0.6 * table.shape[0]))
    image = ax.imshow(table.to_numpy(), cmap="viridis", aspect="auto")
    ax.set_xticks(range(table.shape[1]), [str(c) for c in table.columns])
    ax.set_yticks(range(table.shape[0]), [str(i) for i in table.index])
    for (i, j), v in np.ndenumerate(table.to_numpy()):
        ax.text(j, i, f"{v:.3g}", ha="center", va="center", color="w", fontsize=8)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    fig.colorbar(image, ax=ax, label=f"final {metric}")
    return save_figure(fig, Path(path))
