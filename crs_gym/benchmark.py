"""Speed of the environment against the bare PyBullet torque loop on the same URDF.

Both loops live in one process and run in alternating chunks of a few hundred steps, so a burst
of load from other tenants of a shared machine hits both alike; each loop's rate is taken from
its fastest chunks (a low percentile of the chunk times), and the figure that matters is the
ratio of the two rates. Both hold the arm at the reference's start pose against gravity: the
raw loop with the gravity torque, the env with the stall voltage that makes it,
``V = R tau_g / (N Kt)``. Neither spends its time falling onto a joint limit (PyBullet's limit
constraints make a step dearer) or in terminated episodes.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Any

import gymnasium as gym
import numpy as np
import pybullet as pb
from numpy.typing import NDArray

from crs_gym.assets import TRUE_URDF
from crs_gym.bullet import connect_raw

#: Percentile of the chunk times that stands for a loop's speed (the fastest tenth).
CHUNK_PERCENTILE = 10.0


class _RawLoop:
    """getJointStates + setJointMotorControlArray + stepSimulation, holding the arm at ``q0``."""

    def __init__(self, q0: NDArray[np.float64]) -> None:
        self.cid = cid = connect_raw()
        pb.setGravity(0, 0, -9.81, physicsClientId=cid)
        pb.setTimeStep(1e-3, physicsClientId=cid)
        self.robot = pb.loadURDF(str(TRUE_URDF), useFixedBase=True, physicsClientId=cid)
        self.joints = [0, 1, 2]
        for j in self.joints:
            pb.resetJointState(self.robot, j, float(q0[j]), 0.0, physicsClientId=cid)
        pb.setJointMotorControlArray(
            self.robot, self.joints, pb.VELOCITY_CONTROL, forces=[0.0] * 3, physicsClientId=cid
        )
        zeros = [0.0] * 3
        self.tau = list(
            pb.calculateInverseDynamics(
                self.robot, [float(v) for v in q0], zeros, zeros, physicsClientId=cid
            )
        )

    def run(self, steps: int) -> None:
        robot, joints, tau, cid = self.robot, self.joints, self.tau, self.cid
        for _ in range(steps):
            pb.getJointStates(robot, joints, physicsClientId=cid)
            pb.setJointMotorControlArray(
                robot, joints, pb.TORQUE_CONTROL, forces=tau, physicsClientId=cid
            )
            pb.stepSimulation(physicsClientId=cid)

    def close(self) -> None:
        pb.disconnect(self.cid)


class _EnvLoop:
    """``env.step`` through ``gym.make`` (default kwargs: one-cycle episodes in a
    ``TimeLimit``, reset when one ends) at the voltage that holds ``tau_hold`` at rest."""

    def __init__(self, env_id: str, tau_hold: list[float], kwargs: dict[str, Any]) -> None:
        self.env = gym.make(env_id, **kwargs)
        self.env.reset(seed=0)
        m = self.env.unwrapped.motor
        self.action = (m.R * np.asarray(tau_hold) / (m.N * m.Kt)).astype(np.float32)
        self.env.step(self.action)  # the passive checker's first-step checks are not timed

    def run(self, steps: int) -> None:
        step, action = self.env.step, self.action
        for _ in range(steps):
            _, _, terminated, truncated, _ = step(action)
            if terminated:
                raise RuntimeError("the benchmark's holding voltage let the arm fall")
            if truncated:
                self.env.reset()

    def close(self) -> None:
        self.env.close()


def _chunk_seconds(run: Callable[[int], None], chunk: int) -> tuple[float, float]:
    """Wall-clock and CPU seconds of ``chunk`` steps of ``run``."""
    start, cpu = time.perf_counter(), time.process_time()
    run(chunk)
    return time.perf_counter() - start, time.process_time() - cpu


def benchmark_env(
    env_id: str = "crs_gym/A460Figure8-v0",
    chunk: int = 250,
    chunks: int = 200,
    env_kwargs: Mapping[str, Any] | None = None,
) -> dict[str, float]:
    """Step rates (steps/s) of the env and of the raw loop, and their ratio.

    ``ratio`` is by the wall clock; ``cpu_ratio`` by this process's CPU time, which a busy
    shared machine disturbs less (waiting for a core does not count, though a loaded core's
    caches still slow both loops).

    :param chunk: steps per timed chunk.
    :param chunks: chunks per loop, alternating between the two loops.
    :param env_kwargs: arguments of the env (default: none), e.g. ``{"plant": "paper"}``.
    """
    if chunk < 1 or chunks < 1:
        raise ValueError(f"chunk={chunk!r} and chunks={chunks!r} must be >= 1")
    probe = gym.make(env_id)
    q0 = probe.unwrapped.reference.sample(0)[:3].copy()
    probe.close()
    raw = _RawLoop(q0)
    env = _EnvLoop(env_id, raw.tau, dict(env_kwargs or {}))
    try:
        # times[i] = (raw wall, raw cpu, env wall, env cpu) of chunk pair i
        times = np.array(
            [(*_chunk_seconds(raw.run, chunk), *_chunk_seconds(env.run, chunk))
             for _ in range(chunks)]
        )  # fmt: skip
    finally:
        env.close()
        raw.close()
    raw_s, raw_cpu, env_s, env_cpu = np.percentile(times, CHUNK_PERCENTILE, axis=0) / chunk
    return {
        "env_steps_per_s": 1.0 / env_s,
        "raw_steps_per_s": 1.0 / raw_s,
        "ratio": raw_s / env_s,
        "ratio_median_chunk": float(np.median(times[:, 0] / times[:, 2])),
        "cpu_ratio": raw_cpu / env_cpu,
        "cpu_ratio_median_chunk": float(np.median(times[:, 1] / times[:, 3])),
        "steps_timed": chunk * chunks,
    }
