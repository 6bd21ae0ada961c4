"""Model-level numba kernels: one update or prediction over all outputs and RFs.

State arrays (owned by :class:`agents.lwpr.model.LWPR`), bundled so that a call passes few
arguments (numba's dispatch cost grows with their number). The entry points (:func:`update`,
:func:`predict`, :func:`max_weights`) first re-wrap them with :func:`unowned`, so that the
per-RF code makes no reference-counting traffic:

- ``F``: ``(n_out, capacity, stride)`` packed RF rows (:mod:`agents.lwpr.layout`);
- ``ints`` (int64): the field offsets of a row (``N_OFF`` entries), then ``counts``, the
  number of RFs and the number of pruned RFs per output (``2 n_out``);
- ``reals`` (float64): the numeric parameters ``prm`` (slots ``PRM_*`` of
  :mod:`agents.lwpr.rf`), ``norm_in``, ``norm_out`` and ``stats`` (number of updates, mean
  and variance of the raw inputs, ``1 + 2 n_in``);
- ``ws``: the workspace rows of :func:`agents.lwpr.rf.workspace`, then three rows ``metric``:
  the initial D, its factor M and the initial learning rates, flattened (diagonals for
  ``diag_only``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import carray, njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from agents.lwpr.layout import FIELDS
from agents.lwpr.metric import update_distance_metric
from agents.lwpr.rf import (
    ALPHA,
    BETA,
    BETA0,
    KERNEL_GAUSSIAN,
    LAMBDA,
    MEAN_X,
    N_DATA,
    N_PRM,
    N_REG,
    N_WS,
    PRM_DIAG_ONLY,
    PRM_FINAL_LAMBDA,
    PRM_KERNEL,
    PRM_MAX_RFS,
    PRM_META,
    PRM_PRUNE_LARGER,
    PRM_TAU_LAMBDA,
    PRM_UPDATE_D,
    PRM_W_GEN,
    PRM_W_PRUNE,
    SSS2,
    SSX,
    SSY,
    SUM_W,
    SXY,
    TRUST,
    VAR_X,
    WS_DDJ2DMDM,
    WS_DDWDMDM,
    WS_DJ2DM,
    WS_DWDM,
    WS_DX,
    WS_ECV,
    WS_PS,
    WS_PSE,
    WS_S,
    WS_XMZ,
    WS_XN,
    WS_XRES,
    WS_XU,
    WS_YRES,
    WS_YTARGET,
    D,
    M,
    P,
    U,
    W,
    activation,
    check_add_projection,
    init_rf,
    q_limit,
    update_means,
    update_regression,
)

ERR_X = -1
ERR_Y = -2
N_OFF = len(FIELDS) + 1
#: Largest magnitude of an input or target, raw and normalised, that an update accepts: a cheap
#: check on the inputs instead of a check of the whole state after the update. The statistics
#: hold powers of the inputs (squared errors, the metric's gradient steps); thousands of
#: outliers at this limit, with meta learning and a full metric, left every number of the
#: state below 1e81 (measured), far from float overflow (~1.8e308), while 1e160 or 1e300
#: overflow at once.
INPUT_LIMIT = 1e20


@intrinsic
def _void_pointer(typingctx, address):
    """The integer ``address`` as a ``void *`` (for :func:`unowned`)."""

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], cgutils.voidptr_t)

    return types.voidptr(address), codegen


@njit(cache=True, error_model="numpy", inline="always")
def unowned(a):
    """``a`` (float64) as an array without a memory-manager record: numba then has no
    reference count to update for it or its views (each update is an atomic operation, and
    the per-RF functions would make dozens). The caller keeps ``a`` alive during the call."""
    return carray(_void_pointer(a.ctypes.data), a.shape, np.float64)


@njit(cache=True, error_model="numpy", inline="always")
def unowned_int(a):
    """:func:`unowned` of an int64 array."""
    return carray(_void_pointer(a.ctypes.data), a.shape, np.int64)


@njit(cache=True, error_model="numpy", inline="always")
def unbundle(ints, reals, n, n_out):
    """Views ``off, counts, prm, norm_in, norm_out, stats`` of the bundled state."""
    off = ints[:N_OFF]
    counts = ints[N_OFF : N_OFF + 2 * n_out].reshape((2, n_out))
    prm = reals[:N_PRM]
    norm_in = reals[N_PRM : N_PRM + n]
    norm_out = reals[N_PRM + n : N_PRM + n + n_out]
    stats = reals[N_PRM + n + n_out : N_PRM + n + n_out + 1 + 2 * n]
    return off, counts, prm, norm_in, norm_out, stats


UPDATE_CUTOFF = 0.001  # an RF is updated only where its weight exceeds this


@njit(cache=True, error_model="numpy")
def all_finite(v):
    """True if no entry of the vector is NaN or infinite (a loop: numba has no all(genexpr))."""
    for i in range(v.shape[0]):  # noqa: SIM110
        if not math.isfinite(v[i]):
            return False
    return True


@njit(cache=True, error_model="numpy")
def in_range(v, norm):
    """True if every ``|v_i|`` and ``|v_i / norm_i|`` is at most :data:`INPUT_LIMIT` (False
    for NaN)."""
    for i in range(v.shape[0]):
        if not (abs(v[i]) <= INPUT_LIMIT and abs(v[i] / norm[i]) <= INPUT_LIMIT):
            return False
    return True


@njit(cache=True, error_model="numpy")
def _normalised(x, norm_in, ws):
    """``x / norm_in`` in the workspace."""
    xn = ws[WS_XN]
    for i in range(x.shape[0]):
        xn[i] = x[i] / norm_in[i]
    return xn


@njit(cache=True, error_model="numpy", inline="always")
def _update_output(Fd, nk, off, n, xn, yn, prm, ws, diag, kernel, upd_d, meta):
    """Update all RFs of one output; returns (prediction, w_max, ind_max, w_sec, ind_sec).

    ``diag``, ``kernel``, ``upd_d`` and ``meta`` are the model's flags, passed as constants by
    :func:`_update_specialised`."""
    tau = prm[PRM_TAU_LAMBDA]
    fin = prm[PRM_FINAL_LAMBDA]
    # lighter RFs are neither updated nor candidates for templates or pruning
    q_max = q_limit(min(UPDATE_CUTOFF, 0.1 * prm[PRM_W_GEN]))
    w_max = 0.0
    w_sec = 0.0
    ind_max = -1
    ind_sec = -1
    yp = 0.0
    sum_w = 0.0
    # workspace rows, made once: a view per RF would cost reference counting per RF
    xmz = ws[WS_XMZ]
    xres, yres, ecv, ytarget, xu, s = (
        ws[WS_XRES], ws[WS_YRES], ws[WS_ECV], ws[WS_YTARGET], ws[WS_XU], ws[WS_S]
    )  # fmt: skip
    scratch = (
        ws[WS_DX], ws[WS_PS], ws[WS_PSE], ws[WS_DWDM], ws[WS_DJ2DM], ws[WS_DDWDMDM],
        ws[WS_DDJ2DMDM],
    )  # fmt: skip
    for k in range(nk):
        w, dwdq, ddwdqdq = activation(Fd, k, off, n, xn, diag, kernel, q_max, ytarget)
        if w > w_sec:
            if w > w_max:
                ind_sec = ind_max
                w_sec = w_max
                ind_max = k
                w_max = w
            else:
                ind_sec = k
                w_sec = w
        if w <= UPDATE_CUTOFF:
            Fd[k, off[W]] = 0.0
            continue
        Fd[k, off[W]] = w
        ymz = update_means(Fd, k, off, n, xn, yn, w, xmz)
        yp_k, e_cv, e = update_regression(
            Fd, k, off, n, xmz, ymz, w, xres, yres, ecv, ytarget, xu, s
        )
        if Fd[k, off[TRUST]] != 0.0:
            yp += w * yp_k
            sum_w += w
        if upd_d:
            update_distance_metric(
                Fd, k, off, n, w, dwdq, ddwdqdq, e_cv, e, xn, prm, scratch, diag, meta
            )
        check_add_projection(Fd, k, off, n, prm)
        ond = off[N_DATA]
        olam = off[LAMBDA]
        for i in range(int(Fd[k, off[N_REG]])):
            lam = Fd[k, olam + i]
            Fd[k, ond + i] = Fd[k, ond + i] * lam + 1.0
            Fd[k, olam + i] = tau * lam + fin * (1.0 - tau)
    if sum_w > 0.0:
        yp /= sum_w
    return yp, w_max, ind_max, w_sec, ind_sec


@njit(cache=True, error_model="numpy")
def _trace_d(Fd, k, off, n, diag):
    t = 0.0
    for i in range(n):
        t += Fd[k, off[D] + (i if diag else i * n + i)]
    return t


@njit(cache=True, error_model="numpy")
def _update_specialised(Fd, nk, off, n, xn, yn, prm, ws):
    """:func:`_update_output` with the model's flags as constants for the Gaussian kernel's
    cases, so the compiler drops their branches from the per-RF work (as for prediction)."""
    diag = prm[PRM_DIAG_ONLY] != 0.0
    kernel = int(prm[PRM_KERNEL])
    upd_d = prm[PRM_UPDATE_D] != 0.0
    meta = prm[PRM_META] != 0.0
    g = KERNEL_GAUSSIAN
    if kernel == g and upd_d:
        if diag:
            if meta:
                return _update_output(Fd, nk, off, n, xn, yn, prm, ws, True, g, True, True)
            return _update_output(Fd, nk, off, n, xn, yn, prm, ws, True, g, True, False)
        if meta:
            return _update_output(Fd, nk, off, n, xn, yn, prm, ws, False, g, True, True)
        return _update_output(Fd, nk, off, n, xn, yn, prm, ws, False, g, True, False)
    return _update_output(Fd, nk, off, n, xn, yn, prm, ws, diag, kernel, upd_d, meta)


@njit(cache=True, error_model="numpy")
def update(F_, ints_, reals_, x, y, ws_, yp_out):
    """One training point (x, y) for all outputs: RF updates, creation and pruning.

    Checks x and y before changing anything and returns ``ERR_X``/``ERR_Y`` if one is not
    finite or beyond :data:`INPUT_LIMIT` (raw or normalised). Otherwise returns the largest
    number of RFs of any output afterwards. The caller guarantees room for one more RF per
    output.
    """
    n = x.shape[0]
    F, ints, reals, ws = unowned(F_), unowned_int(ints_), unowned(reals_), unowned(ws_)
    off, counts, prm, norm_in, norm_out, stats = unbundle(ints, reals, n, y.shape[0])
    if not in_range(x, norm_in):
        return ERR_X
    if not in_range(y, norm_out):
        return ERR_Y
    metric = ws[N_WS : N_WS + 3]
    # model statistics of the raw inputs
    nd = stats[0]
    inv = 1.0 / (nd + 1.0)
    for i in range(n):
        mx = (stats[1 + i] * nd + x[i]) * inv
        stats[1 + i] = mx
        d = x[i] - mx
        stats[1 + n + i] = (stats[1 + n + i] * nd + d * d) * inv
    stats[0] = nd + 1.0
    xn = _normalised(x, norm_in, ws)
    w_gen = prm[PRM_W_GEN]
    max_rfs = prm[PRM_MAX_RFS]
    most = 0
    msize = n if prm[PRM_DIAG_ONLY] != 0.0 else n * n
    for d in range(y.shape[0]):
        yn = y[d] / norm_out[d]
        nk = counts[0, d]
        yp, w_max, ind_max, w_sec, ind_sec = _update_specialised(F[d], nk, off, n, xn, yn, prm, ws)
        yp_out[d] = yp * norm_out[d]
        if w_max <= w_gen:
            if max_rfs < 0.0 or nk < max_rfs:
                Fd = F[d]
                if w_max > 0.1 * w_gen and Fd[ind_max, off[TRUST]] != 0.0:
                    # the new RF inherits the closest RF's metric and learning rates
                    inherited = ws[WS_DWDM : WS_DWDM + 3]
                    for i in range(msize):
                        inherited[0, i] = Fd[ind_max, off[D] + i]
                        inherited[1, i] = Fd[ind_max, off[M] + i]
                        inherited[2, i] = Fd[ind_max, off[ALPHA] + i]
                    init_rf(
                        Fd,
                        nk,
                        off,
                        n,
                        xn,
                        Fd[ind_max, off[BETA0]],
                        int(Fd[ind_max, off[N_REG]]),
                        inherited,
                        prm,
                    )
                else:
                    init_rf(Fd, nk, off, n, xn, yn, 2 if n > 1 else 1, metric, prm)
                counts[0, d] = nk + 1
        elif w_sec > prm[PRM_W_PRUNE]:
            # paper (Section 3): of two overlapping RFs the one with the smaller receptive
            # field, i.e. the larger trace(D), is pruned; the reference C code the other one
            diag = prm[PRM_DIAG_ONLY] != 0.0
            tr_max = _trace_d(F[d], ind_max, off, n, diag)
            tr_sec = _trace_d(F[d], ind_sec, off, n, diag)
            if prm[PRM_PRUNE_LARGER] != 0.0:
                prune = ind_max if tr_max < tr_sec else ind_sec
            else:
                prune = ind_max if tr_max > tr_sec else ind_sec
            last = nk - 1
            if prune < last:
                F[d, prune, :] = F[d, last, :]
            counts[0, d] = nk - 1
            counts[1, d] += 1
        most = max(most, counts[0, d])
    return most


@njit(cache=True, error_model="numpy")
def update_many(F, ints, reals, X, Y, ws, YP, start):
    """:func:`update` of rows ``start, start + 1, ...`` of ``X``, ``Y`` in order, predictions
    into ``YP``. Stops after the first row that leaves an output without a spare RF slot (or
    is refused, which the caller has ruled out) and returns the index of the next row."""
    cap = F.shape[1]
    Xu, Yu, YPu = unowned(X), unowned(Y), unowned(YP)  # rows without reference counting
    for t in range(start, X.shape[0]):
        r = update(F, ints, reals, Xu[t], Yu[t], ws, YPu[t])
        if r < 0 or r >= cap:
            return t + 1
    return X.shape[0]


@njit(cache=True, error_model="numpy")
def init_prior_rf(F, k, off, n, xn, beta0, slopes, weight, metric, prm):
    """RF that reproduces the linearised prior ``beta0 + slopes . (x - xn)`` (Algorithm 1).

    Its PLS state has ``n`` projections along the input axes (sign-aligned with the slopes),
    regression coefficients ``|slopes|`` and the sufficient statistics that ``weight``
    pseudo-points spread with the kernel's variance ``1 / D_kk`` along each axis would give.
    With ``weight > 2 n`` it is trustworthy and uses all projections at once; real data then
    refine it like any RF (the pseudo-points are forgotten at the rate lambda).
    """
    init_rf(F, k, off, n, xn, beta0, n, metric, prm)
    diag = prm[PRM_DIAG_ONLY] != 0.0
    for a in range(n):
        sgn = 1.0 if slopes[a] >= 0.0 else -1.0
        aa = a * n + a
        d_aa = F[k, off[D] + (a if diag else aa)]
        ss2 = weight / d_aa
        F[k, off[U] + aa] = sgn
        F[k, off[P] + aa] = sgn
        F[k, off[SSS2] + a] = ss2
        F[k, off[SSY] + a] = abs(slopes[a]) * ss2
        F[k, off[BETA] + a] = abs(slopes[a])
        F[k, off[SSX] + aa] = sgn * ss2
        F[k, off[SXY] + aa] = slopes[a] * ss2
        F[k, off[SUM_W] + a] = weight
        F[k, off[N_DATA] + a] = weight
        F[k, off[MEAN_X] + a] = xn[a]
        F[k, off[VAR_X] + a] = 1.0 / d_aa
    F[k, off[TRUST]] = 1.0
