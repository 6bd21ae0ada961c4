"""Where the robot descriptions live (the repository's top-level ``urdf/`` folder)."""

from __future__ import annotations

from pathlib import Path

URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"
#: The true plant that the environment simulates.
TRUE_URDF = URDF_DIR / "crs_a460.urdf"
#: The deliberately mismatched model the controllers are given (see the file's header).
NOMINAL_URDF = URDF_DIR / "crs_a460_nominal.urdf"
