"""Cross benchmarks of the LWPR library against the reference C library's results.

Trains on every seed of the reference data sets (their settings and presentation order) and
writes a Markdown table (default ``results/lwpr_cross.md``; mean ± standard deviation over
seeds, ddof 1) and the raw numbers as JSON. Both pruning rules are run: the paper's (prune the
smaller receptive field, the library default) and the reference C code's (prune the larger).
The reference results are over 10 seeds; the 20-D and 25-D sets ship 3 seeds.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from agents.lwpr.benchmark import REFERENCE_DIR, run_reference

# Reference results (README of the reference data): nMSE mean, std, #RFs.
REFERENCE = {
    "cross2d": (0.0353, 0.0064, 40.3),
    "cross20d": (0.0115, 0.0035, 91.7),
    "cross25d": (0.0506, 0.016, 38.9),
}
RULES = {"smaller": "paper (default)", "larger": "C code"}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sets", nargs="+", default=list(REFERENCE), choices=list(REFERENCE))
    ap.add_argument(
        "--prune",
        nargs="+",
        default=["smaller", "larger"],
        choices=["smaller", "larger"],
        help="pruning rules to run",
    )
    ap.add_argument("--out", type=Path, default=Path("results/lwpr_cross.md"))
    args = ap.parse_args(argv)
    rows = []
    for name in args.sets:
        seeds = sorted(int(p.stem.rsplit("_s", 1)[1]) for p in REFERENCE_DIR.glob(f"{name}_s*.npz"))
        for prune in args.prune:
            errs, rfs, pruned = [], [], []
            for s in seeds:
                model, err, _ = run_reference(name, s, prune=prune)
                errs.append(err)
                rfs.append(model.num_rfs[0])
                pruned.append(model.n_pruned[0])
                print(
                    f"{name} s{s} prune={prune}: nMSE {err:.4f}, {rfs[-1]} RFs, "
                    f"{pruned[-1]} pruned",
                    flush=True,
                )
            rows.append(
                {
                    "set": name,
                    "prune": prune,
                    "seeds": seeds,
                    "nmse": errs,
                    "num_rfs": rfs,
                    "n_pruned": pruned,
                }
            )
    lines = [
        "| data set | prune rule | seeds | our nMSE | our #RFs (pruned) | reference nMSE "
        "| reference #RFs |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        m, sd, nr = REFERENCE[r["set"]]
        lines.append(
            f"| {r['set']} | {RULES[r['prune']]} | {len(r['seeds'])} | "
            f"{np.mean(r['nmse']):.4f} ± {np.std(r['nmse'], ddof=1):.4f} | "
            f"{np.mean(r['num_rfs']):.1f} ({np.mean(r['n_pruned']):.1f}) | "
            f"{m:.4f} ± {sd:.4f} | {nr} |"
        )
    text = "\n".join(lines) + "\n"
    print(text)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    args.out.with_suffix(".json").write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
