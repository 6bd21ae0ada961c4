"""Training a residual policy with stable-baselines3 (SAC, or TD3) in :class:`ResidualEnv`.

The actor's output layer starts at zero, so the first policy is the base controller exactly
(:func:`zero_actor_output`); observations are normalised by ``VecNormalize`` (running mean and
variance, saved with the model), rewards are not: the env's reward is already O(1), the squared
tracking error in degrees. Training sets ``torch.set_num_threads(n_threads)``, one thread by
default: the networks are small and the machine is shared.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import stable_baselines3
import torch
from stable_baselines3.common.base_class import BaseAlgorithm
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.noise import NormalActionNoise
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize, sync_envs_normalization
from tqdm import tqdm

import crs_gym  # noqa: F401  (registers the envs)
from agents.residual.agent import (
    CONFIG_FILE,
    MODEL_FILE,
    NORMALIZER_FILE,
    algo_class,
)
from agents.residual.env import ALPHA_DEFAULT, FEATURE_SCALES, FRAME_SKIP_DEFAULT, ResidualEnv


@dataclass(frozen=True)
class TrainConfig:
    """How a residual policy is trained; saved in ``train.json``.

    :param base: base agent name (``"ff"`` or ``"pd"``; any registered agent works).
    :param algo: ``"sac"`` or ``"td3"``.
    :param timesteps: policy steps of training (``frame_skip`` ms each).
    :param seed: seed of the training env, the networks and the exploration.
    :param alpha: residual scale (V).
    :param frame_skip: 1 ms steps per policy action.
    :param reference_only: the policy sees only the reference and the phase (no feedback).
    :param env_id: the volts env, e.g. ``"crs_gym/A460Figure8-v0"``.
    :param Tc: period of one cycle of the reference (s).
    :param n_cycles: cycles per training episode.
    :param sensor_noise: encoder noise (counts), as in the env.
    :param learning_starts: policy steps of uniformly random residuals before learning starts.
    :param learning_rate: Adam step size of actor and critics.
    :param batch_size: minibatch size.
    :param gamma: discount per policy step (0.98 at 10 ms: a horizon of about 0.5 s, a few
        closed-loop time constants).
    :param net_arch: hidden layer sizes of actor and critics (small, to ship the policy).
    :param init_std: SAC's initial exploration std (before the tanh), set by the log-std bias.
    :param ent_coef: SAC's entropy coefficient (``"auto_X"``: tuned, starting at X).
    :param action_noise: TD3's Gaussian exploration noise (std, in action units).
    :param eval_freq: policy steps between evaluations (and at the start).
    :param eval_episodes: episodes per evaluation.
    :param eval_seed: seed of the evaluation env, apart from training and test seeds.
    :param n_threads: torch threads.
    """

    base: str = "ff"
    algo: str = "sac"
    timesteps: int = 50_000
    seed: int = 0
    alpha: float = ALPHA_DEFAULT
    frame_skip: int = FRAME_SKIP_DEFAULT
    reference_only: bool = False
    env_id: str = "crs_gym/A460Figure8-v0"
    Tc: float = 8.0
    n_cycles: int = 1
    sensor_noise: float = 1.0
    learning_starts: int = 1000
    learning_rate: float = 3e-4
    batch_size: int = 256
    gamma: float = 0.98
    net_arch: tuple[int, ...] = (128, 128)
    init_std: float = 0.1
    ent_coef: str = "auto_0.1"
    action_noise: float = 0.1
    eval_freq: int = 5000
    eval_episodes: int = 1
    eval_seed: int = 10_000
    n_threads: int = 1

    def __post_init__(self) -> None:
        algo_class(self.algo)
        for name in ("timesteps", "frame_skip", "n_cycles", "eval_freq", "eval_episodes"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise ValueError(f"{name}={value!r} must be an int >= 1")
        if not (math.isfinite(self.alpha) and self.alpha > 0):
            raise ValueError(f"alpha={self.alpha!r} must be finite volts > 0")
        if not self.init_std > 0:
            raise ValueError(f"init_std={self.init_std!r} must be > 0")

    def make_env(self, seed: int) -> ResidualEnv:
        """The residual env of this configuration, wrapped in a ``Monitor``, seeded."""
        inner = gym.make(
            self.env_id,
            Tc=self.Tc,
            n_cycles=self.n_cycles,
            sensor_noise=self.sensor_noise,
            frame_skip=1,
            normalize_action=False,
        )
        env = Monitor(
            ResidualEnv(inner, self.base, self.alpha, self.frame_skip, self.reference_only)
        )
        env.reset(seed=seed)
        return env


def zero_actor_output(model: BaseAlgorithm, init_std: float) -> None:
    """Zero the actor's output layer so its (deterministic) action is 0: the base controller.

    SAC: the mean layer's weights and bias are zero, the log-std layer's weights too and its
    bias ``log(init_std)``. TD3: the last linear layer before the tanh is zero, and the target
    actor copies the actor.
    """
    actor = model.actor
    with torch.no_grad():
        if hasattr(actor, "log_std"):
            for layer in (actor.mu, actor.log_std):
                layer.weight.zero_()
                layer.bias.zero_()
            actor.log_std.bias.fill_(math.log(init_std))
        else:
            last = actor.mu[-2]
            last.weight.zero_()
            last.bias.zero_()
            model.actor_target.load_state_dict(actor.state_dict())


class _Progress(BaseCallback):
    """A tqdm bar over the policy steps."""

    def __init__(self, total: int, enabled: bool) -> None:
        super().__init__()
        self.bar = tqdm(
            total=total, disable=not enabled, unit="step", desc="train residual", mininterval=2.0
        )

    def _on_step(self) -> bool:
        self.bar.update(self.training_env.num_envs)
        return True

    def _on_training_end(self) -> None:
        self.bar.close()


class _EvalCurve(BaseCallback):
    """Deterministic evaluation at the start and every ``eval_freq`` steps; keeps the best.

    The mean reward per policy step (about minus the squared tracking error in deg^2) makes
    the curve; the best policy so far and its normalisation stats are written to ``out``.
    """

    def __init__(self, eval_env: VecNormalize, config: TrainConfig, out: Path) -> None:
        super().__init__()
        self.eval_env, self.config, self.out = eval_env, config, out
        self.curve: list[dict[str, float]] = []
        self.best = -math.inf

    def _evaluate(self) -> None:
        sync_envs_normalization(self.training_env, self.eval_env)
        returns, lengths = evaluate_policy(
            self.model,
            self.eval_env,
            n_eval_episodes=self.config.eval_episodes,
            deterministic=True,
            return_episode_rewards=True,
        )
        per_step = float(np.sum(returns) / np.sum(lengths))
        self.curve.append({"timesteps": int(self.num_timesteps), "mean_step_reward": per_step})
        if per_step > self.best:
            self.best = per_step
            self.model.save(self.out / MODEL_FILE)
            self.training_env.save(str(self.out / NORMALIZER_FILE))

    def _on_training_start(self) -> None:
        self._evaluate()

    def _on_step(self) -> bool:
        if self.n_calls % self.config.eval_freq == 0:
            self._evaluate()
        return True


def train_residual(
    config: TrainConfig, out: str | Path, progress: bool = True, tensorboard_log: str | None = None
) -> dict[str, Any]:
    """Train a residual policy and write it to ``out``; returns what ``train.json`` holds.

    ``out`` gets ``model.zip`` and ``vecnormalize.pkl`` of the best evaluation (the zero
    residual, i.e. the base, if training never beats it) and ``train.json``: the
    configuration, the reference clock, the feature scales, steps, wall time, the eval curve
    and the best point.

    :param config: what to train.
    :param out: output directory (created).
    :param progress: show a progress bar.
    :param tensorboard_log: a TensorBoard log directory; None (off) by default.
    """
    torch.set_num_threads(config.n_threads)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    venv = VecNormalize(
        DummyVecEnv([lambda: config.make_env(config.seed)]), norm_obs=True, norm_reward=False
    )
    eval_env = VecNormalize(
        DummyVecEnv([lambda: config.make_env(config.eval_seed)]),
        norm_obs=True,
        norm_reward=False,
        training=False,
    )
    kwargs: dict[str, Any] = {
        "learning_rate": config.learning_rate,
        "buffer_size": config.timesteps,
        "learning_starts": config.learning_starts,
        "batch_size": config.batch_size,
        "gamma": config.gamma,
        "policy_kwargs": {"net_arch": list(config.net_arch)},
        "seed": config.seed,
        "device": "cpu",
        "tensorboard_log": tensorboard_log,
        "verbose": 0,
    }
    if config.algo == "sac":
        kwargs["ent_coef"] = config.ent_coef
    else:
        kwargs["action_noise"] = NormalActionNoise(np.zeros(3), np.full(3, config.action_noise))
    model = algo_class(config.algo)("MlpPolicy", venv, **kwargs)
    zero_actor_output(model, config.init_std)
    curve = _EvalCurve(eval_env, config, out)
    start = time.perf_counter()
    model.learn(
        config.timesteps, callback=CallbackList([_Progress(config.timesteps, progress), curve])
    )
    wall = time.perf_counter() - start
    best = max(curve.curve, key=lambda point: point["mean_step_reward"])
    reference = venv.envs[0].unwrapped.env.unwrapped.reference
    meta = {
        "config": asdict(config),
        "clock": {"dt": reference.dt, "n_lead": reference.n_lead, "n_cycle": reference.n_cycle},
        "feature_scales": FEATURE_SCALES,
        "steps": int(model.num_timesteps),
        "wall_time_s": wall,
        "eval_curve": curve.curve,
        "best": best,
        "versions": {
            "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__,
        },
    }
    (out / CONFIG_FILE).write_text(json.dumps(meta, indent=2) + "\n")
    venv.close()
    eval_env.close()
    return meta
