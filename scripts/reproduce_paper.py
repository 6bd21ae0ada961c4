"""Reproduce the paper's Sec. 5.3 experiments (Tables 1-2, Figs. 1-3) on the simulated arm.

    python scripts/reproduce_paper.py --quick            # a few minutes: 1 seed, 10 cycles
    python scripts/reproduce_paper.py                    # the full run: 3 seeds, 50 cycles

Writes tables (``.md``, ``.csv``), figures (``.png``), every run's per-cycle metrics
(``runs/``), ``summary.md`` and a claim-by-claim check that is also printed. The full run
writes to ``results/``; ``--quick`` to ``results/quick/`` unless ``--out`` says otherwise.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
from pathlib import Path

from agents.experiments.paper import Settings, reproduce
from agents.experiments.paper.report import claims_table

#: The quick mode: one seed, 10 learning cycles, 10,000 babbling points.
QUICK = {"cycles": 10, "fixed_cycles": 2, "seeds": 1, "babble_points": 10_000}
FULL = {"cycles": 50, "fixed_cycles": 5, "seeds": 3, "babble_points": 50_000}


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, run, print the claims; returns the exit code."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help=f"small run: {QUICK}")
    p.add_argument("--cycles", type=int, help="learning cycles per run (full: 50)")
    p.add_argument("--fixed-cycles", type=int, help="cycles of each fixed-controller run (full: 5)")
    p.add_argument("--seeds", type=int, help="number of seeds 0..N-1 (full: 3)")
    p.add_argument("--babble-points", type=int, help="motor-babbling points (full: 50,000)")
    p.add_argument("--payload-kg", type=float, default=1.0, help="robustness payload (default 1)")
    p.add_argument("--Tc", type=float, default=8.0, help="figure-8 period (s, default 8)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="parallel processes")
    p.add_argument("--out", type=Path, help="output folder (results/ or results/quick/)")
    p.add_argument("--readme", type=Path, help="also write the summary into this README")
    p.add_argument(
        "--resume",
        action="store_true",
        help="reuse the runs already saved in OUT/runs for the same jobs (an interrupted run)",
    )
    args = p.parse_args(argv)
    size = dict(QUICK if args.quick else FULL)
    for key in size:
        value = getattr(args, key)
        if value is not None:
            size[key] = value
    out = args.out or Path("results/quick" if args.quick else "results")
    try:
        settings = Settings(
            cycles=size["cycles"],
            fixed_cycles=size["fixed_cycles"],
            seeds=tuple(range(size["seeds"])),
            babble_points=size["babble_points"],
            payload_kg=args.payload_kg,
            env_kwargs={"Tc": args.Tc, "sensor_noise": 1.0},
        )
        command = "python scripts/reproduce_paper.py " + shlex.join(
            argv if argv is not None else sys.argv[1:]
        )
        checked = reproduce(settings, out, args.workers, command.strip(), args.readme, args.resume)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except RuntimeError as err:
        print(f"error: {err}\nthe finished runs are in {out / 'runs'}/", file=sys.stderr)
        return 1
    print(claims_table(checked).markdown())
    print(f"results in {out}/ (summary: {out / 'summary.md'})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
