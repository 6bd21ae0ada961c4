"""Update steps of one receptive field (RF), compiled with numba.

Each function works on one packed RF row (see :mod:`agents.lwpr.layout`) in the normalised
input/output space: ``F`` is the data pointer of the model's RF rows (:mod:`agents.lwpr.ptr`),
``r`` the index of the row's first entry and ``off`` the field offsets, so that field ``X`` of
the RF is ``F[r + off[X] + i]``; vectors (``xn``, scratch) are pointers too. Nothing here makes
an array view, hence no reference counting and no wrap-around checks per RF. The steps, in
the order of the reference library (Klanke, Vijayakumar & Schaal 2008; Vijayakumar, D'Souza
& Schaal 2005, "Incremental online learning in high dimensions"):

1. :func:`activation`: kernel weight (10) and its derivatives in the squared distance.
2. :func:`update_means`: weighted means of x and y (the offset ``beta0``).
3. :func:`update_regression`: incremental PLS with forgetting (univariate regressions along
   the projections), leave-one-out errors.
4. :func:`agents.lwpr.metric.update_distance_metric`: one stochastic gradient step (12) on
   the penalised leave-one-out cost (13), optionally with meta learning of the rates.
5. :func:`check_add_projection`: a further PLS projection once the residual error stops
   falling.
"""

from __future__ import annotations

import math

from numba import njit

from agents.lwpr.layout import FIELD_INDEX, FIELDS
from agents.lwpr.ptr import ptr_add

# Field slots in the offsets array (compile-time constants for numba).
C = FIELD_INDEX["c"]
M = FIELD_INDEX["M"]
D = FIELD_INDEX["D"]
ALPHA = FIELD_INDEX["alpha"]
B = FIELD_INDEX["b"]
HM = FIELD_INDEX["h"]
MEAN_X = FIELD_INDEX["mean_x"]
VAR_X = FIELD_INDEX["var_x"]
U = FIELD_INDEX["U"]
P = FIELD_INDEX["P"]
SXY = FIELD_INDEX["SXresYres"]
SSX = FIELD_INDEX["SSXres"]
SSS2 = FIELD_INDEX["SSs2"]
SSY = FIELD_INDEX["SSYres"]
BETA = FIELD_INDEX["beta"]
H = FIELD_INDEX["H"]
R = FIELD_INDEX["r"]
SUM_W = FIELD_INDEX["sum_w"]
SUM_ECV2 = FIELD_INDEX["sum_e_cv2"]
N_DATA = FIELD_INDEX["n_data"]
LAMBDA = FIELD_INDEX["lambda"]
S = FIELD_INDEX["s"]
BETA0 = FIELD_INDEX["beta0"]
SUM_E2 = FIELD_INDEX["sum_e2"]
SSP = FIELD_INDEX["SSp"]
W = FIELD_INDEX["w"]
TRUST = FIELD_INDEX["trustworthy"]
N_REG = FIELD_INDEX["n_reg"]
N_FIELDS = len(FIELDS)  # slot of the row length (stride) in the offsets

# Slots of the numeric parameter vector built by LWPRParams.
PRM_W_GEN = 0
PRM_W_PRUNE = 1
PRM_PENALTY = 2
PRM_META_RATE = 3
PRM_INIT_LAMBDA = 4
PRM_FINAL_LAMBDA = 5
PRM_TAU_LAMBDA = 6
PRM_INIT_S2 = 7
PRM_ADD_THRESHOLD = 8
PRM_DIAG_ONLY = 9
PRM_META = 10
PRM_UPDATE_D = 11
PRM_KERNEL = 12
PRM_MAX_RFS = 13
PRM_PRUNE_LARGER = 14
PRM_CUTOFF = 15
# squared distances beyond which an RF's weight is not needed (see q_limit): by an update
# (below min(UPDATE_CUTOFF, 0.1 w_gen)), a prediction (below cutoff) and the prior's test
# (below w_gen); computed once with the parameters instead of a logarithm per call
PRM_Q_UPDATE = 16
PRM_Q_PREDICT = 17
PRM_Q_GEN = 18
N_PRM = 19

