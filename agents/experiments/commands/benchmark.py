"""Speed benchmarks: ``crs-gym benchmark {env,lwpr,agents,learners,all} [options]``.

``env`` times ``gym.make(...).step`` against the bare PyBullet loop on the same URDF in the
same process (:mod:`crs_gym.benchmark`; report the ratio, not raw seconds, on a shared
machine); ``lwpr`` the LWPR library (:mod:`agents.experiments.commands.bench_lwpr`, against the
reference C library with ``--reference DIR``); ``agents`` each controller's time per 1 ms step
beside the env's (:mod:`agents.experiments.benchmark`); ``all`` the three with their defaults.
Each prints a table and writes JSON under ``results/``; options after the name go to that
benchmark. ``learners`` (:mod:`agents.experiments.commands.bench_learners`), the streaming
regression benchmark of LWPR and I-SSGPR, writes only where ``--out`` says and is not in
``all``.
"""

from __future__ import annotations

import argparse
import importlib
import platform
import sys
from collections.abc import Sequence
from pathlib import Path

from agents.experiments.commands._common import make_parser, run_command
from agents.files import atomic_write_json, check_output_path

#: The real-time budget of one 1 ms control step (us).
BUDGET_US = 1000.0


def _env(argv: Sequence[str]) -> int:
    import crs_gym
    from crs_gym.benchmark import benchmark_env

    p = make_parser("benchmark env", "the env's step rate against the raw PyBullet loop")
    p.add_argument("--env", default=crs_gym.ENV_IDS[0], choices=crs_gym.ENV_IDS)
    p.add_argument("--chunk", type=int, default=250, help="steps per timed chunk")
    p.add_argument("--chunks", type=int, default=200, help="chunks per loop, alternating")
    p.add_argument("--out", type=Path, default=Path("results/bench_env.json"))

    def run(args: argparse.Namespace) -> int:
        if args.chunk < 1 or args.chunks < 1:
            raise ValueError(f"--chunk {args.chunk} and --chunks {args.chunks} must be >= 1")
        check_output_path(args.out)
        result = benchmark_env(args.env, chunk=args.chunk, chunks=args.chunks)
        print(f"{'loop':<42}{'steps/s':>12}{'us/step':>10}")
        for label, key in (("raw PyBullet (get + set torques + step)", "raw_steps_per_s"),
                           (f"gym.make({args.env!r}).step", "env_steps_per_s")):  # fmt: skip
            print(f"{label:<42}{result[key]:>12,.0f}{1e6 / result[key]:>10.1f}")
        print(
            f"env / raw rate: {result['ratio']:.2f} (fastest tenth of the chunks; "
            f"median of the per-chunk ratios {result['ratio_median_chunk']:.2f})"
        )
        atomic_write_json(args.out, {"env_id": args.env, **result})
        print(f"wrote {args.out}")
        return 0

    return run_command(p, run, argv)


def _agents(argv: Sequence[str]) -> int:
    from agents.experiments.benchmark import benchmark_agents
    from agents.experiments.env_ids import check_env_id
    from agents.experiments.runner import DEFAULT_ENV_ID

    p = make_parser("benchmark agents", "per-step time of each agent beside the env")
    p.add_argument("--env", default=DEFAULT_ENV_ID)
    p.add_argument("--cycles", type=int, default=1, help="cycles per agent")
    p.add_argument("--out", type=Path, default=Path("results/bench_agents.json"))

    def run(args: argparse.Namespace) -> int:
        check_env_id(args.env, "--env")
        if args.cycles < 1:
            raise ValueError(f"--cycles {args.cycles} must be >= 1")
        check_output_path(args.out)
        rows = benchmark_agents(env_id=args.env, n_cycles=args.cycles)
        head = ("agent", "act+obs", "p99", "env", "total", "p99", "max", "RFs")
        print(f"{head[0]:<20}" + "".join(f"{h:>10}" for h in head[1:7]) + f"  {head[7]}")
        for r in rows:
            times = (r.agent_mean_us, r.agent_p99_us, r.env_mean_us, r.total_mean_us,
                     r.total_p99_us, r.total_max_us)  # fmt: skip
            print(
                f"{r.label:<20}" + "".join(f"{t:>10.1f}" for t in times) + f"  {r.num_rfs or '-'}"
            )
        print(f"(us per 1 ms step; real-time budget {BUDGET_US:.0f} us)")
        report = {
            "env_id": args.env,
            "n_cycles": args.cycles,
            "budget_us": BUDGET_US,
            "machine": {"python": platform.python_version(), "processor": platform.processor()},
            "agents": [r.to_dict() for r in rows],
        }
        atomic_write_json(args.out, report)
        print(f"wrote {args.out}")
        return 0

    return run_command(p, run, argv)


def _lwpr(argv: Sequence[str]) -> int:
    return importlib.import_module("agents.experiments.commands.bench_lwpr").main(argv)


def _learners(argv: Sequence[str]) -> int:
    return importlib.import_module("agents.experiments.commands.bench_learners").main(argv)


BENCHMARKS = {"env": _env, "lwpr": _lwpr, "agents": _agents}
#: Benchmarks that ``all`` leaves out: they need an explicit ``--out``.
ON_REQUEST = {"learners": _learners}


def main(argv: Sequence[str] | None = None) -> int:
    """Dispatch to the benchmark named first (``env`` when none is named)."""
    args = list(sys.argv[1:] if argv is None else argv)
    if args and args[0] in ("-h", "--help"):
        print(__doc__)
        return 0
    what = args.pop(0) if args and not args[0].startswith("-") else "env"
    if what == "all":
        codes = []
        for name, bench in BENCHMARKS.items():
            print(f"== {name}")
            codes.append(bench([]))
        return max(codes)
    known = BENCHMARKS | ON_REQUEST
    if what not in known:
        print(
            f"crs-gym benchmark: error: unknown benchmark {what!r}; valid: "
            f"{', '.join([*known, 'all'])}",
            file=sys.stderr,
        )
        return 2
    return known[what](args)
