"""Run one agent on one env for N cycles and write per-cycle RMS errors as JSON.

Example::

    python scripts/evaluate.py --env crs_gym/A460Figure8-v0 --agent lwpr-ff --init rbd \
        --cycles 20 --seed 0 --out results/lwpr_rbd.json --save-model results/lwpr_rbd.npz

Options are ``key=value`` with Python-literal values (``--agent-opt kp=150``,
``--agent-opt "lwpr={'init_D': 2.0}"``, ``--env-opt Tc=4.0``). Bad names or values end with a
message and exit code 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agents.experiments.runner import DEFAULT_ENV_ID, build_agent, parse_options, run_agent


def main(argv: list[str] | None = None) -> int:
    """Parse arguments, run, write the JSON; returns the exit code."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default=DEFAULT_ENV_ID, help="env id (default %(default)s)")
    p.add_argument("--agent", required=True, help="agent name, e.g. pd, ff, ct, lwpr-ff")
    p.add_argument("--init", help="lwpr-ff initialisation: mb, rbd, gravity, none, load")
    p.add_argument("--agent-opt", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--env-opt", action="append", default=[], metavar="KEY=VALUE")
    p.add_argument("--cycles", type=int, default=1, help="trajectory cycles (default 1)")
    p.add_argument("--seed", type=int, default=0, help="env seed (default 0)")
    p.add_argument("--out", type=Path, required=True, help="JSON file to write")
    p.add_argument("--save-model", type=Path, help="save the learned model here afterwards")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = p.parse_args(argv)
    try:
        agent_opts = parse_options(args.agent_opt)
        env_opts = parse_options(args.env_opt)
        if args.init is not None:
            agent_opts["init"] = args.init
        agent = build_agent(args.agent, args.env, env_opts, **agent_opts)
        if args.save_model is not None and not hasattr(agent, "save"):
            raise ValueError(f"agent {args.agent!r} has no model to save (--save-model)")
        result = run_agent(
            agent, args.env, args.cycles, args.seed, env_opts, progress=not args.no_progress
        )
    except (ValueError, TypeError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(result.to_json())
    if args.save_model is not None:
        args.save_model.parent.mkdir(parents=True, exist_ok=True)
        agent.save(args.save_model)
    for c in result.cycles:
        print(
            f"cycle {c.cycle}: joint {c.rms_joint_deg_avg:.4f} deg, task {c.rms_task_mm_avg:.3f} mm"
            + (f", RFs {c.num_rfs}" if c.num_rfs is not None else "")
        )
    if result.termination:
        print(f"terminated: {result.termination}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
