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
import zipfile
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from agents.files import atomic_path

Array = NDArray[np.float64]
#: Largest data set a file may hold (points); 10x the paper's 50,000 is far beyond any use.
MAX_POINTS = 10_000_000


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
        """Read a file written by :meth:`save`; no pickle, shapes and values checked.

        :param path: the file.
        :raises ValueError: naming the file, for anything but a valid babbling data set.
        """
        try:
            with zipfile.ZipFile(path) as zf:
                size = sum(info.file_size for info in zf.infolist())
            if size > MAX_POINTS * 12 * 8 + 1_000_000:
                raise ValueError(f"{size} bytes uncompressed, more than {MAX_POINTS} points")
            with np.load(path, allow_pickle=False) as data:
                if set(data.files) != {"X", "Y", "config"}:
                    raise ValueError(f"members {sorted(data.files)}, expected X, Y, config")
                X, Y, config = data["X"], data["Y"], json.loads(str(data["config"]))
            if not isinstance(config, dict):
                raise ValueError("config is not a JSON object")
            return cls(X, Y, config)
        except FileNotFoundError:
            raise
        except (ValueError, OSError, zipfile.BadZipFile, json.JSONDecodeError) as err:
            raise ValueError(f"{os.fspath(path)!r} is not a babbling data file: {err}") from err
