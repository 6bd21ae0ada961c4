"""Causal streaming filters for the controllers' measured signals (paper Sec. 5.3).

The paper smooths the numerically differentiated encoder signal with a causal second-order
Butterworth filter before computed-torque control uses it. :class:`Butterworth` is that filter
as a per-sample recursion: the coefficients come from :func:`scipy.signal.butter` once, and each
control period costs a few vector multiply-adds (direct form II transposed, one biquad per
second-order section), with the filter state kept across steps.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal

Array = NDArray[np.float64]

#: Cutoff of the velocity smoothing filter (Hz). One encoder count per 1 ms step is 0.016 rad/s
#: of differentiation noise; at 30 Hz the second-order filter passes the figure-8's motion
#: (below 1 Hz) and delays it by about 7.5 ms (its low-frequency group delay), the cost the
#: paper blames for CT falling behind FF (Sec. 5.3).
CUTOFF_HZ_DEFAULT = 30.0


class Butterworth:
    """Causal low-pass Butterworth filter of several channels, one sample at a time.

    Runs ``scipy.signal.sosfilt`` (equivalently ``lfilter`` for one section) sample by sample:
    for each second-order section with numerator ``b`` and denominator ``a`` (``a0 = 1``),
    direct form II transposed::

        y  = b0 x + z1
        z1 = b1 x - a1 y + z2
        z2 = b2 x - a2 y

    :param cutoff_hz: -3 dB frequency (Hz), below the Nyquist frequency ``1 / (2 dt)``.
    :param dt: sample period (s).
    :param n_channels: number of signals filtered in parallel (e.g. one per joint).
    :param order: filter order, even (default 2, the paper's second-order filter).
    :raises ValueError: for a cutoff outside ``(0, 1 / (2 dt))``, a bad ``dt`` or order.
    """

    def __init__(self, cutoff_hz: float, dt: float, n_channels: int, order: int = 2) -> None:
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt={dt!r} must be a finite period > 0 (s)")
        nyquist = 0.5 / dt
        if not (np.isfinite(cutoff_hz) and 0 < cutoff_hz < nyquist):
            raise ValueError(f"cutoff_hz={cutoff_hz!r} must be in (0, {nyquist:g}) Hz")
        if not (isinstance(order, int) and order >= 2 and order % 2 == 0):
            raise ValueError(f"order={order!r} must be an even int >= 2")
        if not (isinstance(n_channels, int) and n_channels >= 1):
            raise ValueError(f"n_channels={n_channels!r} must be an int >= 1")
        self.cutoff_hz = float(cutoff_hz)
        self.dt = float(dt)
        self.n_channels = n_channels
        self.sos = signal.butter(order, cutoff_hz, btype="low", fs=1.0 / dt, output="sos")
        # (b0, b1, b2, a1, a2) per section as Python floats: cheaper per sample than array rows
        self._coefs = [(b0, b1, b2, a1, a2) for b0, b1, b2, _, a1, a2 in self.sos.tolist()]
        self._zi_step = signal.sosfilt_zi(self.sos)  # (sections, 2): steady state of a unit step
        self._z = np.zeros((len(self.sos), 2, n_channels))

    def reset(self, x0: ArrayLike | None = None) -> None:
        """Clear the state, or set it to the steady state of a constant input.

        :param x0: that input, one value per channel (or one for all); ``None``: zero state.
        """
        if x0 is None:
            self._z[:] = 0.0
        else:
            x = np.broadcast_to(np.asarray(x0, dtype=np.float64), (self.n_channels,))
            self._z[:] = self._zi_step[:, :, None] * x

    def __call__(self, x: ArrayLike) -> Array:
        """Filter one sample; returns the filtered sample.

        :param x: the sample, one value per channel.
        """
        y = np.asarray(x, dtype=np.float64)
        for (b0, b1, b2, a1, a2), z in zip(self._coefs, self._z, strict=True):
            u = y
            y = b0 * u + z[0]
            z[0] = b1 * u - a1 * y + z[1]
            z[1] = b2 * u - a2 * y
        return y


class VelocityFilter:
    """The measured joint velocity, smoothed by a causal 2nd-order Butterworth filter.

    The observation's ``qd`` is the backward difference of the encoder angles (numerical
    differentiation, noisy from quantisation); this is the smoothed ``qd_f`` the paper's CT
    and LWPR controllers use (Sec. 5.3).

    :param cutoff_hz: filter cutoff (Hz).
    :param dt: control period (s).
    :param n_joints: number of joints.
    """

    def __init__(self, cutoff_hz: float, dt: float, n_joints: int) -> None:
        self.filter = Butterworth(cutoff_hz, dt, n_joints)

    def reset(self, parts: dict[str, NDArray[np.float64]]) -> None:
        """Start from the observation's velocity as a steady state."""
        self.filter.reset(parts["qd"])

    def __call__(self, parts: dict[str, NDArray[np.float64]]) -> NDArray[np.float64]:
        """``qd_f`` for this observation's parts (advances the filter by one period)."""
        return self.filter(parts["qd"])
