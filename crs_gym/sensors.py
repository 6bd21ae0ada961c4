"""Joint encoders: quantised angles and their finite-difference velocity, as the real arm has."""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

#: 1000-line encoder read in quadrature (x4) on the motor, 100:1 gearing: counts per joint turn.
A460_COUNTS_PER_REV = 1000 * 4 * 100


class Encoders:
    """Quantised joint angles and the velocity a controller would compute from them.

    ``q_meas = resolution * round((q + n) / resolution)`` with ``n ~ N(0, (noise * resolution)^2)``
    and ``qd_meas = (q_meas[k] - q_meas[k-1]) / dt``, the noisy numerical derivative the paper's
    controllers have to live with (Sec. 5.3).

    :param counts_per_rev: encoder counts per joint revolution.
    :param noise_counts: standard deviation of additive angle noise before quantisation, in counts.
    :param dt: sampling period (s).
    :param n_joints: number of encoders.
    """

    def __init__(
        self, counts_per_rev: int, noise_counts: float, dt: float, n_joints: int = 3
    ) -> None:
        if not counts_per_rev > 0:
            raise ValueError(f"counts_per_rev={counts_per_rev!r} must be > 0")
        if not (np.isfinite(noise_counts) and noise_counts >= 0):
            raise ValueError(f"sensor_noise={noise_counts!r} must be a finite number >= 0 (counts)")
        self.resolution = 2.0 * np.pi / counts_per_rev
        self.noise_counts = float(noise_counts)
        self.dt = float(dt)
        self._no_noise = np.zeros(n_joints)
        self.q_prev: NDArray[np.float64] | None = None

    def _noise(self, rng: np.random.Generator) -> NDArray[np.float64]:
        """Standard normal draws (scaled by ``noise_counts`` inside the kernel)."""
        if self.noise_counts > 0:
            return rng.standard_normal(self._no_noise.shape[0])
        return self._no_noise

    def reset(self, q: NDArray[np.float64], rng: np.random.Generator) -> NDArray[np.float64]:
        """Read the angles at rest; the first velocity reading is zero."""
        self.q_prev, _ = _read(q, q, self._noise(rng), self.noise_counts, self.resolution, self.dt)
        return self.q_prev.copy()

    def read(
        self, q: NDArray[np.float64], rng: np.random.Generator
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Measured angles and their backward-difference velocity."""
        if self.q_prev is None:
            raise RuntimeError("Encoders.read() before reset()")
        q_meas, qd_meas = _read(
            q, self.q_prev, self._noise(rng), self.noise_counts, self.resolution, self.dt
        )
        self.q_prev = q_meas
        return q_meas, qd_meas


@numba.njit(cache=True)
def _read(q, q_prev, normal, noise_counts, resolution, dt):  # pragma: no cover - compiled
    """Quantised angles (``noise_counts * normal`` counts added first) and their difference."""
    q_meas = np.empty_like(q)
    qd_meas = np.empty_like(q)
    for j in range(q.shape[0]):
        q_meas[j] = np.round(q[j] / resolution + noise_counts * normal[j]) * resolution
        qd_meas[j] = (q_meas[j] - q_prev[j]) / dt
    return q_meas, qd_meas
