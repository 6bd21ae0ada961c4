"""Speed benchmarks: ``python scripts/benchmark.py {env,lwpr,agents,all} [options]``.

``env`` times ``gym.make(...).step`` against the bare PyBullet loop on the same URDF in the
same process (:mod:`crs_gym.benchmark`; report the ratio, not raw seconds, on a shared
machine); ``lwpr`` runs ``scripts/bench_lwpr.py`` (the LWPR library against the reference C
library's rates); ``agents`` runs ``scripts/bench_agents.py`` (each controller's time per
1 ms step beside the env's); ``all`` runs the three with their defaults. Each prints a table
and writes JSON under ``results/``; options after the name go to that benchmark.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import crs_gym
from crs_gym.benchmark import benchmark_env


def env_main(argv: list[str] | None = None) -> int:
    """The env-vs-raw-PyBullet benchmark."""
    parser = argparse.ArgumentParser(prog="benchmark.py env", description="env step rate")
    parser.add_argument("--env", default=crs_gym.ENV_IDS[0], choices=crs_gym.ENV_IDS)
    parser.add_argument("--chunk", type=int, default=250, help="steps per timed chunk (250)")
    parser.add_argument(
        "--chunks", type=int, default=200, help="chunks per loop, the loops alternating (200)"
    )
    parser.add_argument("--out", type=Path, default=Path("results/bench_env.json"))
    args = parser.parse_args(argv)
    if args.chunk < 1 or args.chunks < 1:
        parser.error("--chunk and --chunks must be >= 1")
    result = benchmark_env(args.env, chunk=args.chunk, chunks=args.chunks)
    print(f"{'loop':<42}{'steps/s':>12}{'us/step':>10}")
    for label, key in (("raw PyBullet (get + set torques + step)", "raw_steps_per_s"),
                       (f"gym.make({args.env!r}).step", "env_steps_per_s")):  # fmt: skip
        print(f"{label:<42}{result[key]:>12,.0f}{1e6 / result[key]:>10.1f}")
    print(
        f"env / raw rate: {result['ratio']:.2f} (fastest tenth of the chunks; "
        f"median of the per-chunk ratios {result['ratio_median_chunk']:.2f})"
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps({"env_id": args.env, **result}, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Dispatch to the benchmark named first."""
    import bench_agents
    import bench_lwpr

    argv = list(sys.argv[1:] if argv is None else argv)
    benches = {"env": env_main, "lwpr": bench_lwpr.main, "agents": bench_agents.main}
    what = argv.pop(0) if argv and not argv[0].startswith("-") else "env"
    if what == "all":
        for name, bench in benches.items():
            print(f"== {name}")
            bench([])
        return 0
    if what not in benches:
        print(f"error: unknown benchmark {what!r}; valid: {[*benches, 'all']}", file=sys.stderr)
        return 2
    return benches[what](argv) or 0


if __name__ == "__main__":
    raise SystemExit(main())
