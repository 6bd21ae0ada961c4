"""Per-step time of each agent beside the env: ``python scripts/bench_agents.py [--cycles N]``.

Prints a table and writes ``results/bench_agents.json`` (see
:mod:`agents.experiments.benchmark`).
The real-time target is env + act + observe < 1000 us per 1 ms step on one core.
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path

from agents.experiments.benchmark import benchmark_agents
from agents.experiments.runner import DEFAULT_ENV_ID

BUDGET_US = 1000.0


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, print the table, write the JSON."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default=DEFAULT_ENV_ID)
    parser.add_argument("--cycles", type=int, default=1, help="cycles per agent (default 1)")
    parser.add_argument("--out", type=Path, default=Path("results/bench_agents.json"))
    args = parser.parse_args(argv)
    if args.cycles < 1:
        parser.error("--cycles must be >= 1")
    rows = benchmark_agents(env_id=args.env, n_cycles=args.cycles)
    head = ("agent", "act+obs", "p99", "env", "total", "p99", "max", "RFs")
    print(f"{head[0]:<20}" + "".join(f"{h:>10}" for h in head[1:7]) + f"  {head[7]}")
    for r in rows:
        times = (r.agent_mean_us, r.agent_p99_us, r.env_mean_us, r.total_mean_us,
                 r.total_p99_us, r.total_max_us)  # fmt: skip
        print(f"{r.label:<20}" + "".join(f"{t:>10.1f}" for t in times) + f"  {r.num_rfs or '-'}")
    print(f"(us per 1 ms step; real-time budget {BUDGET_US:.0f} us)")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    report = {
        "env_id": args.env,
        "n_cycles": args.cycles,
        "budget_us": BUDGET_US,
        "machine": {"python": platform.python_version(), "processor": platform.processor()},
        "agents": [r.to_dict() for r in rows],
    }
    args.out.write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
