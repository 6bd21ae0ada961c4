"""Environment classes."""

from crs_gym.envs.a460 import A460Env, make_a460
from crs_gym.layout import OBS_SLICES

__all__ = ["OBS_SLICES", "A460Env", "make_a460"]
