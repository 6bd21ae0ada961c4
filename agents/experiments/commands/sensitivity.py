"""Which claims depend on an unstated choice: the claims re-checked with one change at a time.

    crs-gym sensitivity --quick        # 10 learning cycles, 10,000 babbling points
    crs-gym sensitivity                # 50 cycles, 50,000 babbling points, 1 seed
    crs-gym sensitivity --only default tc-6 rigid --resume

Runs PD, FF, CT and LWPR-FF (RBD, gravity, MB) for every variant of
:data:`agents.experiments.paper.sensitivity.VARIANTS` (the defaults, the learner's unstated
choices, the task's sizes, each plant effect switched off) in one sweep, and writes
``sensitivity.md/.csv`` (claim x variant: holds or not, with the margin), ``table1.md/.csv``
(each variant's own Table 1: a plant variant is not re-fitted, so this says whether it still
fits), ``variants.md/.csv`` and ``sensitivity.png`` to ``--out`` (default ``results/sensitivity`` or
``results/quick/sensitivity``).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from agents.experiments.commands._common import (
    add_backend_arguments,
    add_size_arguments,
    chosen_size,
    make_parser,
    run_command,
)
from agents.experiments.commands.reproduce import QUICK
from agents.files import check_output_path

#: Sizes, both one seed: the reproduction's quick mode, and its full length.
FULL = {**QUICK, "cycles": 50, "babble_points": 50_000}


def build_parser() -> argparse.ArgumentParser:
    """The command's arguments."""
    p = make_parser("sensitivity", __doc__)
    add_size_arguments(p, QUICK, FULL)
    p.add_argument("--plant", default="paper", help="the preset the variants change")
    p.add_argument("--only", nargs="+", metavar="VARIANT", help="run only these variants")
    add_backend_arguments(p)
    p.add_argument("--out", type=Path, help="output folder")
    p.add_argument("--resume", action="store_true", help="reuse the runs saved in OUT")
    return p


def _handle(args: argparse.Namespace) -> int:
    from agents.experiments.paper import Settings
    from agents.experiments.paper.runs import plant_gains
    from agents.experiments.paper.sensitivity import VARIANTS, flips, run_sensitivity

    size = chosen_size(args, QUICK, FULL)
    variants = list(VARIANTS)
    if args.only:
        known = {v.name for v in VARIANTS}
        unknown = sorted(set(args.only) - known)
        if unknown:
            raise ValueError(f"unknown variant(s) {unknown}; valid: {sorted(known)}")
        variants = [v for v in VARIANTS if v.name in args.only]
    default = Path("results/quick/sensitivity" if args.quick else "results/sensitivity")
    out = check_output_path(args.out or default, directory=True)
    base = Settings(**size, plant=args.plant, gains=plant_gains(args.plant))
    try:
        checked = run_sensitivity(
            base, out, variants, args.workers, args.backend, args.address, args.resume
        )
    except RuntimeError as err:
        print(f"crs-gym sensitivity: {err}", file=sys.stderr)
        return 1
    if "default" in checked:
        for claim, names in flips(checked).items():
            print(f"{claim}: outcome changes under {', '.join(names)}")
    print(f"results in {out}/ (sensitivity.md, table1.md, sensitivity.png)")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``crs-gym sensitivity``."""
    return run_command(build_parser(), _handle, argv)
