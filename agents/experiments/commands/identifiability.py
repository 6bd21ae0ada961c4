"""What Table 1 determines: the held-out runs and claims on plants that each fit Table 1.

    crs-gym identifiability                    # paper + results/identifiability/plants/*.json
    crs-gym identifiability paper fits/presliding.json --quick --out /tmp/ident

Each PLANT is a preset name or a plant file written by ``crs-gym calibrate --identification
NAME`` (:mod:`agents.experiments.calibrate`). For each, the held-out runs (PD, FF, CT and
LWPR-FF with the three initialisations, its own gains) run in one sweep, every claim is
checked, and ``--out`` (default ``results/identifiability`` or
``results/quick/identifiability``) gets ``identifications.csv`` (free parameters, cost, fitted
values, Table 1 errors), ``claims.csv`` (claim x identification -> holds, margin),
``claims_grid.md``, ``table2.md``, ``claims.png``, ``curves.png`` and ``identifiability.md``
(:mod:`agents.experiments.paper.identifiability`).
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
from agents.experiments.commands.sensitivity import FULL
from agents.files import check_output_path

#: Where ``crs-gym calibrate --identification`` fits are kept by default.
PLANTS_DIR = Path("results/identifiability/plants")


def default_plants() -> list[str]:
    """``paper`` (the ``presliding`` identification, the default the criterion chose) and every
    plant file in :data:`PLANTS_DIR`."""
    return ["paper", *sorted(str(p) for p in PLANTS_DIR.glob("*.json"))]


def build_parser() -> argparse.ArgumentParser:
    """The command's arguments."""
    p = make_parser("identifiability", __doc__)
    p.add_argument(
        "plants",
        nargs="*",
        metavar="PLANT",
        help=f"fitted plants: preset names or plant files (default: paper and {PLANTS_DIR}/*.json)",
    )
    add_size_arguments(p, QUICK, FULL)
    add_backend_arguments(p)
    p.add_argument("--out", type=Path, help="output folder")
    p.add_argument("--resume", action="store_true", help="reuse the runs saved in OUT")
    return p


def _handle(args: argparse.Namespace) -> int:
    from agents.experiments.paper import Settings
    from agents.experiments.paper.identifiability import (
        choose_default,
        read_identified,
        run_identifiability,
    )

    size = chosen_size(args, QUICK, FULL)
    items = [read_identified(p) for p in (args.plants or default_plants())]
    default = Path("results/quick/identifiability" if args.quick else "results/identifiability")
    out = check_output_path(args.out or default, directory=True)
    try:
        run_identifiability(
            items, Settings(**size), out, args.workers, args.backend, args.address, args.resume
        )
    except RuntimeError as err:
        print(f"crs-gym identifiability: {err}", file=sys.stderr)
        return 1
    print(f"default preset by the criterion: {choose_default(items).name}")
    print(f"results in {out}/ (identifiability.md, claims.png, curves.png)")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``crs-gym identifiability``."""
    return run_command(build_parser(), _handle, argv)
