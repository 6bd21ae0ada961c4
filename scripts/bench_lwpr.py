"""Speed benchmark of the LWPR library: updates/s and predictions/s of single-sample calls.

Cases: a 9-input, 3-output smooth inverse-dynamics-like map (``smooth_map_9_3`` of
``agents.lwpr.benchmark``) trained online on ``--n-train`` samples at two model sizes, and the
2-D cross benchmark (reference settings, 20 epochs of 500 points). Prints a table with the
reference C library's rates on this machine kind and writes JSON (``results/bench_lwpr.json``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from agents.lwpr import LWPR
from agents.lwpr.benchmark import (
    SpeedResult,
    load_reference,
    reference_settings,
    time_online,
    trajectory_9,
)

# Reference C library (single thread, this machine kind): (updates/s, predictions/s, RFs/output).
REFERENCE = {
    "9-3 small": (37_000, 57_000, 80),
    "9-3 large": (5_700, 5_700, 580),
    "cross2d": (390_000, 1_000_000, 41),
}
# Model sizes of the 9->3 cases, chosen by init_D (other parameters at their defaults).
SIZES = {"9-3 small": dict(init_D=5.0, w_gen=0.05), "9-3 large": dict(init_D=7.0, w_gen=0.1)}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n-train", type=int, default=50_000)
    ap.add_argument("--n-query", type=int, default=5_000)
    ap.add_argument("--cases", nargs="+", default=list(REFERENCE), choices=list(REFERENCE))
    ap.add_argument("--out", type=Path, default=Path("results/bench_lwpr.json"))
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    LWPR(2, 1).update(np.zeros(2), np.zeros(1))  # loads (or compiles) the numba kernels
    warmup = time.perf_counter() - t0
    results: list[SpeedResult] = []
    for case in args.cases:
        if case == "cross2d":
            data, info = load_reference("cross2d", 0)
            idx = data["order"].ravel()
            model = LWPR(2, 1, **reference_settings(info["settings"]))
            results.append(time_online(case, model, data["X"][idx], data["Y"][idx], data["Xt"]))
        else:
            X, Y = trajectory_9(args.n_train + args.n_query, seed=0)
            model = LWPR(9, 3, norm_out=np.std(Y, axis=0), **SIZES[case])
            results.append(
                time_online(case, model, X[: args.n_train], Y[: args.n_train], X[args.n_train :])
            )
        r = results[-1]
        print(
            f"{case}: {r.num_rfs} RFs, {r.updates_per_s:,.0f} updates/s, "
            f"{r.predictions_per_s:,.0f} predictions/s",
            flush=True,
        )

    print(f"\nkernel load/compile before the first update: {warmup:.2f} s\n")
    print(
        "rates per second of CPU time, median over chunks of calls (wall-clock rates over "
        "all calls in brackets)"
    )
    print(
        f"{'case':<10} {'RFs/output':>14} {'updates/s':>20} {'predictions/s':>20} "
        f"{'pred+conf/s':>11} {'ref upd/s':>9} {'ref pred/s':>10} {'upd/ref':>7} {'pred/ref':>8}"
    )
    for r in results:
        ru, rp, _ = REFERENCE[r.name]
        rfs = "/".join(str(k) for k in r.num_rfs)
        upd = f"{r.updates_per_s:,.0f} ({r.wall_updates_per_s:,.0f})"
        pred = f"{r.predictions_per_s:,.0f} ({r.wall_predictions_per_s:,.0f})"
        print(
            f"{r.name:<10} {rfs:>14} {upd:>20} {pred:>20} {r.predictions_conf_per_s:>11,.0f}"
            f" {ru:>9,} {rp:>10,} {r.updates_per_s / ru:>7.2f}"
            f" {r.predictions_per_s / rp:>8.2f}"
        )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(
        json.dumps(
            {
                "warmup_s": warmup,
                "n_train": args.n_train,
                "results": [dataclasses.asdict(r) for r in results],
                "reference": REFERENCE,
            },
            indent=1,
        )
    )


if __name__ == "__main__":
    main()
