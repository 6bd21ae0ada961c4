"""Environment classes."""

from crs_gym.envs.a460 import OBS_SLICES, A460Env, make_a460

__all__ = ["OBS_SLICES", "A460Env", "make_a460"]
