"""Causal streaming filters for the controllers' measured signals (paper Sec. 5.3).

The paper smooths the numerically differentiated encoder signal with a causal second-order
Butterworth filter before computed-torque control uses it. :class:`Butterworth` is that filter
as a per-sample recursion: the coefficients come from :func:`scipy.signal.butter` once, and each
control period is one compiled call (:func:`_sos_step`: direct form II transposed, one biquad
per second-order section), with the filter state kept across steps. The compiled step does the
same IEEE multiplies and adds, in the same order, as the vector arithmetic it replaced (bit for
bit), at about a tenth of its cost (1-2 us a call against 17-24 us, 3 channels, busy machine).
"""

from __future__ import annotations

import functools

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray
from scipy import signal

from agents.jit import jit_disabled

Array = NDArray[np.float64]

#: Cutoff of the velocity smoothing filter (Hz). One encoder count per 1 ms step is 0.016 rad/s
#: of differentiation noise; at 30 Hz the second-order filter passes the figure-8's motion
#: (below 1 Hz) and delays it by about 7.5 ms (its low-frequency group delay), the cost the
#: paper blames for CT falling behind FF (Sec. 5.3).
CUTOFF_HZ_DEFAULT = 30.0
#: The one signature :func:`_sos_step` is compiled for: coefficients ``(sections, 5)``, state
#: ``(sections, 2, channels)``, the sample ``(channels,)``, filtered in place.
_SIGNATURE = "void(float64[:, ::1], float64[:, :, ::1], float64[::1])"


@njit(cache=True)
def _sos_step(coefs, z, y):  # type: ignore[no-untyped-def]  # numba types it (_SIGNATURE)
    """One sample through every section, in place: ``y`` in, the filtered sample out."""
    for s in range(coefs.shape[0]):
        b0, b1, b2, a1, a2 = coefs[s, 0], coefs[s, 1], coefs[s, 2], coefs[s, 3], coefs[s, 4]
        for c in range(y.shape[0]):
            u = y[c]
            v = b0 * u + z[s, 0, c]
            z[s, 0, c] = b1 * u - a1 * v + z[s, 1, c]
            z[s, 1, c] = b2 * u - a2 * v
            y[c] = v


@functools.cache
def compile_filter() -> None:
    """Compile :func:`_sos_step` for its one signature (or load it from numba's cache), once
    per process, and let numba compile nothing else for it: :class:`Butterworth` passes only
    that signature's types. With numba's JIT off (``NUMBA_DISABLE_JIT=1``) it runs as Python
    and there is nothing to compile."""
    if jit_disabled():
        return
    _sos_step.compile(_SIGNATURE)
    _sos_step.disable_compile()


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
        # (b0, b1, b2, a1, a2) per section (a0 = 1), the rows the compiled step reads
        self._coefs = np.ascontiguousarray(self.sos[:, [0, 1, 2, 4, 5]], dtype=np.float64)
        self._zi_step = signal.sosfilt_zi(self.sos)  # (sections, 2): steady state of a unit step
        self._z = np.zeros((len(self.sos), 2, n_channels))
        compile_filter()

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
        """Filter one sample; returns the filtered sample (a new array).

        :param x: the sample, one value per channel.
        :raises ValueError: for a sample of another shape (the state is left as it was).
        """
        y = np.array(x, dtype=np.float64)  # a new writeable C-contiguous vector: the result
        if y.shape != (self.n_channels,):
            raise ValueError(f"x has shape {y.shape}, expected ({self.n_channels},)")
        _sos_step(self._coefs, self._z, y)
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
