"""The state of an LWPR model: one float64 buffer that the numba kernels take whole.

One buffer instead of several arrays makes a compiled call cheap (numba's dispatch cost grows
with the number of array arguments) and lets the kernels find everything from one data
pointer (:mod:`agents.lwpr.ptr`). Its parts, in order:

- a header of int64 entries (the buffer's first ``header_size(n_out)`` float64 slots, read
  as int64): ``n_in``, ``n_out``, the RF capacity per output, the row length (stride), the
  starts of the real parameters, of the workspace and of the RF rows, ``n_in**2``; then the
  ``N_OFF`` field offsets of a row (:func:`agents.lwpr.layout.offsets`, the stride last);
  then ``counts``: the number of RFs of each output and the number pruned (``2 n_out``);
- the reals: the numeric parameters (slots ``PRM_*`` of :mod:`agents.lwpr.rf`),
  ``norm_in``, ``norm_out`` and ``stats`` (number of updates, mean and variance of the raw
  inputs, ``1 + 2 n_in``);
- the workspace: ``N_WS`` scratch rows of ``n_in**2`` floats, then three rows ``metric``
  with the initial D, its factor M and the initial learning rates, flattened (diagonals for
  ``diag_only``);
- the RF rows: ``(n_out, capacity, stride)`` (:mod:`agents.lwpr.layout`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agents.lwpr.layout import FIELDS
from agents.lwpr.rf import N_PRM, N_WS

HDR_N, HDR_NOUT, HDR_CAP, HDR_STRIDE, HDR_REALS, HDR_WS, HDR_F, HDR_NN = range(8)
HDR_OFF = 8  # the field offsets start here
N_OFF = len(FIELDS) + 1
HDR_COUNTS = HDR_OFF + N_OFF


def header_size(n_out: int) -> int:
    """Number of int64 header entries."""
    return HDR_COUNTS + 2 * n_out


def n_reals(n: int, n_out: int) -> int:
    """Number of reals: parameters, ``norm_in``, ``norm_out`` and ``stats``."""
    return N_PRM + n + n_out + 1 + 2 * n


def new_state(
    n: int, n_out: int, off: np.ndarray, capacity: int, reals: np.ndarray, metric: np.ndarray
) -> np.ndarray:
    """A state buffer without RFs for ``n`` inputs and ``n_out`` outputs: field offsets
    ``off`` (:func:`agents.lwpr.layout.offsets`), room for ``capacity`` RFs per output, the
    ``reals`` and the initial ``metric`` rows ``(3, m)`` (``m`` = ``n`` or ``n * n``)."""
    nn = n * n
    stride = int(off[-1])
    base_reals = header_size(n_out)
    base_ws = base_reals + n_reals(n, n_out)
    base_f = base_ws + (N_WS + 3) * nn
    state = np.zeros(base_f + n_out * capacity * stride)
    hdr = state[:base_reals].view(np.int64)
    hdr[:HDR_OFF] = (n, n_out, capacity, stride, base_reals, base_ws, base_f, nn)
    hdr[HDR_OFF:HDR_COUNTS] = off
    state[base_reals:base_ws] = reals
    ws = state[base_ws:base_f].reshape(N_WS + 3, nn)
    ws[N_WS:, : metric.shape[1]] = metric
    return state


def grown(state: np.ndarray, capacity: int) -> np.ndarray:
    """A copy of ``state`` with room for ``capacity`` RFs per output (no fewer than now)."""
    v = views(state)
    cap = max(capacity, v.F.shape[1])
    base_f = int(v.header[HDR_F])
    out = np.zeros(base_f + v.F.shape[0] * cap * v.F.shape[2])
    out[:base_f] = state[:base_f]
    out[:base_f].view(np.int64)[HDR_CAP] = cap
    out[base_f:].reshape(v.F.shape[0], cap, v.F.shape[2])[:, : v.F.shape[1]] = v.F
    return out


@dataclass(frozen=True)
class StateViews:
    """Named numpy views of a state buffer (valid until the buffer is replaced)."""

    header: np.ndarray  #: int64 header
    off: np.ndarray  #: field offsets of a row (stride last)
    counts: np.ndarray  #: ``(2, n_out)``: RFs and pruned RFs per output
    prm: np.ndarray  #: numeric parameters
    norm_in: np.ndarray
    norm_out: np.ndarray
    stats: np.ndarray  #: number of updates, mean and variance of the raw inputs
    ws: np.ndarray  #: ``(N_WS + 3, n * n)`` workspace and initial metric rows
    F: np.ndarray  #: ``(n_out, capacity, stride)`` RF rows


def views(state: np.ndarray) -> StateViews:
    """The named parts of ``state``."""
    h = state[:HDR_COUNTS].view(np.int64)
    n, n_out, cap, stride, base_reals, base_ws, base_f, nn = (int(v) for v in h[:HDR_OFF])
    header = state[:base_reals].view(np.int64)
    reals = state[base_reals:base_ws]
    return StateViews(
        header=header,
        off=header[HDR_OFF:HDR_COUNTS],
        counts=header[HDR_COUNTS:].reshape(2, n_out),
        prm=reals[:N_PRM],
        norm_in=reals[N_PRM : N_PRM + n],
        norm_out=reals[N_PRM + n : N_PRM + n + n_out],
        stats=reals[N_PRM + n + n_out :],
        ws=state[base_ws:base_f].reshape(N_WS + 3, nn),
        F=state[base_f:].reshape(n_out, cap, stride),
    )
