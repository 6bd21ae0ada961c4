"""Train a residual policy over a base controller (SAC or TD3) and save it.

    python scripts/train_residual.py --base ff --algo sac --timesteps 50000 --seed 0 \
        --out agents/policies/residual_ff

Writes model.zip, vecnormalize.pkl and train.json into ``--out``; run the result with
``scripts/evaluate.py --agent residual --agent-opt path=OUT``.
"""

from __future__ import annotations

import argparse
from dataclasses import fields
from typing import Any

from agents.experiments.train_residual import TrainConfig, train_residual


def main() -> None:
    """Parse the arguments (every :class:`TrainConfig` field is an option) and train."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", required=True, help="output directory")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.add_argument("--tensorboard-log", default=None, help="TensorBoard dir (off by default)")
    for field in fields(TrainConfig):
        default = field.default
        if isinstance(default, bool):
            kind: dict[str, Any] = {"action": argparse.BooleanOptionalAction, "default": default}
        elif isinstance(default, tuple):  # net_arch: one int per hidden layer
            kind = {"type": int, "nargs": "+", "default": list(default)}
        else:
            kind = {"type": type(default), "default": default}
        parser.add_argument(f"--{field.name.replace('_', '-')}", help=f"default: {default}", **kind)
    args = vars(parser.parse_args())
    out, progress, tb = args.pop("out"), not args.pop("no_progress"), args.pop("tensorboard_log")
    args["net_arch"] = tuple(args["net_arch"])
    meta = train_residual(TrainConfig(**args), out, progress=progress, tensorboard_log=tb)
    best = meta["best"]
    print(
        f"{meta['steps']} steps in {meta['wall_time_s']:.0f} s; best eval mean step reward "
        f"{best['mean_step_reward']:.4f} at step {best['timesteps']}; saved to {out}"
    )


if __name__ == "__main__":
    main()
