"""Model-level numba kernels of the update: one training point over all outputs and RFs.

The kernels take the model's state buffer whole (:mod:`agents.lwpr.state`), read its data
pointer once (:mod:`agents.lwpr.ptr`) and find every part from the header: the per-RF code
indexes raw pointers with computed non-negative offsets, so it makes no array views, no
reference-counting calls and no wrap-around checks. An entry point checks the shapes of its
arguments against the header before touching memory (the model checks the types, so that
numba compiles no other signature).
"""

from __future__ import annotations

import math

from numba import njit

from agents.lwpr.metric import update_distance_metric
from agents.lwpr.ptr import as_int64, data_ptr, ptr_add
from agents.lwpr.rf import (
    ALPHA,
    BETA0,
    KERNEL_GAUSSIAN,
    LAMBDA,
    N_DATA,
    N_FIELDS,
    N_PRM,
    N_REG,
    N_WS,
    PRM_DIAG_ONLY,
    PRM_FINAL_LAMBDA,
    PRM_KERNEL,
    PRM_MAX_RFS,
    PRM_META,
    PRM_PRUNE_LARGER,
    PRM_Q_UPDATE,
    PRM_TAU_LAMBDA,
    PRM_UPDATE_D,
    PRM_W_GEN,
    PRM_W_PRUNE,
    TRUST,
    UPDATE_CUTOFF,
    WS_DDJ2DMDM,
    WS_DDWDMDM,
    WS_DJ2DM,
    WS_DWDM,
    WS_DX,
    WS_ECV,
    WS_PS,
    WS_PSE,
    WS_XMZ,
    WS_XN,
    WS_XRES,
    WS_XU,
    D,
    M,
    W,
    activation,
    check_add_projection,
    init_rf,
    update_means,
    update_regression,
)
from agents.lwpr.state import (
    HDR_CAP,
    HDR_COUNTS,
    HDR_F,
    HDR_N,
    HDR_NN,
    HDR_NOUT,
    HDR_OFF,
    HDR_REALS,
    HDR_STRIDE,
    HDR_WS,
)

ERR_X = -1
ERR_Y = -2
ERR_SHAPE = -3  # an argument's shape does not match the model
#: Largest magnitude of an input or target, raw and normalised, that an update accepts: a cheap
#: check on the inputs instead of a check of the whole state after the update. The statistics
#: hold powers of the inputs (squared errors, the metric's gradient steps); thousands of
#: outliers at this limit, with meta learning and a full metric, left every number of the
#: state below 1e81 (measured), far from float overflow (~1.8e308), while 1e160 or 1e300
#: overflow at once.
INPUT_LIMIT = 1e20


@njit(cache=True, error_model="numpy")
def all_finite(v, n):
    """True if none of the ``n`` entries at pointer ``v`` is NaN or infinite."""
    for i in range(n):  # noqa: SIM110
        if not math.isfinite(v[i]):
            return False
    return True


@njit(cache=True, error_model="numpy")
def in_range(v, norm, n):
    """True if every ``|v_i|`` and ``|v_i / norm_i|`` (``n`` entries at pointers ``v``,
    ``norm``) is at most :data:`INPUT_LIMIT` (False for NaN)."""
    for i in range(n):  # noqa: SIM110
        if not (abs(v[i]) <= INPUT_LIMIT and abs(v[i] / norm[i]) <= INPUT_LIMIT):
            return False
    return True


@njit(cache=True, error_model="numpy", inline="always")
def parts(p):
    """Pointers to the parts of the state at ``p`` and its dimensions: ``h`` (header),
    ``off``, ``counts``, ``prm``, ``norm_in``, ``norm_out``, ``ws``, ``F``, then ``n``,
    ``n_out``, ``nn`` (``n * n``), capacity and stride."""
    h = as_int64(p)
    n = h[HDR_N]
    n_out = h[HDR_NOUT]
    prm = ptr_add(p, h[HDR_REALS])
    norm_in = ptr_add(prm, N_PRM)
    return (
        h,
        ptr_add(h, HDR_OFF),
        ptr_add(h, HDR_COUNTS),
        prm,
        norm_in,
        ptr_add(norm_in, n),
        ptr_add(p, h[HDR_WS]),
        ptr_add(p, h[HDR_F]),
        n,
        n_out,
        h[HDR_NN],
        h[HDR_CAP],
        h[HDR_STRIDE],
    )


@njit(cache=True, error_model="numpy", inline="always")
def initial_metric(ws, nn):
    """Pointer to the workspace's three rows of the initial metric (after its ``N_WS``
    scratch rows): D, its factor M and the learning rates of a new RF."""
    return ptr_add(ws, N_WS * nn)


@njit(cache=True, error_model="numpy", inline="always")
def normalised(x, norm_in, ws, nn, n):
    """``x / norm_in`` into the workspace row ``WS_XN``; returns its pointer."""
    xn = ptr_add(ws, WS_XN * nn)
    for i in range(n):
        xn[i] = x[i] / norm_in[i]
    return xn


