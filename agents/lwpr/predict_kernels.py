"""Model-level numba kernels of prediction: eq. (11) over all outputs and RFs, one query or many.

The state arrays are those of :mod:`agents.lwpr.kernels` (which also holds the update); the
entry points re-wrap them with :func:`agents.lwpr.kernels.unowned`, so the per-RF loop makes no
reference-counting traffic. :func:`max_weights` gives each output's largest activation, which
the prior (Algorithm 1) uses to decide where a new RF is needed.
"""

from __future__ import annotations

import math

from numba import njit

from agents.lwpr.kernels import (
    ERR_X,
    _normalised,
    all_finite,
    unbundle,
    unowned,
    unowned_int,
)
from agents.lwpr.rf import (
    BETA,
    BETA0,
    KERNEL_GAUSSIAN,
    MEAN_X,
    N_DATA,
    N_REG,
    PRM_CUTOFF,
    PRM_DIAG_ONLY,
    PRM_KERNEL,
    PRM_W_GEN,
    SSP,
    SSS2,
    SUM_ECV2,
    SUM_W,
    TRUST,
    WS_DX,
    WS_S,
    WS_XMZ,
    WS_XU,
    activation,
    project,
    q_limit,
)


@njit(cache=True, error_model="numpy", inline="always")
def _predict_output(Fd, nk, off, n, xn, cutoff, diag, kernel, with_conf, ws):
    """Prediction (11) of one output with its confidence (predictive standard deviation)."""
    xc = ws[WS_XMZ]
    xu = ws[WS_XU]
    s = ws[WS_S]
    q_max = q_limit(cutoff)
    sum_w = 0.0
    sum_wy = 0.0
    sum_wyy = 0.0
    sum_conf = 0.0
    for k in range(nk):
        w = activation(Fd, k, off, n, xn, diag, kernel, q_max, xu)[0]
        if w <= cutoff or Fd[k, off[TRUST]] == 0.0:
            continue
        nr = int(Fd[k, off[N_REG]])
        if Fd[k, off[N_DATA] + nr - 1] <= 2.0 * n:
            nr -= 1
        om = off[MEAN_X]
        for i in range(n):
            xc[i] = xn[i] - Fd[k, om + i]
        project(Fd, k, off, n, nr, xc, xu, s)
        yk = Fd[k, off[BETA0]]
        ob = off[BETA]
        for i in range(nr):
            yk += s[i] * Fd[k, ob + i]
        if with_conf:
            sig2 = 0.0
            for i in range(nr):
                sig2 += s[i] * s[i] / Fd[k, off[SSS2] + i]
            sig2 = (
                Fd[k, off[SUM_ECV2] + nr - 1]
                / (Fd[k, off[SUM_W] + nr - 1] - Fd[k, off[SSP]])
                * (1.0 + w * sig2)
            )
            sum_wyy += w * yk * yk
            sum_conf += w * sig2
        sum_wy += w * yk
        sum_w += w
    if sum_w <= 0.0:
        return 0.0, math.inf
    y = sum_wy / sum_w
    conf = math.sqrt(abs(sum_conf + sum_wyy - sum_wy * y)) / sum_w if with_conf else 0.0
    return y, conf


@njit(cache=True, error_model="numpy")
def _predict_specialised(Fd, nk, off, n, xn, cutoff, diag, kernel, with_conf, ws):
    """:func:`_predict_output` with the flags of the Gaussian kernel's four cases as constants:
    the compiler then drops their branches from the per-RF loop, which halves its time."""
    if kernel == KERNEL_GAUSSIAN:
        if diag:
            if with_conf:
                return _predict_output(Fd, nk, off, n, xn, cutoff, True, KERNEL_GAUSSIAN, True, ws)
            return _predict_output(Fd, nk, off, n, xn, cutoff, True, KERNEL_GAUSSIAN, False, ws)
        if with_conf:
            return _predict_output(Fd, nk, off, n, xn, cutoff, False, KERNEL_GAUSSIAN, True, ws)
        return _predict_output(Fd, nk, off, n, xn, cutoff, False, KERNEL_GAUSSIAN, False, ws)
    return _predict_output(Fd, nk, off, n, xn, cutoff, diag, kernel, with_conf, ws)


@njit(cache=True, error_model="numpy")
def predict(F_, ints_, reals_, x, with_conf, ws_, out):
    """Prediction of all outputs at ``x`` into ``out[0]``, confidence into ``out[1]``;
    returns ``ERR_X`` if x is not finite, else 0."""
    n = x.shape[0]
    if not all_finite(x):
        return ERR_X
    n_out = out.shape[1]
    F, ints, reals, ws = unowned(F_), unowned_int(ints_), unowned(reals_), unowned(ws_)
    off, counts, prm, norm_in, norm_out, _ = unbundle(ints, reals, n, n_out)
    cutoff = prm[PRM_CUTOFF]
    xn = _normalised(x, norm_in, ws)
    diag = prm[PRM_DIAG_ONLY] != 0.0
    kernel = int(prm[PRM_KERNEL])
    for d in range(n_out):
        y, c = _predict_specialised(
            F[d], counts[0, d], off, n, xn, cutoff, diag, kernel, with_conf, ws
        )
        out[0, d] = y * norm_out[d]
        out[1, d] = c * norm_out[d]
    return 0


@njit(cache=True, error_model="numpy")
def predict_many(F, ints, reals, X, with_conf, ws, out):
    """Row-wise :func:`predict` of ``X`` into ``out[t]`` (shape ``(N, 2, n_out)``)."""
    Xu, outu = unowned(X), unowned(out)  # rows without reference counting
    for t in range(X.shape[0]):
        predict(F, ints, reals, Xu[t], with_conf, ws, outu[t])


@njit(cache=True, error_model="numpy")
def max_weights(F_, ints_, reals_, x, ws_, out):
    """Largest activation (10) of each output's RFs at ``x``."""
    n = x.shape[0]
    F, ints, reals, ws = unowned(F_), unowned_int(ints_), unowned(reals_), unowned(ws_)
    off, counts, prm, norm_in, _, _ = unbundle(ints, reals, n, out.shape[0])
    xn = _normalised(x, norm_in, ws)
    diag = prm[PRM_DIAG_ONLY] != 0.0
    kernel = int(prm[PRM_KERNEL])
    q_max = q_limit(prm[PRM_W_GEN])  # only compared with w_gen
    dxs = ws[WS_DX]
    for d in range(out.shape[0]):
        wm = 0.0
        Fd = F[d]
        for k in range(counts[0, d]):
            wm = max(wm, activation(Fd, k, off, n, xn, diag, kernel, q_max, dxs)[0])
        out[d] = wm
