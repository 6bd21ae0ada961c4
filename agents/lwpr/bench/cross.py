"""Cross benchmarks of the LWPR library against the reference C library's results.

Every seed of the reference data sets (:mod:`.data`) is trained in its presentation order with
its settings, under three configurations: the reference settings with the paper's pruning rule
(prune the smaller receptive field, the library default), the same with the reference C code's
rule (prune the larger), and the paper's rule with ``w_prune`` = 0.9, the default of the
authors' Matlab implementation of that rule (the reference settings of the 20-D and 25-D sets
use 0.7; the 2-D set never prunes). The reference results are over 10 seeds; the 20-D and 25-D
sets ship 3 seeds.

For every pruning the table also counts how often the RF removed had seen more data (the
forgotten ``n_data`` of its first projection) than the one kept: a rule that keeps removing the
older field replaces trained models by young ones.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.lwpr.bench.data import load_reference, nmse, reference_settings, seeds
from agents.lwpr.model import LWPR

#: Reference C library's results over 10 seeds: nMSE mean, its standard deviation, mean #RFs.
REFERENCE: dict[str, tuple[float, float, float]] = {
    "cross2d": (0.0353, 0.0064, 40.3),
    "cross20d": (0.0115, 0.0035, 91.7),
    "cross25d": (0.0506, 0.016, 38.9),
}
#: label -> keyword overrides of the reference settings
CONFIGS: dict[str, dict[str, Any]] = {
    "paper rule (default)": {"prune": "smaller"},
    "C code rule": {"prune": "larger"},
    "paper rule, w_prune 0.9": {"prune": "smaller", "w_prune": 0.9},
}


def nmse_bound(name: str, n_seeds: int) -> float:
    """Largest mean nMSE over ``n_seeds`` seeds consistent with the reference: its mean plus
    two standard errors, ``mean + 2 sd / sqrt(n_seeds)``."""
    mean, sd, _ = REFERENCE[name]
    return mean + 2.0 * sd / math.sqrt(n_seeds)


def train_counting_prunings(
    name: str, seed: int, data_dir: Path, **overrides: Any
) -> tuple[LWPR, float, int]:
    """:func:`agents.lwpr.bench.data.run_reference`, also counting the prunings that removed
    the RF that had seen more data of the two (identified by its centre; the survivor is the
    most activated RF after)."""
    data, info = load_reference(name, seed, data_dir)
    X, Y = data["X"], data["Y"]
    model = LWPR(X.shape[1], Y.shape[1], **(reference_settings(info["settings"]) | overrides))
    older_removed = 0
    for i in data["order"].ravel():
        pruned = model.n_pruned[0]
        centres, n_data = model.rf_field(0, "c"), model.rf_field(0, "n_data")[:, 0]
        model.update(X[i], Y[i])
        if model.n_pruned[0] == pruned:
            continue
        kept = {c.tobytes() for c in model.rf_field(0, "c")}
        gone = [k for k, c in enumerate(centres) if c.tobytes() not in kept]
        survivor = int(np.argmax(model.rf_field(0, "w")))
        if len(gone) == 1 and n_data[gone[0]] > model.rf_field(0, "n_data")[survivor, 0]:
            older_removed += 1
    err = float(nmse(data["Yt"], model.predict_many(data["Xt"]))[0])
    return model, err, older_removed


def run_cross(
    sets: Sequence[str],
    configs: Sequence[str],
    data_dir: Path,
    log: Callable[[str], None] = lambda _: None,
) -> list[dict[str, Any]]:
    """Every seed of every set in ``data_dir`` under every configuration (labels of
    :data:`CONFIGS`); one result row per set and configuration."""
    rows = []
    for name in sets:
        found = seeds(name, data_dir)
        if not found:
            raise FileNotFoundError(f"no {name}_s*.npz in {str(data_dir)!r}")
        for label in configs:
            errs, rfs, pruned, older = [], [], [], []
            for s in found:
                model, err, older_removed = train_counting_prunings(
                    name, s, data_dir, **CONFIGS[label]
                )
                errs.append(err)
                rfs.append(model.num_rfs[0])
                pruned.append(model.n_pruned[0])
                older.append(older_removed)
                log(
                    f"{name} s{s} {label}: nMSE {err:.4f}, {rfs[-1]} RFs, {pruned[-1]} pruned "
                    f"({older_removed} of them the older RF)"
                )
            rows.append(
                {
                    "set": name,
                    "config": label,
                    "overrides": CONFIGS[label],
                    "seeds": found,
                    "nmse": errs,
                    "num_rfs": rfs,
                    "n_pruned": pruned,
                    "older_pruned": older,
                }
            )
    return rows


def cross_table(rows: Sequence[dict[str, Any]]) -> str:
    """Markdown table of :func:`run_cross` rows with the reference results beside them (mean
    ± standard deviation over seeds, ddof 1)."""
    lines = [
        "| data set | configuration | seeds | nMSE per seed | mean nMSE | #RFs | pruned "
        "(older RF) | reference nMSE | reference #RFs |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        m, sd, nr = REFERENCE[r["set"]]
        per_seed = " / ".join(f"{e:.4f}" for e in r["nmse"])
        spread = f"{np.std(r['nmse'], ddof=1):.4f}" if len(r["nmse"]) > 1 else "-"
        lines.append(
            f"| {r['set']} | {r['config']} | {len(r['seeds'])} | {per_seed} | "
            f"{np.mean(r['nmse']):.4f} ± {spread} | "
            f"{np.mean(r['num_rfs']):.1f} | {np.mean(r['n_pruned']):.1f} "
            f"({np.mean(r['older_pruned']):.1f}) | {m:.4f} ± {sd:.4f} | {nr} |"
        )
    return "\n".join(lines) + "\n"
