"""Streaming regression benchmark of LWPR and I-SSGPR: prequential and held-out nMSE, CPU time.

Streams, learners and criteria in :mod:`agents.experiments.learner_bench`. ``--out FILE.md``
names the Markdown table (required: nothing is written where it is not asked for); the raw
numbers go to the same name with ``.json``. Both paths are checked before the run.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from collections.abc import Sequence
from pathlib import Path

from agents.experiments.commands._common import make_parser, run_command
from agents.experiments.learner_bench import DEFAULT, QUICK, markdown, run_benchmark
from agents.files import atomic_write_text, check_output_path
from agents.lwpr.bench.data import check_data_dir, default_data_dir


def _handler(args: argparse.Namespace) -> int:
    out = check_output_path(args.out)
    if out.suffix != ".md":
        raise ValueError(f"--out {str(out)!r} must name a .md file (the JSON goes beside it)")
    check_output_path(out.with_suffix(".json"))
    data_dir = check_data_dir(args.data)
    size = QUICK if args.quick else DEFAULT
    if args.cross_seeds is not None:
        if args.cross_seeds < 1:
            raise ValueError(f"--cross-seeds {args.cross_seeds} must be >= 1")
        size = dataclasses.replace(size, cross_seeds=args.cross_seeds)
    t0 = time.perf_counter()
    report = run_benchmark(size, data_dir, log=lambda line: print(line, flush=True))
    report["wall_s"] = time.perf_counter() - t0
    text = markdown(report)
    print(text)
    atomic_write_text(out.with_suffix(".json"), json.dumps(report, indent=1) + "\n")
    atomic_write_text(out, text)
    print(f"wrote {out} and {out.with_suffix('.json')} ({report['wall_s']:.0f} s)")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """``crs-gym benchmark learners``: run the streaming benchmark and write its table."""
    parser = make_parser("benchmark learners", __doc__)
    parser.add_argument("--out", type=Path, required=True, help="the Markdown table (.md)")
    parser.add_argument("--quick", action="store_true", help="a small run (smoke test)")
    parser.add_argument(
        "--cross-seeds", type=int, help=f"seeds per cross set ({DEFAULT.cross_seeds})"
    )
    parser.add_argument(
        "--data", type=Path, default=default_data_dir(), help="folder of the cross data sets"
    )
    return run_command(parser, _handler, argv)