@njit(cache=True, error_model="numpy", inline="always")
def _update_output(F, base, nk, off, n, xn, yn, prm, ws, nn, diag, kernel, upd_d, meta):
    """Update all RFs of one output (rows ``base + k * stride``, ``stride`` the row length in
    ``off``); returns (prediction, w_max, ind_max, w_sec, ind_sec).

    ``diag``, ``kernel``, ``upd_d`` and ``meta`` are the model's flags, passed as constants by
    :func:`_update_specialised`."""
    tau = prm[PRM_TAU_LAMBDA]
    fin = prm[PRM_FINAL_LAMBDA]
    # lighter RFs are neither updated nor candidates for templates or pruning
    q_max = prm[PRM_Q_UPDATE]
    w_max = 0.0
    w_sec = 0.0
    ind_max = -1
    ind_sec = -1
    yp = 0.0
    sum_w = 0.0
    xmz, xres, ecv, xu = (
        ptr_add(ws, WS_XMZ * nn), ptr_add(ws, WS_XRES * nn), ptr_add(ws, WS_ECV * nn),
        ptr_add(ws, WS_XU * nn),
    )  # fmt: skip
    dx = ptr_add(ws, WS_DX * nn)
    scratch = (
        dx, ptr_add(ws, WS_PS * nn), ptr_add(ws, WS_PSE * nn), ptr_add(ws, WS_DWDM * nn),
        ptr_add(ws, WS_DJ2DM * nn), ptr_add(ws, WS_DDWDMDM * nn), ptr_add(ws, WS_DDJ2DMDM * nn),
    )  # fmt: skip
    ow, otrust, ond, olam, onreg = off[W], off[TRUST], off[N_DATA], off[LAMBDA], off[N_REG]
    for k in range(nk):
        # the row length read again per RF, after the stores to F: the compiler then keeps
        # no pointer per field of the next row across iterations (spilled registers)
        r = base + k * off[N_FIELDS]
        w, dwdq, ddwdqdq = activation(F, r, off, n, xn, diag, kernel, q_max, dx)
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
            F[r + ow] = 0.0
            continue
        F[r + ow] = w
        ymz = update_means(F, r, off, n, xn, yn, w, xmz)
        yp_k, e_cv, e = update_regression(F, r, off, n, xmz, ymz, w, xres, ecv, xu)
        if F[r + otrust] != 0.0:
            yp += w * yp_k
            sum_w += w
        if upd_d:
            update_distance_metric(
                F, r, off, n, w, dwdq, ddwdqdq, e_cv, e, prm, scratch, diag, meta
            )
        check_add_projection(F, r, off, n, prm)
        for i in range(int(F[r + onreg])):
            lam = F[r + olam + i]
            F[r + ond + i] = F[r + ond + i] * lam + 1.0
            F[r + olam + i] = tau * lam + fin * (1.0 - tau)
    if sum_w > 0.0:
        yp /= sum_w
    return yp, w_max, ind_max, w_sec, ind_sec


@njit(cache=True, error_model="numpy")
def _trace_d(F, r, off, n, diag):
    t = 0.0
    for i in range(n):
        t += F[r + off[D] + (i if diag else i * n + i)]
    return t


@njit(cache=True, error_model="numpy")
def _update_specialised(F, base, nk, off, n, xn, yn, prm, ws, nn):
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
                return _update_output(F, base, nk, off, n, xn, yn, prm, ws, nn, True, g, True, True)
            return _update_output(F, base, nk, off, n, xn, yn, prm, ws, nn, True, g, True, False)
        if meta:
            return _update_output(F, base, nk, off, n, xn, yn, prm, ws, nn, False, g, True, True)
        return _update_output(F, base, nk, off, n, xn, yn, prm, ws, nn, False, g, True, False)
    return _update_output(F, base, nk, off, n, xn, yn, prm, ws, nn, diag, kernel, upd_d, meta)


