"""Save a rendered frame of the arm on its path: ``python scripts/render_frame.py [--out PNG]``.

The arm runs under a plain PD law for ``--seconds`` before the snapshot, so the picture shows it
partway along the path (grey dots) with the current target (red).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np

import crs_gym
from agents import ControlSpec, make_agent
from agents.files import atomic_path, check_output_path
from crs_gym.view import env_view


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default=crs_gym.ENV_IDS[0], choices=crs_gym.ENV_IDS)
    parser.add_argument("--seconds", type=float, default=3.0, help="time before the snapshot")
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--out", type=Path, default=Path("results/arm.png"))
    args = parser.parse_args(argv)
    out = check_output_path(args.out)
    env = gym.make(args.env, render_mode="rgb_array", width=args.width, height=args.height)
    agent = make_agent("ff", ControlSpec.from_env(env))
    obs, _ = env.reset(seed=0)
    agent.reset(obs)
    for _ in range(round(args.seconds / env_view(env).dt)):
        obs, *_ = env.step(agent.act(obs))
    frame = np.asarray(env.render())
    env.close()
    with atomic_path(out) as tmp:
        plt.imsave(tmp, frame, format=out.suffix.lstrip(".") or "png")
    print(f"wrote {out} ({frame.shape[1]}x{frame.shape[0]})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
