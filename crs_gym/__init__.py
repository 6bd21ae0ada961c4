"""crs-gym: a Gymnasium environment of the CRS A460 arm driven by motor voltages.

``import crs_gym`` registers the environments listed in :data:`ENV_IDS`::

    import gymnasium as gym
    import crs_gym  # noqa: F401
    env = gym.make("crs_gym/A460Figure8-v0", Tc=8.0, n_cycles=2)
"""

from __future__ import annotations

import importlib
from typing import Any

import gymnasium as gym

from crs_gym.layout import OBS_SLICES

__version__ = "0.1.0"

_ENVS = {
    # The paper's task: a figure-8 in the horizontal XY plane (Sec. 5.3).
    "crs_gym/A460Figure8-v0": {"trajectory": "figure8"},
    # A second path family: a circle in a vertical plane.
    "crs_gym/A460Circle-v0": {"trajectory": "circle"},
}
#: Every registered environment id.
ENV_IDS: list[str] = list(_ENVS)

for _env_id, _kwargs in _ENVS.items():
    if _env_id not in gym.registry:
        gym.register(id=_env_id, entry_point="crs_gym.envs.a460:make_a460", kwargs=_kwargs)

__all__ = ["ENV_IDS", "OBS_SLICES", "A460Env"]


def __getattr__(name: str) -> Any:
    # The env class loads PyBullet and Pinocchio: only on first use, so that importing the
    # package (or crs_gym.layout, which controllers read) stays light.
    if name == "A460Env":
        return importlib.import_module("crs_gym.envs").A460Env
    raise AttributeError(f"module 'crs_gym' has no attribute {name!r}")
