"""Update steps of one receptive field (RF), compiled with numba.

Each function works on one packed RF row ``F[k]`` (see :mod:`agents.lwpr.layout`) in the normalised
input/output space, in the order of the reference library (Klanke, Vijayakumar & Schaal 2008;
Vijayakumar, D'Souza & Schaal 2005, "Incremental online learning in high dimensions"):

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

import numpy as np
from numba import njit

from agents.lwpr.layout import FIELD_INDEX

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
N_PRM = 16

KERNEL_GAUSSIAN = 0
KERNEL_BISQUARE = 1

# Rows of the workspace (scratch vectors of length n * n, see :func:`workspace`).
WS_XN, WS_XMZ, WS_XRES, WS_YRES, WS_ECV, WS_YTARGET, WS_XU = 0, 1, 2, 3, 4, 5, 6
WS_DWDM, WS_DJ2DM, WS_DDWDMDM, WS_DDJ2DMDM, WS_DX, WS_PS, WS_PSE, WS_S = range(7, 15)
N_WS = 15


@njit(cache=True, error_model="numpy", inline="always")
def activation(F, k, off, n, xn, diag, kernel, q_max, dxs):
    """Kernel weight (10) ``w`` of ``xn`` and ``dw/dq``, ``d2w/dq2`` in ``q = dx' D dx``.

    Weights the caller would discard anyway (``q > q_max``, see :func:`q_limit`) are returned
    as exact zeros without evaluating the exponential. ``dxs`` is scratch of length ``n``
    (``dx = xn - c``, computed once for a full metric)."""
    oc = off[C]
    od = off[D]
    q = 0.0
    if diag:
        for i in range(n):
            dxi = xn[i] - F[k, oc + i]
            q += dxi * dxi * F[k, od + i]
    else:
        for j in range(n):
            dxs[j] = xn[j] - F[k, oc + j]
        for i in range(n):
            acc = 0.0
            for j in range(n):
                acc += F[k, od + i * n + j] * dxs[j]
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


@njit(cache=True, error_model="numpy")
def q_limit(w_min):
    """Squared distance beyond which the Gaussian weight is below ``w_min`` (with a margin)."""
    return -2.0 * math.log(w_min) + 1e-6


@njit(cache=True, error_model="numpy")
def update_means(F, k, off, n, xn, yn, w, xmz):
    """Forgetful weighted means of x (and variance) and y; writes ``x - mean`` into ``xmz``.

    Returns ``y - beta0``.
    """
    swl = F[k, off[SUM_W]] * F[k, off[LAMBDA]]
    inv = 1.0 / (swl + w)
    om = off[MEAN_X]
    ov = off[VAR_X]
    for i in range(n):
        mx = (swl * F[k, om + i] + w * xn[i]) * inv
        F[k, om + i] = mx
        d = xn[i] - mx
        xmz[i] = d
        F[k, ov + i] = (swl * F[k, ov + i] + w * d * d) * inv
    b0 = (swl * F[k, off[BETA0]] + w * yn) * inv
    F[k, off[BETA0]] = b0
    return yn - b0


@njit(cache=True, error_model="numpy", inline="always")
def project(F, k, off, n, nreg, x, xu, s):
    """PLS projections ``s`` (length ``nreg``) of the centred input ``x``; ``xu`` is scratch."""
    ou = off[U]
    op = off[P]
    for i in range(n):
        xu[i] = x[i]
    for j in range(nreg):
        sj = 0.0
        for i in range(n):
            sj += F[k, ou + j * n + i] * xu[i]
        s[j] = sj
        if j < nreg - 1:
            for i in range(n):
                xu[i] -= F[k, op + j * n + i] * sj


@njit(cache=True, error_model="numpy")
def update_regression(F, k, off, n, x, y, w, xres, yres, e_cv, ytarget, xu, s):
    """One incremental PLS step with forgetting on the centred point (``x``, ``y``).

    Returns the RF's prediction after the step (offset included), the leave-one-out error
    of the projections in use and the training error.
    """
    nreg = int(F[k, off[N_REG]])
    ou, op, osxy, ossx = off[U], off[P], off[SXY], off[SSX]
    oss2, ossy, obeta, olam = off[SSS2], off[SSY], off[BETA], off[LAMBDA]
    osw, os_, ond, oecv = off[SUM_W], off[S], off[N_DATA], off[SUM_ECV2]

    # projections of x with the residual inputs of each projection
    for i in range(n):
        xres[i] = x[i]
    for j in range(nreg):
        sj = 0.0
        for i in range(n):
            sj += F[k, ou + j * n + i] * xres[j * n + i]
        F[k, os_ + j] = sj
        if j < nreg - 1:
            for i in range(n):
                xres[(j + 1) * n + i] = xres[j * n + i] - F[k, op + j * n + i] * sj

    acc = 0.0
    for j in range(nreg):
        acc += F[k, obeta + j] * F[k, os_ + j]
        yres[j] = acc
        F[k, osw + j] = F[k, osw + j] * F[k, olam + j] + w
        e_cv[j] = y - acc
    ytarget[0] = y
    for j in range(nreg - 1):
        ytarget[j + 1] = e_cv[j]

    ws2_ss2 = 0.0
    for j in range(nreg):
        lam = F[k, olam + j]
        lam_slow = 0.9 + 0.1 * lam
        wyt = w * ytarget[j]
        sj = F[k, os_ + j]
        wsj = w * sj
        unorm = 0.0
        for i in range(n):
            v = F[k, osxy + j * n + i] * lam_slow + wyt * xres[j * n + i]
            F[k, osxy + j * n + i] = v
            unorm += v * v
        if unorm > 1e-24:
            unorm = 1.0 / math.sqrt(unorm)
            for i in range(n):
                F[k, ou + j * n + i] = unorm * F[k, osxy + j * n + i]
        ss2 = lam * F[k, oss2 + j] + sj * wsj
        F[k, oss2 + j] = ss2
        F[k, ossy + j] = lam * F[k, ossy + j] + ytarget[j] * wsj
        inv = 1.0 / ss2
        F[k, obeta + j] = F[k, ossy + j] * inv
        for i in range(n):
            v = lam * F[k, ossx + j * n + i] + wsj * xres[j * n + i]
            F[k, ossx + j * n + i] = v
            F[k, op + j * n + i] = v * inv
        ws2_ss2 += wsj * wsj * inv
    F[k, off[SSP]] = F[k, olam + nreg - 1] * F[k, off[SSP]] + ws2_ss2

    project(F, k, off, n, nreg, x, xu, s)
    for j in range(nreg):
        F[k, os_ + j] = s[j]

    # the last projection is used only once it has seen more than 2 n points
    n_use = nreg if F[k, ond + nreg - 1] > 2.0 * n else nreg - 1
    ypred = 0.0
    for j in range(n_use):
        ypred += F[k, obeta + j] * F[k, os_ + j]
    e_cv_r = e_cv[n_use - 1] if n_use > 0 else y
    e = y - ypred

    if F[k, ond] * (1.0 - F[k, olam]) > 0.1:
        F[k, off[SUM_E2]] = F[k, off[SUM_E2]] * F[k, olam + nreg - 1] + w * e * e
        for j in range(nreg):
            F[k, oecv + j] = F[k, oecv + j] * F[k, olam + j] + w * e_cv[j] * e_cv[j]

    if F[k, ond] > 2.0 * n:
        F[k, off[TRUST]] = 1.0
    return ypred + F[k, off[BETA0]], e_cv_r, e


@njit(cache=True, error_model="numpy")
def check_add_projection(F, k, off, n, prm):
    """Add a PLS projection when the leave-one-out error of the last one fell below
    ``add_threshold`` times that of the one before, both projections having seen enough data.
    """
    nreg = int(F[k, off[N_REG]])
    if nreg >= n or nreg < 2:
        return
    osw, oecv, ond, olam = off[SUM_W], off[SUM_ECV2], off[N_DATA], off[LAMBDA]
    mse_last = F[k, oecv + nreg - 1] / F[k, osw + nreg - 1] + 1e-10
    mse_prev = F[k, oecv + nreg - 2] / F[k, osw + nreg - 2] + 1e-10
    if (
        mse_last < prm[PRM_ADD_THRESHOLD] * mse_prev
        and F[k, ond + nreg - 1] > 0.99 * F[k, ond]
        and F[k, ond + nreg - 1] * (1.0 - F[k, olam + nreg - 1]) > 0.5
    ):
        F[k, off[SSS2] + nreg] = prm[PRM_INIT_S2]
        F[k, off[U] + nreg * n + nreg] = 1.0
        F[k, off[P] + nreg * n + nreg] = 1.0
        F[k, osw + nreg] = 1e-10
        F[k, olam + nreg] = prm[PRM_INIT_LAMBDA]
        F[k, off[N_REG]] = nreg + 1
        F[k, off[SSP]] = 0.0


@njit(cache=True, error_model="numpy")
def init_rf(F, k, off, n, xn, beta0, nreg, metric, prm):
    """Reset RF ``k`` to a new RF centred at ``xn`` with offset ``beta0``, ``nreg`` projections
    along the first input axes, and the distance metric D, its factor M and the learning
    rates from the rows of ``metric`` (flattened n*n each, or their diagonals for a
    ``diag_only`` model)."""
    F[k, :] = 0.0
    diag = prm[PRM_DIAG_ONLY] != 0.0
    for i in range(n if diag else n * n):
        F[k, off[D] + i] = metric[0, i]
        F[k, off[M] + i] = metric[1, i]
        F[k, off[ALPHA] + i] = metric[2, i]
    for a in range(n):
        for b in range(a, a + 1 if diag else n):
            ij = a if diag else a * n + b
            F[k, off[B] + ij] = math.log(F[k, off[ALPHA] + ij] + 1e-10)
    for i in range(n):
        F[k, off[C] + i] = xn[i]
    F[k, off[BETA0]] = beta0
    F[k, off[N_REG]] = nreg
    for i in range(nreg):
        F[k, off[SSS2] + i] = prm[PRM_INIT_S2]
        F[k, off[U] + i * n + i] = 1.0
        F[k, off[P] + i * n + i] = 1.0
        F[k, off[SUM_W] + i] = 1e-10
        F[k, off[N_DATA] + i] = 1e-10
        F[k, off[LAMBDA] + i] = prm[PRM_INIT_LAMBDA]


def workspace(n: int, metric: np.ndarray) -> np.ndarray:
    """Scratch vectors for the kernels, one row each, followed by the three rows of the
    initial ``metric`` (allocated once per model)."""
    ws = np.zeros((N_WS + 3, n * n))
    ws[N_WS:, : metric.shape[1]] = metric
    return ws
