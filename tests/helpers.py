"""Shared helpers for the tests (the env ids, a display check, a plain PD law)."""

from __future__ import annotations

import os

import numpy as np
import pytest

import crs_gym  # noqa: F401  (registers the environments)

FIG8 = "crs_gym/A460Figure8-v0"

#: True when a display is available (e.g. under ``xvfb-run``), which PyBullet's GUI needs.
HAS_DISPLAY = bool(os.environ.get("DISPLAY"))
needs_display = pytest.mark.skipif(
    not HAS_DISPLAY,
    reason="render_mode='human' opens PyBullet's GUI, which needs a display; .ci/run provides "
    "one with xvfb-run",
)


def pd_volts(obs: np.ndarray, kp: float = 200.0, kd: float = 4.0) -> np.ndarray:
    """A plain joint PD law on an observation, for tests that need the arm to stay up."""
    o = obs.astype(np.float64)
    return (kp * (o[6:9] - o[0:3]) - kd * o[3:6]).astype(np.float32)


def without_packages(*names: str) -> str:
    """Python code that, run first in a fresh interpreter, makes the top-level packages
    ``names`` impossible to import, as on a machine where they are not installed."""
    return (
        "import sys\n"
        "class NotInstalled:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        f"        if name.partition('.')[0] in {tuple(names)!r}:\n"
        "            raise ModuleNotFoundError(f'No module named {name!r}', name=name)\n"
        "sys.meta_path.insert(0, NotInstalled())\n"
    )
