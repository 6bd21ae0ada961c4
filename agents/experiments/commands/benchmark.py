"""Speed benchmarks: ``crs-gym benchmark {env,lwpr,agents,learners,all} [options]``.

``env`` times ``gym.make(...).step`` on both presets against raw PyBullet loops on the same
arm in the same process (:mod:`crs_gym.benchmark`); ``lwpr`` the LWPR library
(:mod:`agents.experiments.commands.bench_lwpr`, against the reference C library with
``--reference DIR``); ``agents`` each controller's time per 1 ms step beside the env's
(:mod:`agents.experiments.benchmark`); ``all --out DIR`` the three with their defaults, writing
``DIR/bench_{env,lwpr,agents}.json``. Every benchmark reads CPU time in chunks run in turn (on a
shared machine only such ratios mean anything), prints a table and writes JSON to the path its
``--out`` names (required; options after the name go to that benchmark). ``learners``
(:mod:`agents.experiments.commands.bench_learners`), the streaming regression benchmark of LWPR
and I-SSGPR, is not in ``all``.
"""

from __future__ import annotations

import argparse
import importlib
import os
import platform
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from agents.experiments.commands._common import make_parser, run_command
from agents.files import atomic_write_json, check_output_path

#: The real-time budget of one 1 ms control step (us).
BUDGET_US = 1000.0


def _env(argv: Sequence[str]) -> int:
    import crs_gym
    from crs_gym.benchmark import PLANTS, benchmark_env

    p = make_parser("benchmark env", "the env's step rate against raw PyBullet loops, by CPU time")
    p.add_argument("--env", default=crs_gym.ENV_IDS[0], choices=crs_gym.ENV_IDS)
    p.add_argument("--plants", nargs="+", default=list(PLANTS), help="plant presets")
    p.add_argument("--chunk", type=int, default=500, help="steps per timed chunk")
    p.add_argument("--rounds", type=int, default=60, help="chunks per loop, the loops in turn")
    p.add_argument("--out", type=Path, required=True, help="the JSON report to write")

    def run(args: argparse.Namespace) -> int:
        if args.chunk < 1 or args.rounds < 1:
            raise ValueError(f"--chunk {args.chunk} and --rounds {args.rounds} must be >= 1")
        check_output_path(args.out)
        r = benchmark_env(args.env, plants=args.plants, chunk=args.chunk, rounds=args.rounds)
        print(f"{args.chunk} steps a chunk, {args.rounds} rounds; rates by process CPU time")
        print(f"raw loop (states -> numpy, PD torque, set, step): "
              f"{r['raw_steps_per_cpu_s']:,.0f} steps/s; lean loop (get, set constant, step): "
              f"{r['lean_steps_per_cpu_s']:,.0f} steps/s")  # fmt: skip
        head = ("plant", "steps/s", "env/raw", "quartiles", "wall", "env/lean", "quartiles")
        print(f"{head[0]:<10}{head[1]:>10}{head[2]:>9}{head[3]:>13}{head[4]:>7}"
              f"{head[5]:>10}{head[6]:>13}")  # fmt: skip
        for plant, row in r["plants"].items():
            raw, lean = row["vs_raw"], row["vs_lean"]
            print(
                f"{plant:<10}{row['steps_per_cpu_s']:>10,.0f}{raw['cpu_ratio_median']:>9.3f}"
                f"{_quartiles(raw):>13}{raw['wall_ratio_median']:>7.2f}"
                f"{lean['cpu_ratio_median']:>10.3f}{_quartiles(lean):>13}"
            )
        print("(env/raw: median over the rounds of the per-round CPU-time rate ratio; wall: the "
              "same by the wall clock)")  # fmt: skip
        atomic_write_json(args.out, {**r, "machine": _machine()})
        print(f"wrote {args.out}")
        return 0

    return run_command(p, run, argv)


def _quartiles(summary: dict[str, float]) -> str:
    return f"{summary['cpu_ratio_q1']:.3f}-{summary['cpu_ratio_q3']:.3f}"


def _machine() -> dict[str, object]:
    return {
        "python": platform.python_version(),
        "processor": platform.processor(),
        "load_average": list(os.getloadavg()),
    }