UPDATE_CUTOFF = 0.001  # an RF is updated only where its weight exceeds this

KERNEL_GAUSSIAN = 0
KERNEL_BISQUARE = 1

# Rows of the workspace (scratch vectors of length n * n, :mod:`agents.lwpr.state`).
WS_XN, WS_XMZ, WS_XRES, WS_ECV, WS_XU = 0, 1, 2, 3, 4
WS_DWDM, WS_DJ2DM, WS_DDWDMDM, WS_DDJ2DMDM, WS_DX, WS_PS, WS_PSE, WS_S = range(5, 13)
N_WS = 13


@njit(cache=True, error_model="numpy", inline="always")
def _rows_times_dx(F, r0, n, oc, xn, dxs, first, four):
    """Four (``four``) or two rows of ``D dx`` starting at row ``r0`` of D (independent sums,
    each in the order of j); if ``first``, ``dx = xn - c`` (c at ``oc``) is computed into
    ``dxs`` on the way."""
    a0 = 0.0
    a1 = 0.0
    a2 = 0.0
    a3 = 0.0
    for j in range(n):
        if first:
            dxs[j] = xn[j] - F[oc + j]
        dj = dxs[j]
        a0 += F[r0 + j] * dj
        a1 += F[r0 + n + j] * dj
        if four:
            a2 += F[r0 + 2 * n + j] * dj
            a3 += F[r0 + 3 * n + j] * dj
    return a0, a1, a2, a3


@njit(cache=True, error_model="numpy", inline="always")
def activation(F, r, off, n, xn, diag, kernel, q_max, dxs):
    """Kernel weight (10) ``w`` of ``xn`` and ``dw/dq``, ``d2w/dq2`` in ``q = dx' D dx``.

    Weights the caller would discard anyway (``q > q_max``, see :func:`q_limit`) are returned
    as exact zeros without evaluating the exponential. ``dxs`` (length ``n``) receives
    ``dx = xn - c``, computed once per RF (the metric step reuses it)."""
    oc = r + off[C]
    od = r + off[D]
    q = 0.0
    if diag:
        for i in range(n):
            d = xn[i] - F[oc + i]
            dxs[i] = d
            q += d * d * F[od + i]
    else:
        # rows of D four, two or one at a time: independent sums, each in the order of j (as
        # one row at a time); the first pass over the inputs also computes dx
        i = 0
        while i + 4 <= n:
            a0, a1, a2, a3 = _rows_times_dx(F, od + i * n, n, oc, xn, dxs, i == 0, True)
            q += dxs[i] * a0
            q += dxs[i + 1] * a1
            q += dxs[i + 2] * a2
            q += dxs[i + 3] * a3
            i += 4
        if i + 2 <= n:
            a0, a1, _, _ = _rows_times_dx(F, od + i * n, n, oc, xn, dxs, i == 0, False)
            q += dxs[i] * a0
            q += dxs[i + 1] * a1
            i += 2
        if i < n:
            acc = 0.0
            for j in range(n):
                if i == 0:
                    dxs[j] = xn[j] - F[oc + j]
                acc += F[od + i * n + j] * dxs[j]
            q += dxs[i] * acc
    if q > q_max:
        return 0.0, 0.0, 0.0
    if kernel == KERNEL_GAUSSIAN:
        w = math.exp(-0.5 * q)
        return w, -0.5 * w, 0.25 * w
    u = 1.0 - 0.25 * q
    if u < 0.0:
        return 0.0, 0.0, 0.0
    return u * u, -0.5 * u, 0.125


def q_limit(w_min: float) -> float:
    """Squared distance beyond which the Gaussian weight is below ``w_min`` (with a margin)."""
    return -2.0 * math.log(w_min) + 1e-6