@njit(cache=True, error_model="numpy")
def _update_row(p, x, y, yp_out):
    """:func:`update` on pointers: the state at ``p``, the point at ``x``, ``y``, the
    predictions into ``yp_out``."""
    _, off, counts, prm, norm_in, norm_out, ws, F, n, n_out, nn, cap, stride = parts(p)
    if not in_range(x, norm_in, n):
        return ERR_X
    if not in_range(y, norm_out, n_out):
        return ERR_Y
    stats = ptr_add(norm_out, n_out)
    metric = initial_metric(ws, nn)
    # model statistics of the raw inputs
    nd = stats[0]
    inv = 1.0 / (nd + 1.0)
    for i in range(n):
        mx = (stats[1 + i] * nd + x[i]) * inv
        stats[1 + i] = mx
        d = x[i] - mx
        stats[1 + n + i] = (stats[1 + n + i] * nd + d * d) * inv
    stats[0] = nd + 1.0
    xn = normalised(x, norm_in, ws, nn, n)
    w_gen = prm[PRM_W_GEN]
    max_rfs = prm[PRM_MAX_RFS]
    most = 0
    diag = prm[PRM_DIAG_ONLY] != 0.0
    msize = n if diag else n * n
    for d in range(n_out):
        yn = y[d] / norm_out[d]
        nk = counts[d]
        base = d * cap * stride
        yp, w_max, ind_max, w_sec, ind_sec = _update_specialised(
            F, base, nk, off, n, xn, yn, prm, ws, nn
        )
        yp_out[d] = yp * norm_out[d]
        if w_max <= w_gen:
            if max_rfs < 0.0 or nk < max_rfs:
                rm = base + ind_max * stride
                new = base + nk * stride
                if w_max > 0.1 * w_gen and F[rm + off[TRUST]] != 0.0:
                    # the new RF inherits the closest RF's metric and learning rates
                    inherited = ptr_add(ws, WS_DWDM * nn)
                    for i in range(msize):
                        inherited[i] = F[rm + off[D] + i]
                        inherited[nn + i] = F[rm + off[M] + i]
                        inherited[2 * nn + i] = F[rm + off[ALPHA] + i]
                    b0 = F[rm + off[BETA0]]
                    nreg = int(F[rm + off[N_REG]])
                    init_rf(F, new, off, n, xn, b0, nreg, inherited, nn, prm)
                else:
                    init_rf(F, new, off, n, xn, yn, 2 if n > 1 else 1, metric, nn, prm)
                counts[d] = nk + 1
        elif w_sec > prm[PRM_W_PRUNE]:
            # paper (Section 3): of two overlapping RFs the one with the smaller receptive
            # field, i.e. the larger trace(D), is pruned; the reference C code the other one
            tr_max = _trace_d(F, base + ind_max * stride, off, n, diag)
            tr_sec = _trace_d(F, base + ind_sec * stride, off, n, diag)
            if prm[PRM_PRUNE_LARGER] != 0.0:
                prune = ind_max if tr_max < tr_sec else ind_sec
            else:
                prune = ind_max if tr_max > tr_sec else ind_sec
            last = nk - 1
            if prune < last:
                rp = base + prune * stride
                rl = base + last * stride
                for i in range(stride):
                    F[rp + i] = F[rl + i]
            counts[d] = nk - 1
            counts[n_out + d] += 1
        most = max(most, counts[d])
    return most


@njit(cache=True, error_model="numpy")
def update(S, x, y, yp_out):
    """One training point (x, y) for all outputs: RF updates, creation and pruning.

    ``S`` is the model state (:mod:`agents.lwpr.state`). Returns ``ERR_SHAPE`` if x, y or
    ``yp_out`` has the wrong length, and checks x and y before changing anything: returns
    ``ERR_X``/``ERR_Y`` if one is not finite or beyond :data:`INPUT_LIMIT` (raw or
    normalised). Otherwise returns the largest number of RFs of any output afterwards. The
    caller guarantees room for one more RF per output.
    """
    p = data_ptr(S)
    h = as_int64(p)
    n_out = h[HDR_NOUT]
    if x.shape[0] != h[HDR_N] or y.shape[0] != n_out or yp_out.shape[0] != n_out:
        return ERR_SHAPE
    return _update_row(p, data_ptr(x), data_ptr(y), data_ptr(yp_out))


@njit(cache=True, error_model="numpy")
def first_refused(S, A, outputs):
    """Index of the first row of ``A`` (inputs ``(N, n_in)``, or targets ``(N, n_out)`` if
    ``outputs``) that :func:`update` refuses (see :data:`INPUT_LIMIT`), ``N`` if none;
    ``ERR_SHAPE`` if ``A`` does not fit the model."""
    # pointers and shapes first: the arrays are then dead before any branch, so numba keeps
    # no reference on them
    p, a, rows, cols = data_ptr(S), data_ptr(A), A.shape[0], A.shape[1]
    _, _, _, _, norm_in, norm_out, _, _, n, n_out, _, _, _ = parts(p)
    width = n_out if outputs else n
    norm = norm_out if outputs else norm_in
    if cols != width:
        return ERR_SHAPE
    for t in range(rows):
        if not in_range(ptr_add(a, t * width), norm, width):
            return t
    return rows


@njit(cache=True, error_model="numpy")
def update_many(S, X, Y, YP, start):
    """:func:`update` of rows ``start, start + 1, ...`` of ``X``, ``Y`` in order, predictions
    into ``YP``. Stops after the first row that leaves an output without a spare RF slot (or
    is refused, which the caller has ruled out) and returns the index of the next row;
    ``ERR_SHAPE`` if the shapes do not match the model."""
    p = data_ptr(S)
    h = as_int64(p)
    n, n_out, cap = h[HDR_N], h[HDR_NOUT], h[HDR_CAP]
    rows = X.shape[0]
    if X.shape[1] != n or Y.shape != (rows, n_out) or YP.shape != (rows, n_out) or start < 0:
        return ERR_SHAPE
    xp, yp, ypp = data_ptr(X), data_ptr(Y), data_ptr(YP)
    for t in range(start, rows):
        r = _update_row(p, ptr_add(xp, t * n), ptr_add(yp, t * n_out), ptr_add(ypp, t * n_out))
        if r < 0 or r >= cap:
            return t + 1
    return rows
