"""Speed of the environment against the bare PyBullet torque loop on the same URDF.

Both loops run in one process, interleaved in rounds, so the machine's load hits them alike;
the figure that matters is the ratio of their rates.
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np
import pybullet as pb

from crs_gym.assets import TRUE_URDF


def _raw_loop(steps: int) -> float:
    """Seconds for ``steps`` of getJointStates + setJointMotorControlArray + stepSimulation."""
    cid = pb.connect(pb.DIRECT)
    try:
        pb.setGravity(0, 0, -9.81, physicsClientId=cid)
        pb.setTimeStep(1e-3, physicsClientId=cid)
        robot = pb.loadURDF(str(TRUE_URDF), useFixedBase=True, physicsClientId=cid)
        joints = [0, 1, 2]
        pb.setJointMotorControlArray(
            robot, joints, pb.VELOCITY_CONTROL, forces=[0.0] * 3, physicsClientId=cid
        )
        tau = [0.0, 0.0, 0.0]
        start = time.perf_counter()
        for _ in range(steps):
            pb.getJointStates(robot, joints, physicsClientId=cid)
            pb.setJointMotorControlArray(
                robot, joints, pb.TORQUE_CONTROL, forces=tau, physicsClientId=cid
            )
            pb.stepSimulation(physicsClientId=cid)
        return time.perf_counter() - start
    finally:
        pb.disconnect(cid)


def _env_loop(env_id: str, steps: int) -> float:
    """Seconds for ``steps`` of ``env.step`` through ``gym.make`` (zero volts, from reset)."""
    env = gym.make(env_id, n_cycles=None)
    try:
        env.reset(seed=0)
        action = np.zeros(3, dtype=np.float32)
        env.step(action)  # the passive checker's first-step checks are not what we time
        start = time.perf_counter()
        for _ in range(steps):
            env.step(action)
        return time.perf_counter() - start
    finally:
        env.close()


def benchmark_env(
    env_id: str = "crs_gym/A460Figure8-v0", steps: int = 5000, rounds: int = 5
) -> dict[str, float]:
    """Best-of-``rounds`` step rates (steps/s) of the env and of the raw loop, and their ratio."""
    raw, env = [], []
    for _ in range(rounds):
        raw.append(steps / _raw_loop(steps))
        env.append(steps / _env_loop(env_id, steps))
    raw_rate, env_rate = max(raw), max(env)
    return {"env_steps_per_s": env_rate, "raw_steps_per_s": raw_rate, "ratio": env_rate / raw_rate}
