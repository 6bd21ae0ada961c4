"""The distance-metric step of one receptive field, compiled with numba.

Step 4 of an RF's update (:mod:`agents.lwpr.rf` has the others): one stochastic gradient step
(12) on the penalised leave-one-out cost (13) with respect to the upper-triangular factor ``M``
of the distance metric ``D = M^T M``, optionally with meta learning of the per-entry rates
(Vijayakumar, D'Souza & Schaal 2005; the reference library of Klanke, Vijayakumar & Schaal
2008), then ``D`` recomputed from ``M``.
"""

from __future__ import annotations

import math

from numba import njit

from agents.lwpr.rf import (
    ALPHA,
    HM,
    LAMBDA,
    N_DATA,
    N_REG,
    PRM_META_RATE,
    PRM_PENALTY,
    SSS2,
    SUM_E2,
    SUM_ECV2,
    SUM_W,
    B,
    D,
    H,
    M,
    R,
    S,
)


@njit(cache=True, error_model="numpy", inline="always")
def _dist_derivatives(
    F, r, off, n, dwdq, ddwdqdq, dx, diag, meta, pen2, dwdm, dj2dm, ddwdmdm, ddj2dmdm
):
    """Derivatives of w and of the penalty of (13) in the upper-triangular entries of M."""
    om = off[M]
    od = off[D]
    if diag:
        for a in range(n):
            ij = a
            aux = 2.0 * F[r + om + ij]
            dq = dx[a] * dx[a] * aux
            dwdm[ij] = dq * dwdq
            dj2dm[ij] = pen2 * F[r + od + ij] * aux
            if meta:
                ddwdmdm[ij] = ddwdqdq * dq * dq + 2.0 * dwdq * dx[a] * dx[a]
                ddj2dmdm[ij] = pen2 * (2.0 * F[r + od + ij] + aux * aux)
        return
    for a in range(n):
        ra = r + om + a * n  # row a of M: its entries a..n-1 are the upper triangle
        dqa = 0.0  # (M dx)_a, the same for every m
        for i in range(a, n):
            dqa += dx[i] * F[ra + i]
        # entries (a, m) and (a, m + 1) together: two independent sums each, every sum in
        # the order of i as for one entry at a time (so the results are the same)
        m = a
        while m < n:
            m1 = m + 1 if m + 1 < n else m  # an odd last entry's sums are taken twice
            rm, rm1 = r + od + m * n, r + od + m1 * n
            # i < m, i = m, i = m1, i > m1: the square of M[a, m] counts twice in the sum of
            # entry m, that of M[a, m1] in the sum of entry m1
            s = _pair_sums(F, ra, rm, rm1, a, m, (0.0, 0.0, 0.0, 0.0), 1.0, 1.0, meta)
            s = _pair_sums(F, ra, rm, rm1, m, m + 1, s, 2.0, 2.0 if m1 == m else 1.0, meta)
            if m1 > m:
                s = _pair_sums(F, ra, rm, rm1, m1, m1 + 1, s, 1.0, 2.0, meta)
            sa, sa1, sb, sb1 = _pair_sums(F, ra, rm, rm1, m1 + 1, n, s, 1.0, 1.0, meta)
            _derivative_entry(F, rm, a * n + m, m, dqa, sa, sb, dx, dwdq, ddwdqdq, meta, pen2,
                              dwdm, dj2dm, ddwdmdm, ddj2dmdm)  # fmt: skip
            if m1 > m:
                _derivative_entry(F, rm1, a * n + m1, m1, dqa, sa1, sb1, dx, dwdq, ddwdqdq,
                                  meta, pen2, dwdm, dj2dm, ddwdmdm, ddj2dmdm)  # fmt: skip
            m += 2


@njit(cache=True, error_model="numpy")
def _pair_sums(F, ra, rm, rm1, lo, hi, sums, c, c1, meta):
    """``sums`` (four running sums of the entries (a, m) and (a, m1) of the derivatives) with
    the inputs ``lo <= i < hi`` added in the order of i: ``D[i, m] M[a, i]`` and
    ``D[i, m1] M[a, i]`` (``rm``, ``rm1``: rows m, m1 of D, as D is symmetric; ``ra``: row a
    of M) and, with ``meta``, ``c M[a, i]^2`` and ``c1 M[a, i]^2`` (factors of 1 or 2 that
    are the same over the range, so the loop has no branch)."""
    sa, sa1, sb, sb1 = sums
    for i in range(lo, hi):
        m_ai = F[ra + i]
        sa += F[rm + i] * m_ai
        sa1 += F[rm1 + i] * m_ai
        if meta:
            sb += c * m_ai * m_ai
            sb1 += c1 * m_ai * m_ai
    return sa, sa1, sb, sb1


