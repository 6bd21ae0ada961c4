"""Model-level numba kernels of prediction: eq. (11) over all outputs and RFs, one query or many.

The kernels take the model's state buffer whole, as those of :mod:`agents.lwpr.kernels` (which
also holds the update), and index raw pointers: the per-RF loop makes no array views and no
reference-counting calls. :func:`max_weights` gives each output's largest activation, which
the prior (Algorithm 1) uses to decide where a new RF is needed.
"""

from __future__ import annotations

import math

from numba import njit

from agents.lwpr.kernels import ERR_SHAPE, ERR_X, all_finite, normalised, parts
from agents.lwpr.ptr import as_int64, data_ptr, ptr_add
from agents.lwpr.rf import (
    BETA,
    BETA0,
    KERNEL_GAUSSIAN,
    MEAN_X,
    N_DATA,
    N_FIELDS,
    N_REG,
    PRM_CUTOFF,
    PRM_DIAG_ONLY,
    PRM_KERNEL,
    PRM_Q_GEN,
    PRM_Q_PREDICT,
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
)
from agents.lwpr.state import HDR_N, HDR_NOUT


@njit(cache=True, error_model="numpy", inline="always")
def _predict_output(F, base, nk, off, n, xn, limits, diag, kernel, with_conf, ws, nn):
    """Prediction (11) of one output (RF rows ``base + k * stride``, ``stride`` the row length
    in ``off``) with its confidence (predictive standard deviation); ``limits`` is the pair
    (``cutoff``, its squared-distance limit) from the parameter vector."""
    xc = ptr_add(ws, WS_XMZ * nn)
    xu = ptr_add(ws, WS_XU * nn)
    s = ptr_add(ws, WS_S * nn)
    dx = ptr_add(ws, WS_DX * nn)
    cutoff, q_max = limits
    sum_w = 0.0
    sum_wy = 0.0
    sum_wyy = 0.0
    sum_conf = 0.0
    otrust, onreg, ond, om = off[TRUST], off[N_REG], off[N_DATA], off[MEAN_X]
    ob0, ob = off[BETA0], off[BETA]
    for k in range(nk):
        r = base + k * off[N_FIELDS]  # read per RF, as in the update's RF loop
        w = activation(F, r, off, n, xn, diag, kernel, q_max, dx)[0]
        if w <= cutoff or F[r + otrust] == 0.0:
            continue
        nr = int(F[r + onreg])
        if F[r + ond + nr - 1] <= 2.0 * n:
            nr -= 1
        for i in range(n):
            xc[i] = xn[i] - F[r + om + i]
        project(F, r, off, n, nr, xc, xu, 0, s)
        yk = F[r + ob0]
        for i in range(nr):
            yk += s[i] * F[r + ob + i]
        if with_conf:
            sig2 = 0.0
            for i in range(nr):
                sig2 += s[i] * s[i] / F[r + off[SSS2] + i]
            sig2 = (
                F[r + off[SUM_ECV2] + nr - 1]
                / (F[r + off[SUM_W] + nr - 1] - F[r + off[SSP]])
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
def _predict_specialised(F, base, nk, off, n, xn, limits, diag, kernel, with_conf, ws, nn):
    """:func:`_predict_output` with the flags of the Gaussian kernel's four cases as constants:
    the compiler then drops their branches from the per-RF loop, which halves its time."""
    g = KERNEL_GAUSSIAN
    if kernel == g:
        if diag:
            if with_conf:
                return _predict_output(F, base, nk, off, n, xn, limits, True, g, True, ws, nn)
            return _predict_output(F, base, nk, off, n, xn, limits, True, g, False, ws, nn)
        if with_conf:
            return _predict_output(F, base, nk, off, n, xn, limits, False, g, True, ws, nn)
        return _predict_output(F, base, nk, off, n, xn, limits, False, g, False, ws, nn)
    return _predict_output(F, base, nk, off, n, xn, limits, diag, kernel, with_conf, ws, nn)


@njit(cache=True, error_model="numpy")
def _predict_row(p, x, with_conf, out):
    """:func:`predict` on pointers: ``out[d]`` the prediction and, ``with_conf``,
    ``out[n_out + d]`` the confidence of output ``d``."""
    _, off, counts, prm, norm_in, norm_out, ws, F, n, n_out, nn, cap, stride = parts(p)
    if not all_finite(x, n):
        return ERR_X
    limits = (prm[PRM_CUTOFF], prm[PRM_Q_PREDICT])
    xn = normalised(x, norm_in, ws, nn, n)
    diag = prm[PRM_DIAG_ONLY] != 0.0
    kernel = int(prm[PRM_KERNEL])
    for d in range(n_out):
        y, c = _predict_specialised(
            F, d * cap * stride, counts[d], off, n, xn, limits, diag, kernel,
            with_conf, ws, nn,
        )  # fmt: skip
        out[d] = y * norm_out[d]
        if with_conf:
            out[n_out + d] = c * norm_out[d]
    return 0


@njit(cache=True, error_model="numpy")
def predict(S, x, out):
    """Prediction of all outputs at ``x`` into ``out[0]`` and, if ``out`` has a second row,
    the confidence into ``out[1]`` (``S``: the model state, :mod:`agents.lwpr.state`; no
    flag argument, which would cost its dispatch); returns ``ERR_X`` if x is not finite,
    ``ERR_SHAPE`` if x or out does not fit the model, else 0."""
    # pointers and shapes first: the arrays are then dead before any branch, so numba keeps
    # no reference on them
    p, xp, op = data_ptr(S), data_ptr(x), data_ptr(out)
    n_x, rows, cols = x.shape[0], out.shape[0], out.shape[1]
    h = as_int64(p)
    if n_x != h[HDR_N] or cols != h[HDR_NOUT] or not 1 <= rows <= 2:
        return ERR_SHAPE
    return _predict_row(p, xp, rows == 2, op)


@njit(cache=True, error_model="numpy")
def predict_many(S, X, with_conf, out):
    """Row-wise :func:`predict` of ``X`` into ``out[t]`` (shape ``(N, 2, n_out)``); returns
    ``ERR_SHAPE`` if the shapes do not fit the model, else 0."""
    p = data_ptr(S)
    h = as_int64(p)
    n, n_out = h[HDR_N], h[HDR_NOUT]
    if X.shape[1] != n or out.shape != (X.shape[0], 2, n_out):
        return ERR_SHAPE
    xp, op = data_ptr(X), data_ptr(out)
    for t in range(X.shape[0]):
        _predict_row(p, ptr_add(xp, t * n), with_conf, ptr_add(op, t * 2 * n_out))
    return 0


@njit(cache=True, error_model="numpy")
def max_weights(S, x_, out_):
    """Largest activation (10) of each output's RFs at ``x`` into ``out``; ``ERR_SHAPE`` if
    x or out does not fit the model, else 0."""
    p = data_ptr(S)
    _, off, counts, prm, norm_in, _, ws, F, n, n_out, nn, cap, stride = parts(p)
    if x_.shape[0] != n or out_.shape[0] != n_out:
        return ERR_SHAPE
    x, out = data_ptr(x_), data_ptr(out_)
    xn = normalised(x, norm_in, ws, nn, n)
    diag = prm[PRM_DIAG_ONLY] != 0.0
    kernel = int(prm[PRM_KERNEL])
    q_max = prm[PRM_Q_GEN]  # only compared with w_gen
    dxs = ptr_add(ws, WS_DX * nn)
    for d in range(n_out):
        wm = 0.0
        for k in range(counts[d]):
            r = (d * cap + k) * stride
            wm = max(wm, activation(F, r, off, n, xn, diag, kernel, q_max, dxs)[0])
        out[d] = wm
    return 0
