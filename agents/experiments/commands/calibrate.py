"""Fit the paper plant's friction, dead zone, transmission loss and PD gains to Table 1.

``crs-gym calibrate [--identification NAME] [--generations G] [--popsize P] [--workers W]
[--kp-max KP] [--out-plant JSON] [--out-report MD]``: CMA-ES on Table 1's six FF/CT joint
errors only (:mod:`agents.experiments.calibrate`), from the ``literature`` preset, with the
effects of one identification free (default ``friction``, the shipped ``paper`` preset's);
writes the fitted plant as a preset file with the gains chosen with it (load it with
``gym.make(id, plant=PATH)``; the shipped ``paper`` preset, ``crs_gym/data/plants/paper.json``,
is such a file) and a report of each fitted value, its bound, the residual on each target and
Table 1's sensitivity to what was not fitted.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

from tqdm import tqdm

from agents.experiments.commands._common import make_parser, run_command
from agents.files import atomic_write_text, check_output_path
from agents.optional import require


def _handle(args: argparse.Namespace) -> int:
    from agents.experiments import calibrate as cal
    from agents.experiments.identifications import identification

    identification(args.identification)  # an unknown name fails before any work
    plant_path = check_output_path(args.out_plant)
    report_path = check_output_path(args.out_report)
    require("cma", "crs-gym calibrate")  # before the progress bar: no half-started run
    bar = tqdm(total=args.generations, desc="calibrate", unit="generation")

    def progress(generation: int, best: float) -> None:
        bar.update(1)
        bar.set_postfix(best_cost=f"{best:.4f}")

    try:
        result = cal.calibrate(
            args.generations,
            args.popsize,
            args.seed,
            args.workers,
            progress,
            args.kp_max,
            args.identification,
            args.start,
            args.sigma,
        )
    finally:
        bar.close()
    atomic_write_text(plant_path, json.dumps(cal.preset_document(result), indent=2) + "\n")
    atomic_write_text(report_path, cal.report_markdown(result))
    print(f"wrote {plant_path} and {report_path}; cost {result.cost:.4f}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The command's arguments (the defaults of :func:`agents.experiments.calibrate.calibrate`)."""
    parser = make_parser("calibrate", __doc__)
    parser.add_argument("--generations", type=int, default=30, help="CMA-ES iterations")
    parser.add_argument("--popsize", type=int, default=10, help="candidates per generation")
    parser.add_argument("--workers", type=int, default=2, help="parallel evaluation processes")
    parser.add_argument("--seed", type=int, default=0, help="CMA-ES seed")
    parser.add_argument("--kp-max", type=float, default=800.0, help="gains' upper bound (V/rad)")
    parser.add_argument(
        "--identification",
        default="friction",
        help="which effects are free: friction (the paper preset's), link-friction, "
        "presliding, compliance, amplifier or thermal "
        "(agents.experiments.identifications.IDENTIFICATIONS)",
    )
    parser.add_argument(
        "--start",
        help="start at this plant's values (a preset name or a plant file with gains), e.g. "
        "paper; default: the middle of the bounds",
    )
    parser.add_argument(
        "--sigma", type=float, default=0.25, help="CMA-ES's initial step (fraction of a bound)"
    )
    parser.add_argument("--out-plant", type=Path, default=Path("results/calibration/plant.json"))
    parser.add_argument("--out-report", type=Path, default=Path("results/calibration/report.md"))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``crs-gym calibrate``."""
    return run_command(build_parser(), _handle, argv)