@njit(cache=True, error_model="numpy")
def update_means(F, r, off, n, xn, yn, w, xmz):
    """Forgetful weighted means of x (and variance) and y; writes ``x - mean`` into ``xmz``.

    Returns ``y - beta0``.
    """
    swl = F[r + off[SUM_W]] * F[r + off[LAMBDA]]
    inv = 1.0 / (swl + w)
    om = off[MEAN_X]
    ov = off[VAR_X]
    for i in range(n):
        mx = (swl * F[r + om + i] + w * xn[i]) * inv
        F[r + om + i] = mx
        d = xn[i] - mx
        xmz[i] = d
        F[r + ov + i] = (swl * F[r + ov + i] + w * d * d) * inv
    b0 = (swl * F[r + off[BETA0]] + w * yn) * inv
    F[r + off[BETA0]] = b0
    return yn - b0


@njit(cache=True, error_model="numpy", inline="always")
def project(F, r, off, n, nreg, x, res, step, s):
    """PLS projections ``s`` (length ``nreg``) of the centred input ``x``; the residual input
    of projection ``j`` goes to ``res + j * step`` (``step`` 0: one scratch vector).

    A residual and the next projection are computed in one pass over the inputs (each sum
    in the order of the inputs, as in two passes)."""
    ou = r + off[U]
    op = r + off[P]
    sj = 0.0
    for i in range(n):
        v = x[i]
        res[i] = v
        sj += F[ou + i] * v
    for j in range(nreg):
        s[j] = sj
        if j + 1 < nreg:
            src = j * step
            sn = 0.0
            for i in range(n):
                v = res[src + i] - F[op + j * n + i] * sj
                res[src + step + i] = v
                sn += F[ou + (j + 1) * n + i] * v
            sj = sn


@njit(cache=True, error_model="numpy")
def update_regression(F, r, off, n, x, y, w, xres, e_cv, xu):
    """One incremental PLS step with forgetting on the centred point (``x``, ``y``);
    ``xres`` (``n * n``), ``e_cv`` and ``xu`` (``n``) are scratch.

    Returns the RF's prediction after the step (offset included), the leave-one-out error
    of the projections in use and the training error.
    """
    nreg = int(F[r + off[N_REG]])
    ou, op, osxy, ossx = off[U], off[P], off[SXY], off[SSX]
    oss2, ossy, obeta, olam = off[SSS2], off[SSY], off[BETA], off[LAMBDA]
    osw, os_, ond, oecv = off[SUM_W], off[S], off[N_DATA], off[SUM_ECV2]
    s = ptr_add(F, r + os_)  # the RF's projections

    # projections of x with the residual inputs of each projection
    project(F, r, off, n, nreg, x, xres, n, s)
    acc = 0.0
    for j in range(nreg):
        acc += F[r + obeta + j] * s[j]
        F[r + osw + j] = F[r + osw + j] * F[r + olam + j] + w
        e_cv[j] = y - acc

    ws2_ss2 = 0.0
    for j in range(nreg):
        lam = F[r + olam + j]
        lam_slow = 0.9 + 0.1 * lam
        yt = y if j == 0 else e_cv[j - 1]  # the target of projection j
        wyt = w * yt
        sj = s[j]
        wsj = w * sj
        rj = j * n
        unorm = 0.0
        for i in range(n):
            v = F[r + osxy + rj + i] * lam_slow + wyt * xres[rj + i]
            F[r + osxy + rj + i] = v
            unorm += v * v
        renorm = unorm > 1e-24
        if renorm:
            unorm = 1.0 / math.sqrt(unorm)
        ss2 = lam * F[r + oss2 + j] + sj * wsj
        F[r + oss2 + j] = ss2
        F[r + ossy + j] = lam * F[r + ossy + j] + yt * wsj
        inv = 1.0 / ss2
        F[r + obeta + j] = F[r + ossy + j] * inv
        for i in range(n):
            if renorm:
                F[r + ou + rj + i] = unorm * F[r + osxy + rj + i]
            v = lam * F[r + ossx + rj + i] + wsj * xres[rj + i]
            F[r + ossx + rj + i] = v
            F[r + op + rj + i] = v * inv
        ws2_ss2 += wsj * wsj * inv
    F[r + off[SSP]] = F[r + olam + nreg - 1] * F[r + off[SSP]] + ws2_ss2

    project(F, r, off, n, nreg, x, xu, 0, s)

    # the last projection is used only once it has seen more than 2 n points
    n_use = nreg if F[r + ond + nreg - 1] > 2.0 * n else nreg - 1
    ypred = 0.0
    for j in range(n_use):
        ypred += F[r + obeta + j] * F[r + os_ + j]
    e_cv_r = e_cv[n_use - 1] if n_use > 0 else y
    e = y - ypred

    if F[r + ond] * (1.0 - F[r + olam]) > 0.1:
        F[r + off[SUM_E2]] = F[r + off[SUM_E2]] * F[r + olam + nreg - 1] + w * e * e
        for j in range(nreg):
            F[r + oecv + j] = F[r + oecv + j] * F[r + olam + j] + w * e_cv[j] * e_cv[j]

    if F[r + ond] > 2.0 * n:
        F[r + off[TRUST]] = 1.0
    return ypred + F[r + off[BETA0]], e_cv_r, e


