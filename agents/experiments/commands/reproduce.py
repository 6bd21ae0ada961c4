"""Reproduce the paper's Sec. 5.3 experiments (Tables 1-2, Figs. 1-3) on the simulated arm.

    crs-gym reproduce --quick          # about two minutes of runs: 1 seed, 10 cycles
    crs-gym reproduce                  # the full run: 3 seeds, 50 cycles
    crs-gym reproduce --resume         # reuse the runs an interrupted one saved
    crs-gym reproduce --plant ideal    # on another plant (a preset or a plant .json)

``--plant`` (``paper``, the default, ``literature``, ``ideal`` or a plant ``.json``) is every
run's plant. PD, FF, CT and LWPR-FF get the gains chosen with that plant (the ``gains`` entry
of its preset or file) unless ``--kp``/``--kd`` say otherwise; ``--default-gains`` (or a plant
without a ``gains`` entry) keeps the controllers' defaults, which are the ``paper`` preset's.

Writes tables (``.md``, ``.csv``), figures (``.png``), every run's record (``runs/``), the
babbling data (``babbling/``), ``summary.md``, ``provenance.json`` and a claim-by-claim check
that is also printed. The full run writes to ``results/``, ``--quick`` to ``results/quick/``
unless ``--out`` says otherwise.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents.experiments.commands._common import (
    add_backend_arguments,
    add_size_arguments,
    chosen_size,
    make_parser,
    run_command,
)
from agents.files import check_output_path

#: The quick mode: one seed, 10 learning cycles, 10,000 babbling points.
QUICK = {"cycles": 10, "fixed_cycles": 2, "seeds": 1, "babble_points": 10_000}
FULL = {"cycles": 50, "fixed_cycles": 5, "seeds": 3, "babble_points": 50_000}


def build_parser() -> argparse.ArgumentParser:
    """The command's arguments."""
    p = make_parser("reproduce", __doc__)
    add_size_arguments(p, QUICK, FULL)
    p.add_argument("--fixed-cycles", type=int, help="cycles of each fixed-controller run (full: 5)")
    p.add_argument("--payload-kg", type=float, default=1.0, help="robustness payload (kg)")
    p.add_argument("--Tc", type=float, default=8.0, help="figure-8 period (s)")
    p.add_argument("--plant", default="paper", help="paper (default), literature, ideal or a .json")
    p.add_argument("--kp", type=float, help="PD/FF/CT/LWPR-FF position gain (V/rad)")
    p.add_argument("--kd", type=float, help="PD/FF/CT/LWPR-FF velocity gain (V s/rad)")
    keep = "keep the controllers' default gains even if the plant names its own"
    p.add_argument("--default-gains", action="store_true", help=keep)
    p.add_argument(
        "--no-learners",
        action="store_true",
        help="skip the section beyond the paper: I-SSGPR-FF twins of the LWPR-FF runs",
    )
    add_backend_arguments(p)
    p.add_argument("--out", type=Path, help="output folder (default results/ or results/quick/)")
    p.add_argument(
        "--resume",
        action="store_true",
        help="reuse the runs saved in OUT whose whole description matches; rerun the others",
    )
    return p


def _gains(args: argparse.Namespace) -> dict[str, Any] | None:
    """``--kp``/``--kd`` when given (both), else the gains chosen with the plant."""
    from agents.experiments.paper.runs import plant_gains

    if (args.kp is None) != (args.kd is None):
        raise ValueError("give both --kp and --kd, or neither")
    if args.kp is not None:
        return {"kp": args.kp, "kd": args.kd}
    return None if args.default_gains else plant_gains(args.plant)


def _handle(args: argparse.Namespace, argv: Sequence[str]) -> int:
    from agents.experiments.paper import Settings
    from agents.experiments.paper.reproduce import reproduce
    from agents.experiments.paper.tables import claims_table

    size = chosen_size(args, QUICK, FULL)
    out = check_output_path(
        args.out or Path("results/quick" if args.quick else "results"), directory=True
    )
    settings = Settings(
        **size,
        payload_kg=args.payload_kg,
        env_kwargs={"Tc": args.Tc, "sensor_noise": 1.0},
        plant=args.plant,
        gains=_gains(args),
        learners=not args.no_learners,
    )
    command = ("crs-gym reproduce " + shlex.join(argv)).strip()
    try:
        checked = reproduce(
            settings,
            out,
            args.workers,
            command,
            args.resume,
            args.backend,
            args.address,
        )
    except RuntimeError as err:
        print(
            f"crs-gym reproduce: {err}\nthe finished runs are in {out / 'runs'}/", file=sys.stderr
        )
        return 1
    print(claims_table(checked).markdown())
    print(f"results in {out}/ (summary: {out / 'summary.md'})")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Parse arguments, run, print the claims; returns the exit code."""
    args = list(sys.argv[1:] if argv is None else argv)
    return run_command(build_parser(), lambda ns: _handle(ns, args), args)
