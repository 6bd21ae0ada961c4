"""Where the simulated arm's description lives: package data, found through importlib.resources.

``crs_gym/data/crs_a460.urdf`` is the true plant; every number in it carries its source. The
controllers' deliberately mismatched model is not here: it belongs to the controllers
(:mod:`agents.nominal`), so the simulator and the controllers share no model file.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

#: The true plant that the environment simulates.
TRUE_URDF = Path(str(resources.files("crs_gym") / "data" / "crs_a460.urdf"))