def _agents(argv: Sequence[str]) -> int:
    from agents.experiments.benchmark import CHUNK, benchmark_agents
    from agents.experiments.env_ids import DEFAULT_ENV_ID, check_env_id

    p = make_parser("benchmark agents", "CPU time per step of each agent beside the env")
    p.add_argument("--env", default=DEFAULT_ENV_ID)
    p.add_argument("--cycles", type=int, default=1, help="cycles per agent")
    p.add_argument("--chunk", type=int, default=CHUNK, help="steps per timed chunk")
    p.add_argument("--out", type=Path, required=True, help="the JSON report to write")

    def run(args: argparse.Namespace) -> int:
        check_env_id(args.env, "--env")
        if args.cycles < 1 or args.chunk < 1:
            raise ValueError(f"--cycles {args.cycles} and --chunk {args.chunk} must be >= 1")
        check_output_path(args.out)
        rows = benchmark_agents(env_id=args.env, n_cycles=args.cycles, chunk=args.chunk)
        head = ("agent", "act+obs", "p99", "env", "total", "quartiles", "max chunk", "RFs")
        print(f"{head[0]:<20}{head[1]:>9}{head[2]:>8}{head[3]:>8}{head[4]:>8}{head[5]:>15}"
              f"{head[6]:>11}  {head[7]}")  # fmt: skip
        for r in rows:
            quartiles = f"{r.total_q1_us:.1f}-{r.total_q3_us:.1f}"
            print(
                f"{r.label:<20}{r.agent_median_us:>9.1f}{r.agent_p99_us:>8.1f}"
                f"{r.env_median_us:>8.1f}{r.total_median_us:>8.1f}{quartiles:>15}"
                f"{r.total_max_chunk_us:>11.1f}  {r.num_rfs or '-'}"
            )
        print(
            f"(CPU us per 1 ms step, medians over chunks of {args.chunk} steps run in turn; "
            f"p99: of act+obs over single steps; real-time budget {BUDGET_US:.0f} us)"
        )
        report = {
            "env_id": args.env,
            "n_cycles": args.cycles,
            "chunk": args.chunk,
            "budget_us": BUDGET_US,
            "machine": _machine(),
            "agents": [r.to_dict() for r in rows],
        }
        atomic_write_json(args.out, report)
        print(f"wrote {args.out}")
        return 0

    return run_command(p, run, argv)


def _main_of(module: str) -> Callable[[Sequence[str]], int]:
    """The ``main`` of the command module ``module`` (imported when called)."""
    main: Callable[[Sequence[str]], int] = importlib.import_module(module).main
    return main


def _lwpr(argv: Sequence[str]) -> int:
    return _main_of("agents.experiments.commands.bench_lwpr")(argv)


def _learners(argv: Sequence[str]) -> int:
    return _main_of("agents.experiments.commands.bench_learners")(argv)


BENCHMARKS = {"env": _env, "lwpr": _lwpr, "agents": _agents}
#: Benchmarks that ``all`` leaves out: they need an explicit ``--out``.
ON_REQUEST = {"learners": _learners}


#: The JSON file each benchmark of ``all`` writes in the folder of ``all --out``.
ALL_FILES = {"env": "bench_env.json", "lwpr": "bench_lwpr.json", "agents": "bench_agents.json"}


def main(argv: Sequence[str] | None = None) -> int:
    """Dispatch to the benchmark named first (``env`` when none is named)."""
    args = list(sys.argv[1:] if argv is None else argv)
    if args and args[0] in ("-h", "--help"):
        print(__doc__)
        return 0
    what = args.pop(0) if args and not args[0].startswith("-") else "env"
    if what == "all":
        return _all(args)
    known = BENCHMARKS | ON_REQUEST
    if what not in known:
        print(
            f"crs-gym benchmark: error: unknown benchmark {what!r}; valid: "
            f"{', '.join([*known, 'all'])}",
            file=sys.stderr,
        )
        return 2
    return known[what](args)


def _all(argv: Sequence[str]) -> int:
    p = make_parser("benchmark all", "env, lwpr and agents with their defaults")
    p.add_argument("--out", type=Path, required=True, help="folder of the three JSON reports")

    def run(args: argparse.Namespace) -> int:
        folder = check_output_path(args.out, directory=True)
        folder.mkdir(parents=True, exist_ok=True)
        codes = []
        for name, bench in BENCHMARKS.items():
            print(f"== {name}", flush=True)
            codes.append(bench(["--out", str(folder / ALL_FILES[name])]))
        return max(codes)

    return run_command(p, run, argv)