@njit(cache=True, error_model="numpy", inline="always")
def _derivative_entry(
    F, rm, ij, m, dqa, sum_aux, sum_aux1, dx, dwdq, ddwdqdq, meta, pen2, dwdm, dj2dm, ddwdmdm,
    ddj2dmdm,
):  # fmt: skip
    """Entry ``ij`` = (a, m) of the derivatives of a full M from its sums (row ``rm`` of D)."""
    dq = dqa * (2.0 * dx[m])
    dwdm[ij] = dq * dwdq
    dj2dm[ij] = 2.0 * pen2 * sum_aux
    if meta:
        ddwdmdm[ij] = ddwdqdq * dq * dq + 2.0 * dwdq * dx[m] * dx[m]
        ddj2dmdm[ij] = 2.0 * pen2 * (F[rm + m] + sum_aux1)


@njit(cache=True, error_model="numpy", inline="always")
def _step_entry(F, ra, rb, rh, rm, ij, djdm, ddjdmdm, meta, meta_rate, trans_mul, max_m):
    """Gradient step (12) on entry ``ij`` of M (``ra``, ``rb``, ``rh``, ``rm``: where the RF's
    alpha, b, h and M start in ``F``); with meta learning the incremental delta-bar-delta rule
    (Sutton 1992) adapts its rate. A step larger than a tenth of the largest entry of M is not
    taken; the rate is halved instead (reference safety rule)."""
    if meta:
        aux = meta_rate * trans_mul * djdm * F[rh + ij]
        aux = min(0.1, max(-0.1, aux))
        b = min(10.0, max(-10.0, F[rb + ij] - aux))
        F[rb + ij] = b
        alpha = math.exp(b)
        F[ra + ij] = alpha
        aux = max(0.0, 1.0 - alpha * ddjdmdm * trans_mul)
        F[rh + ij] = F[rh + ij] * aux - alpha * trans_mul * djdm
    delta = F[ra + ij] * trans_mul * djdm
    if delta > 0.1 * max_m:
        F[ra + ij] *= 0.5
    else:
        F[rm + ij] -= delta


