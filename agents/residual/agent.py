"""The ``residual`` agent: a trained residual policy on top of its base controller."""

from __future__ import annotations

import json
import os
import pickle
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from agents.base import Agent, ControlSpec, Obs, Volts, register_agent
from agents.residual.env import FEATURE_SCALES, ResidualController

#: The shipped policy: SAC residual over FF on the figure-8 (Tc = 8 s); see its train.json.
DEFAULT_POLICY = Path(__file__).resolve().parent.parent / "policies" / "residual_ff"
#: Files of a saved policy, as :func:`agents.experiments.train_residual.train_residual` writes them.
MODEL_FILE, NORMALIZER_FILE, CONFIG_FILE = "model.zip", "vecnormalize.pkl", "train.json"
ALGOS = ("sac", "td3")


def algo_class(algo: str) -> Any:
    """The stable-baselines3 class of ``algo`` (``"sac"`` or ``"td3"``).

    :raises ValueError: for another name.
    """
    from stable_baselines3 import SAC, TD3  # the rl extra: imported only when used

    classes = {"sac": SAC, "td3": TD3}
    if algo not in classes:
        raise ValueError(f"unknown algo {algo!r}; valid: {list(ALGOS)}")
    return classes[algo]


def load_policy(path: str | os.PathLike[str]) -> tuple[Any, Any, dict[str, Any]]:
    """The SB3 model, its ``VecNormalize`` statistics and ``train.json`` saved in ``path``.

    :param path: a directory written by :func:`agents.experiments.train_residual.train_residual`.
    :raises FileNotFoundError: naming the directory or the file that is missing.
    """
    folder = Path(path)
    if not folder.is_dir():
        raise FileNotFoundError(f"residual policy directory {str(folder)!r} does not exist")
    for name in (MODEL_FILE, NORMALIZER_FILE, CONFIG_FILE):
        if not (folder / name).is_file():
            raise FileNotFoundError(f"residual policy {str(folder)!r} has no {name}")
    meta = json.loads((folder / CONFIG_FILE).read_text())
    model = algo_class(meta["config"]["algo"]).load(folder / MODEL_FILE, device="cpu")
    with open(folder / NORMALIZER_FILE, "rb") as f:
        normalizer = pickle.load(f)  # a VecNormalize without its venv: only normalize_obs is used
    return model, normalizer, meta


@contextmanager
def one_torch_thread() -> Iterator[None]:
    """Run torch on one thread inside the block, restoring the thread count after it.

    A forward pass of the small policy takes microseconds on one thread but milliseconds when
    torch spreads it over the cores of a busy machine (measured: a figure-8 cycle in 2.5 s
    instead of 13 s on the 2 shared cores of the development machine).
    """
    import torch

    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(previous)


@register_agent
class ResidualAgent(Agent):
    """``u = u_base + α π(s)``: a saved residual policy (deterministic) over its base controller.

    The base named in ``train.json`` runs every step and observes every step (a learning base
    keeps learning); the policy acts every ``frame_skip`` steps from :meth:`reset` and its
    residual is held in between, exactly as in :class:`agents.residual.env.ResidualEnv`. The
    policy's phase input counts steps since reset with the lead-in and cycle length it was
    trained with, so run it on that trajectory timing (``train.json``: ``clock``). Inference
    runs torch on one thread (:func:`one_torch_thread`).

    :param path: directory of a saved policy (model.zip, vecnormalize.pkl, train.json); the
        shipped residual-over-FF policy by default.
    """

    name = "residual"

    def __init__(self, spec: ControlSpec, path: str | os.PathLike[str] = DEFAULT_POLICY):
        super().__init__(spec)
        self.path = Path(path)
        self.model, self.normalizer, meta = load_policy(self.path)
        clock = meta["clock"]
        if not np.isclose(clock["dt"], spec.dt):
            raise ValueError(
                f"the policy in {str(self.path)!r} was trained at dt={clock['dt']} s, "
                f"this controller runs at dt={spec.dt} s"
            )
        if meta["feature_scales"] != FEATURE_SCALES:
            raise ValueError(
                f"the policy in {str(self.path)!r} was trained on features scaled by "
                f"{meta['feature_scales']}, this code scales them by {FEATURE_SCALES}"
            )
        cfg = meta["config"]
        self.controller = ResidualController(
            spec,
            cfg["base"],
            cfg["alpha"],
            cfg["frame_skip"],
            clock["n_lead"],
            clock["n_cycle"],
            cfg["reference_only"],
        )

    @property
    def config(self) -> dict[str, Any]:
        """The policy directory."""
        return {"path": str(self.path)}

    def reset(self, obs: Obs) -> None:
        """Reset the base, the step count and the residual."""
        self.controller.reset(obs)

    def act(self, obs: Obs) -> Volts:
        """Base volts plus the held residual; a new residual every ``frame_skip`` steps."""
        ctrl = self.controller
        if ctrl.policy_due:
            features = self.normalizer.normalize_obs(ctrl.features(obs))
            with one_torch_thread():
                action, _ = self.model.predict(features, deterministic=True)
            ctrl.hold(action)
        return ctrl.volts(obs)

    def observe(self, obs: Obs, action: Volts, reward: float, next_obs: Obs) -> None:
        """Pass the step on to the base controller."""
        self.controller.base.observe(obs, action, reward, next_obs)