@njit(cache=True, error_model="numpy")
def check_add_projection(F, r, off, n, prm):
    """Add a PLS projection when the leave-one-out error of the last one fell below
    ``add_threshold`` times that of the one before, both projections having seen enough data.
    """
    nreg = int(F[r + off[N_REG]])
    if nreg >= n or nreg < 2:
        return
    osw, oecv, ond, olam = off[SUM_W], off[SUM_ECV2], off[N_DATA], off[LAMBDA]
    mse_last = F[r + oecv + nreg - 1] / F[r + osw + nreg - 1] + 1e-10
    mse_prev = F[r + oecv + nreg - 2] / F[r + osw + nreg - 2] + 1e-10
    if (
        mse_last < prm[PRM_ADD_THRESHOLD] * mse_prev
        and F[r + ond + nreg - 1] > 0.99 * F[r + ond]
        and F[r + ond + nreg - 1] * (1.0 - F[r + olam + nreg - 1]) > 0.5
    ):
        F[r + off[SSS2] + nreg] = prm[PRM_INIT_S2]
        F[r + off[U] + nreg * n + nreg] = 1.0
        F[r + off[P] + nreg * n + nreg] = 1.0
        F[r + osw + nreg] = 1e-10
        F[r + olam + nreg] = prm[PRM_INIT_LAMBDA]
        F[r + off[N_REG]] = nreg + 1
        F[r + off[SSP]] = 0.0


@njit(cache=True, error_model="numpy")
def init_rf(F, r, off, n, xn, beta0, nreg, metric, ms, prm):
    """Reset the RF at row ``r`` to a new RF centred at ``xn`` with offset ``beta0``, ``nreg``
    projections along the first input axes, and the distance metric D, its factor M and the
    learning rates from ``metric``: three rows ``ms`` apart (flattened n*n each, or their
    diagonals for a ``diag_only`` model)."""
    for i in range(off[N_FIELDS]):
        F[r + i] = 0.0
    diag = prm[PRM_DIAG_ONLY] != 0.0
    for i in range(n if diag else n * n):
        F[r + off[D] + i] = metric[i]
        F[r + off[M] + i] = metric[ms + i]
        F[r + off[ALPHA] + i] = metric[2 * ms + i]
    for a in range(n):
        for b in range(a, a + 1 if diag else n):
            ij = a if diag else a * n + b
            F[r + off[B] + ij] = math.log(F[r + off[ALPHA] + ij] + 1e-10)
    for i in range(n):
        F[r + off[C] + i] = xn[i]
    F[r + off[BETA0]] = beta0
    F[r + off[N_REG]] = nreg
    for i in range(nreg):
        F[r + off[SSS2] + i] = prm[PRM_INIT_S2]
        F[r + off[U] + i * n + i] = 1.0
        F[r + off[P] + i * n + i] = 1.0
        F[r + off[SUM_W] + i] = 1e-10
        F[r + off[N_DATA] + i] = 1e-10
        F[r + off[LAMBDA] + i] = prm[PRM_INIT_LAMBDA]
