"""Motor-babbling data: training points of the map (16), collected before a run and saved.

The paper initialises one of its LWPR models with about 50,000 points of motor babbling
(Sec. 5.3, after de la Cruz et al. 2011a; Peters & Schaal 2008): the arm is moved by
independent-joint PD control through small random motions in the region the task needs, and
every sampled ``(q, qd_f, qdd_target) -> volts`` pair, the map (16), is kept. Here the motions
are smooth sums of sinusoids around the task's joint-space range (taken from the env's
reference, as an operator would pick the babbling region), sampled every ``sample_every``
control periods (10: the paper's 100 Hz), so 50,000 points take 500 s of simulated time.

Collecting them is an experiment step (:func:`agents.experiments.babbling.collect_babbling`,
``crs-gym babble``), not something a controller does: this module only holds the data set, so
``lwpr-ff`` with ``init="mb"`` takes a :class:`BabblingData` (or its file) and never runs a
simulation.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.files import atomic_path
from agents.npz import ArraySpec, read_npz

Array = NDArray[np.float64]
#: Largest data set a file may hold (points); 200x the paper's 50,000 is far beyond any use.
MAX_POINTS = 10_000_000
#: Physical bounds of a point, per block of ``X`` (angle rad, velocity rad/s, acceleration
#: rad/s^2) and of ``Y`` (V): each an order of magnitude or more beyond the arm's (joint
#: ranges under one turn, measured velocities clipped at 10 rad/s, desired accelerations at
#: most 50 rad/s^2, a 32 V supply), so real data always fit and a corrupt file does not.
LIMITS = {"angle": 2 * np.pi, "velocity": 100.0, "acceleration": 1e4, "volts": 1000.0}
#: Most characters of the saved config (JSON).
MAX_CONFIG_CHARS = 2**16
_MEMBERS = {
    "X": ArraySpec("float64", (None, None)),
    "Y": ArraySpec("float64", (None, None)),
    "config": ArraySpec("text", (), max_bytes=4 * MAX_CONFIG_CHARS),
}


@dataclass
class BabblingData:
    """Training points of the map (16): inputs ``X = (q, qd_f, qdd_target)``, outputs volts.

    :param X: inputs, shape ``(n, 9)``: measured angles, filtered velocity, target acceleration.
    :param Y: applied (clipped) volts, shape ``(n, 3)``.
    :param config: how the data were collected (env, seed, gains, sampling).
    """

    X: Array
    Y: Array
    config: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        X = np.asarray(self.X, dtype=np.float64)
        Y = np.asarray(self.Y, dtype=np.float64)
        if X.ndim != 2 or Y.ndim != 2 or len(X) != len(Y) or X.shape[1] != 3 * Y.shape[1]:
            raise ValueError(
                f"babbling data must be X (n, 3 m) and Y (n, m); got X {X.shape}, Y {Y.shape}"
            )
        if not (np.all(np.isfinite(X)) and np.all(np.isfinite(Y))):
            raise ValueError("babbling data hold NaN or inf values")
        m = Y.shape[1]
        blocks = zip(LIMITS.items(), (X[:, :m], X[:, m : 2 * m], X[:, 2 * m :], Y), strict=True)
        for (what, bound), values in blocks:
            if values.size and np.max(np.abs(values)) > bound:
                raise ValueError(
                    f"babbling data hold {what} {np.max(np.abs(values)):g}, beyond the physical "
                    f"bound {bound:g} (agents.babbling.LIMITS)"
                )
        self.X, self.Y = X, Y

    def __len__(self) -> int:
        return len(self.X)

    @property
    def digest(self) -> str:
        """SHA-256 of the points (X then Y, float64 bytes): identifies the data set in run keys."""
        h = hashlib.sha256(np.ascontiguousarray(self.X).tobytes())
        h.update(np.ascontiguousarray(self.Y).tobytes())
        return h.hexdigest()

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write ``X``, ``Y`` and the config (JSON) to an ``.npz`` file, atomically.

        :param path: the file, written at exactly this name.
        """
        with atomic_path(path) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, X=self.X, Y=self.Y, config=np.array(json.dumps(self.config, default=str)))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> BabblingData:
        """Read a file written by :meth:`save` (bounded: :func:`agents.npz.read_npz`); no
        pickle, dtypes, shapes and values checked (finite, within :data:`LIMITS`).

        :param path: the file.
        :raises ValueError: naming the file, for anything but a valid babbling data set.
        """
        try:
            arrays = read_npz(path, _MEMBERS, MAX_POINTS * 12 * 8 + 4 * MAX_CONFIG_CHARS)
            config = json.loads(str(arrays["config"]))
            if not isinstance(config, dict):
                raise ValueError("config is not a JSON object")
            return cls(arrays["X"], arrays["Y"], config)
        except FileNotFoundError:
            raise
        except (ValueError, RecursionError) as err:  # RecursionError: JSON nested too deep
            raise ValueError(f"{os.fspath(path)!r} is not a babbling data file: {err}") from None
