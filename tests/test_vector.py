"""Vectorised envs: ``gym.make_vec`` in both modes and stable-baselines3's ``SubprocVecEnv``
give the rollouts of separate envs, seeded distinctly and reproducibly."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from tests.helpers import FIG8, pd_volts

KWARGS = {"Tc": 2.0}
STEPS = 40


def _single_rollout(seed: int) -> np.ndarray:
    env = gym.make(FIG8, **KWARGS)
    obs, _ = env.reset(seed=seed)
    trace = [obs]
    for _ in range(STEPS):
        obs, *_ = env.step(pd_volts(obs))
        trace.append(obs)
    env.close()
    return np.array(trace)


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_make_vec_equals_separate_envs_seeded_seed_plus_index(mode: str) -> None:
    envs = gym.make_vec(FIG8, num_envs=3, vectorization_mode=mode, **KWARGS)
    try:
        obs, _ = envs.reset(seed=10)
        trace = [obs]
        for _ in range(STEPS):
            obs, _, terminated, truncated, _ = envs.step(np.stack([pd_volts(o) for o in obs]))
            assert not terminated.any() and not truncated.any()
            trace.append(obs)
    finally:
        envs.close()
    trace = np.array(trace)  # (steps, env, obs)
    for i in range(3):
        np.testing.assert_array_equal(trace[:, i], _single_rollout(10 + i))
    # distinct seeds give distinct encoder noise, so the sub-envs differ
    assert not np.array_equal(trace[:, 0], trace[:, 1])


def test_make_vec_is_reproducible() -> None:
    def run() -> np.ndarray:
        envs = gym.make_vec(FIG8, num_envs=2, vectorization_mode="sync", **KWARGS)
        obs, _ = envs.reset(seed=5)
        out = [obs]
        for _ in range(10):
            obs, *_ = envs.step(np.zeros((2, 3), dtype=np.float32))
            out.append(obs)
        envs.close()
        return np.array(out)

    np.testing.assert_array_equal(run(), run())


def test_stable_baselines3_subproc_vec_env_gives_the_same_rollouts() -> None:
    from stable_baselines3.common import vec_env

    # a worker process has not imported crs_gym: the "module:id" form imports it first
    envs = vec_env.SubprocVecEnv([lambda: gym.make(f"crs_gym:{FIG8}", **KWARGS)] * 2)
    try:
        envs.seed(20)
        obs = envs.reset()
        trace = [obs]
        for _ in range(STEPS):
            obs, _, dones, _ = envs.step(np.stack([pd_volts(o) for o in obs]))
            assert not dones.any()
            trace.append(obs)
    finally:
        envs.close()
    trace = np.array(trace)
    for i in range(2):
        np.testing.assert_array_equal(trace[:, i], _single_rollout(20 + i))
