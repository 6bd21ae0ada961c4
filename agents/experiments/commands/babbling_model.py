"""Measure what motor babbling leaves in LWPR-FF's model (fields, forgetting, overlap).

``crs-gym babbling-model [--results DIR] [--cycles N] [--workers W] [--out MD]``: each MB run
of a reproduction (``results`` by default) rebuilt from its record: its fields per output after
babbling, their median forgetting factor, the fields active at each figure-8 query, and its
first and last cycle as run and with ``reset_lambda=True``; RBD's fields after one cycle beside
them (:mod:`agents.experiments.paper.babbling_model`). Writes a Markdown report and the same
numbers as JSON next to it.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path

from tqdm import tqdm

from agents.experiments.commands._common import make_parser, run_command
from agents.files import atomic_write_text, check_output_path


def _parser() -> argparse.ArgumentParser:
    p = make_parser("babbling-model", __doc__)
    p.add_argument("--results", type=Path, default=Path("results"),
                   help="a reproduction's output folder (its runs/ and babbling/)")  # fmt: skip
    p.add_argument("--cycles", type=int, default=None,
                   help="cycles of each MB run (default: the recorded runs')")  # fmt: skip
    p.add_argument("--workers", type=int, default=2, help="parallel processes")
    p.add_argument("--out", type=Path, default=Path("results/babbling_model.md"))
    return p


def _handle(args: argparse.Namespace) -> int:
    from agents.experiments.paper import babbling_model as bm

    md = check_output_path(args.out)
    js = check_output_path(md.with_suffix(".json"))
    runs = bm.recorded_runs(args.results)
    n_runs = len(runs) + sum(r.init == "mb" for r in runs)
    with tqdm(total=n_runs, desc="babbling model", unit="run") as bar:
        rows = bm.babbling_model_report(args.results, args.cycles, args.workers, bar.update)
    atomic_write_text(js, json.dumps(rows, indent=1) + "\n")
    atomic_write_text(md, bm.report_markdown(rows))
    print(f"wrote {md} and {js}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``crs-gym babbling-model``."""
    return run_command(_parser(), _handle, argv)