@njit(cache=True, error_model="numpy", inline="always")
def update_distance_metric(F, r, off, n, w, dwdq, ddwdqdq, e_cv, e, prm, scratch, diag, meta):
    """Stochastic gradient step (12) on M (D = M^T M) for the penalised leave-one-out cost (13).

    ``diag`` and ``meta`` are the model's ``diag_only`` and ``meta`` flags (arguments, so that
    a caller passing constants gets a copy without their branches). ``scratch`` is the tuple
    of workspace pointers ``dx, ps, pse, dwdm, dj2dm, ddwdmdm, ddj2dmdm``, made once per
    update; ``dx`` holds ``xn - c``, written by :func:`agents.lwpr.rf.activation`.

    The leave-one-out cost uses the PLS sufficient statistics (Vijayakumar et al. 2005,
    appendix); the penalty is ``penalty / n * sum(D_ij^2)``. The step is scaled by the
    "transient multiplier" ``min(1, (sum_e2 / sum_e_cv2)^4)`` of the reference library.
    Returns that multiplier.
    """
    nreg = int(F[r + off[N_REG]])
    olam, ond, os_, oss2 = off[LAMBDA], off[N_DATA], off[S], off[SSS2]
    oh, or_ = off[H], off[R]
    lam0 = F[r + olam]
    if F[r + ond] * (1.0 - lam0) <= 0.1:
        return 0.0
    dx, ps, pse, dwdm, dj2dm, ddwdmdm, ddj2dmdm = scratch
    e2 = e * e
    e_cv2 = e_cv * e_cv
    h = 0.0
    for i in range(nreg):
        if F[r + ond + i] * (1.0 - lam0) > 0.1:
            h += F[r + os_ + i] * F[r + os_ + i] / F[r + oss2 + i]
    h *= w
    sw = F[r + off[SUM_W]]
    if nreg == 1:
        e_loo = F[r + off[SUM_ECV2]]
    elif F[r + ond + nreg - 1] > 2.0 * n:
        e_loo = F[r + off[SUM_ECV2] + nreg - 1]
    else:
        e_loo = F[r + off[SUM_ECV2] + nreg - 2]
    trans_mul = F[r + off[SUM_E2]] / (e_loo + 1e-10)
    trans_mul *= trans_mul
    trans_mul *= trans_mul
    trans_mul = min(trans_mul, 1.0)

    dj1dw = -e_loo / sw + e_cv2
    for i in range(nreg):
        if F[r + ond + i] * (1.0 - lam0) > 0.1:
            ps[i] = F[r + os_ + i] / F[r + oss2 + i]
            pse[i] = e * ps[i]
            dj1dw -= 2.0 * pse[i] * F[r + oh + i] + 2.0 * ps[i] * ps[i] * F[r + or_ + i]
        else:
            ps[i] = 0.0
            pse[i] = 0.0
    dj1dw /= sw
    w_sw = w / sw
    pen2 = 2.0 * prm[PRM_PENALTY] / n
    _dist_derivatives(
        F, r, off, n, dwdq, ddwdqdq, dx, diag, meta, pen2, dwdm, dj2dm, ddwdmdm, ddj2dmdm
    )

    ddj1dwdw = 0.0
    if meta:
        s_pse = 0.0
        for i in range(nreg):
            s_pse += F[r + os_ + i] * pse[i]
        ddj1dwdw = 2.0 * (e2 * h / w - e_cv2 / sw) + e_loo / (sw * sw)
        for i in range(nreg):
            ddj1dwdw += 4.0 * (pse[i] / sw + ps[i] * s_pse) * F[r + oh + i]
        ddj1dwdw /= sw

    om = off[M]
    max_m = 0.0
    for a in range(n):
        for b in range(a, a + 1 if diag else n):
            max_m = max(max_m, abs(F[r + om + (a if diag else a * n + b)]))
    meta_rate = prm[PRM_META_RATE]
    ra, rb, rh, rmm = r + off[ALPHA], r + off[B], r + off[HM], r + off[M]
    for a in range(n):
        for b in range(a, a + 1 if diag else n):
            ij = a if diag else a * n + b
            djdm = w_sw * dj2dm[ij] + dwdm[ij] * dj1dw
            ddjdmdm = 0.0
            if meta:
                ddjdmdm = w_sw * ddj2dmdm[ij] + ddwdmdm[ij] * dj1dw + dwdm[ij] * dwdm[ij] * ddj1dwdw
            _step_entry(F, ra, rb, rh, rmm, ij, djdm, ddjdmdm, meta, meta_rate, trans_mul, max_m)
    metric_from_factor(F, r, off, n, diag)

    for i in range(nreg):
        if F[r + ond + i] * (1.0 - lam0) <= 0.1:
            continue
        lam = F[r + olam + i]
        si = F[r + os_ + i]
        F[r + oh + i] = lam * F[r + oh + i] + (w / (1.0 - h)) * si * e_cv * trans_mul
        F[r + or_ + i] = lam * F[r + or_ + i] + (w * w * e_cv2 / (1.0 - h)) * si * si * trans_mul
    return trans_mul


@njit(cache=True, error_model="numpy", inline="always")
def metric_from_factor(F, r, off, n, diag):
    """D = M^T M from the upper-triangular M."""
    om = off[M]
    od = off[D]
    if diag:
        for a in range(n):
            v = F[r + om + a]
            F[r + od + a] = v * v
        return
    # D[i, j] = sum_q M[q, i] M[q, j] (q <= j <= i), accumulated in the order of q as rank-1
    # updates by the rows of M: contiguous, independent across j; then mirrored
    for i in range(n):
        for j in range(i + 1):
            F[r + od + i * n + j] = 0.0
    for q in range(n):
        rq = r + om + q * n
        for i in range(q, n):
            m_qi = F[rq + i]
            ri = r + od + i * n
            for j in range(q, i + 1):
                F[ri + j] += m_qi * F[rq + j]
    for i in range(n):
        for j in range(i):
            F[r + od + j * n + i] = F[r + od + i * n + j]
