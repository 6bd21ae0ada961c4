"""Cross benchmarks of the LWPR library (2-D, 20-D, 25-D) against the reference C library.

Trains on every seed of the reference data sets (their settings and presentation order) and
writes a Markdown table (mean ± standard deviation over seeds) and the raw numbers as JSON
beside it; configurations and reference numbers in :mod:`agents.lwpr.bench.cross`.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

from agents.experiments.commands._common import make_parser, run_command
from agents.files import atomic_write_text, check_output_path
from agents.lwpr.bench.cross import CONFIGS, REFERENCE, cross_table, run_cross
from agents.lwpr.bench.data import check_data_dir, default_data_dir


def _handler(args: argparse.Namespace) -> int:
    data_dir = check_data_dir(args.data)
    out = check_output_path(args.out)
    check_output_path(out.with_suffix(".json"))
    labels = [list(CONFIGS)[i] for i in args.configs]
    rows = run_cross(args.sets, labels, data_dir, log=lambda line: print(line, flush=True))
    text = cross_table(rows)
    print(text)
    atomic_write_text(out, text)
    atomic_write_text(out.with_suffix(".json"), json.dumps(rows, indent=1) + "\n")
    print(f"wrote {out} and {out.with_suffix('.json')}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``crs-gym lwpr-cross``: run the cross benchmarks and write their table."""
    parser = make_parser("lwpr-cross", __doc__)
    parser.add_argument("--sets", nargs="+", default=list(REFERENCE), choices=list(REFERENCE))
    parser.add_argument(
        "--configs",
        nargs="+",
        type=int,
        default=list(range(len(CONFIGS))),
        choices=range(len(CONFIGS)),
        help=f"which configurations to run (indices into {list(CONFIGS)})",
    )
    parser.add_argument(
        "--data", type=Path, default=default_data_dir(), help="folder of the reference data"
    )
    parser.add_argument("--out", type=Path, default=Path("results/lwpr_cross.md"))
    return run_command(parser, _handler, argv)
