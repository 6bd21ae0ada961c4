"""Cross benchmarks of the LWPR library against the reference C library's results.

Trains on every seed of the reference data sets (their settings and presentation order) and
writes a Markdown table (default ``results/lwpr_cross.md``; mean ± standard deviation over
seeds, ddof 1) and the raw numbers as JSON. Three configurations run: the reference settings
with the paper's pruning rule (prune the smaller receptive field, the library default), the
same with the reference C code's rule (prune the larger), and the paper's rule with
``w_prune`` = 0.9, the default of the authors' Matlab implementation of that rule (the reference
settings of the 20-D and 25-D sets use 0.7; the 2-D set never prunes). The reference results are
over 10 seeds; the 20-D and 25-D sets ship 3 seeds.

For every pruning the table also counts how often the RF removed had seen more data (the
forgotten ``n_data`` of its first projection) than the one kept: a rule that keeps removing the
older field replaces trained models by young ones.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from agents.lwpr.benchmark import REFERENCE_DIR, load_reference, nmse, reference_settings
from agents.lwpr.model import LWPR

# Reference results (README of the reference data): nMSE mean, std, #RFs.
REFERENCE = {
    "cross2d": (0.0353, 0.0064, 40.3),
    "cross20d": (0.0115, 0.0035, 91.7),
    "cross25d": (0.0506, 0.016, 38.9),
}
#: label -> keyword overrides of the reference settings
CONFIGS = {
    "paper rule (default)": {"prune": "smaller"},
    "C code rule": {"prune": "larger"},
    "paper rule, w_prune 0.9": {"prune": "smaller", "w_prune": 0.9},
}


def train_counting_prunings(name: str, seed: int, **overrides: Any) -> tuple[LWPR, float, int]:
    """:func:`run_reference`, also counting the prunings that removed the RF that had seen more
    data of the two (identified by its centre; the survivor is the most activated RF after)."""
    data, info = load_reference(name, seed)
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


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sets", nargs="+", default=list(REFERENCE), choices=list(REFERENCE))
    ap.add_argument(
        "--configs",
        nargs="+",
        type=int,
        default=list(range(len(CONFIGS))),
        help=f"which configurations to run (indices into {list(CONFIGS)})",
    )
    ap.add_argument("--out", type=Path, default=Path("results/lwpr_cross.md"))
    args = ap.parse_args(argv)
    rows = []
    for name in args.sets:
        seeds = sorted(int(p.stem.rsplit("_s", 1)[1]) for p in REFERENCE_DIR.glob(f"{name}_s*.npz"))
        for label in [list(CONFIGS)[i] for i in args.configs]:
            errs, rfs, pruned, older = [], [], [], []
            for s in seeds:
                model, err, older_removed = train_counting_prunings(name, s, **CONFIGS[label])
                errs.append(err)
                rfs.append(model.num_rfs[0])
                pruned.append(model.n_pruned[0])
                older.append(older_removed)
                print(
                    f"{name} s{s} {label}: nMSE {err:.4f}, {rfs[-1]} RFs, {pruned[-1]} pruned "
                    f"({older_removed} of them the older RF)",
                    flush=True,
                )
            rows.append(
                {
                    "set": name,
                    "config": label,
                    "overrides": CONFIGS[label],
                    "seeds": seeds,
                    "nmse": errs,
                    "num_rfs": rfs,
                    "n_pruned": pruned,
                    "older_pruned": older,
                }
            )
    lines = [
        "| data set | configuration | seeds | nMSE per seed | mean nMSE | #RFs | pruned "
        "(older RF) | reference nMSE | reference #RFs |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        m, sd, nr = REFERENCE[r["set"]]
        per_seed = " / ".join(f"{e:.4f}" for e in r["nmse"])
        lines.append(
            f"| {r['set']} | {r['config']} | {len(r['seeds'])} | {per_seed} | "
            f"{np.mean(r['nmse']):.4f} ± {np.std(r['nmse'], ddof=1):.4f} | "
            f"{np.mean(r['num_rfs']):.1f} | {np.mean(r['n_pruned']):.1f} "
            f"({np.mean(r['older_pruned']):.1f}) | {m:.4f} ± {sd:.4f} | {nr} |"
        )
    text = "\n".join(lines) + "\n"
    print(text)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    args.out.with_suffix(".json").write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
