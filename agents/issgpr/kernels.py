"""Numba kernels of I-SSGPR: features, the rank-1 Cholesky update, triangular solves.

The model's statistics are the upper-triangular factor ``R`` (``R^T R = A``, ``A`` the
regularised Gram matrix of the features) and, for ``B = Y^T Phi`` (one row ``b_q`` per
output), the half-solved ``Z`` with rows ``z_q = R^-T b_q``, carried through the rotations of
each update as in QR-based recursive least squares; the weights are the rows
``w_q = R^-1 z_q = A^-1 b_q``. Rows per output keep every inner loop on contiguous memory.
Every kernel works in place on arrays the model allocates once
(:class:`agents.issgpr.ISSGPR`): no allocation, no array views (every access is a scalar index
of a whole array, so numba makes no reference-counting calls) and numpy's error model (a
division by zero gives ``inf``, no exception branch). The entry points the model calls are
compiled once, for one signature each, in :mod:`agents.issgpr.entry`.

Costs per training row, with ``F = 2D`` features and ``m`` outputs: the features
``O(D n_in)``, the rotations of ``R`` and ``Z`` ``O(F^2 + F m)``; and once per
:func:`update_rows` call the weights, one back substitution ``O(F^2 m)``. A prediction is
``O(D n_in + F m)``, with its variance ``O(F^2)`` more.
"""

from __future__ import annotations

import math

from numba import njit

#: Slots of the real parameter vector ``prm`` the kernels take.
PRM_AMP = 0  # signal_std / sqrt(D), the features' amplitude
PRM_SQRT_LAMBDA = 1  # sqrt(forgetting), the factor on R per row
PRM_LAMBDA = 2  # forgetting, the factor on B per row
PRM_NOISE2 = 3  # noise_std^2
N_PRM = 4

#: numba's fastmath flags of every kernel: LLVM may reassociate sums (and so vectorise the dot
#: products and the back substitution, which are otherwise latency-bound chains) and fuse
#: multiply-adds. The no-NaN / no-inf assumptions are not made, so non-finite values behave as
#: usual. Results are fixed for a given build and machine (one update and a batch run the same
#: code: :func:`update_rows`), not across machines; measured on the 9 -> 3 benchmark at
#: D = 200 (``python -m agents.issgpr.bench``, both cores busy), update median 1.21 -> 0.72 ms
#: before the rotations carried ``Z``.
_FAST = {"reassoc", "contract"}


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def features_into(X, t, omega, amp, out, r):
    """Row ``r`` of ``out`` ``<- amp [cos(Omega x); sin(Omega x)]`` for ``x`` row ``t`` of
    ``X`` (rows addressed by index, not as views)."""
    D, n = omega.shape
    for k in range(D):
        z = 0.0
        for j in range(n):
            z += omega[k, j] * X[t, j]
        out[r, k] = amp * math.cos(z)
        out[r, D + k] = amp * math.sin(z)


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def chol_update(R, Z, V, r, s):
    """Rank-1 update of the factor and of the half-solved statistics by Givens rotations.

    ``R`` ``(F, F)`` upper triangular and ``Z`` ``(m, F)``, ``z_c = R^-T b_c``; row ``r`` of
    ``V`` holds ``[phi; y]`` (``F + m`` entries) and is overwritten. Afterwards
    ``R'^T R' = s^2 R^T R + phi phi^T`` and ``R'^T z'_c = s^2 R^T z_c + phi y_c``: the row
    ``[phi^T, y^T]`` is appended below ``[s R, s Z^T]`` and rotated back to triangular form by
    one rotation per row ``k`` (of ``(s R_kk, phi_k)`` onto ``(h, 0)``), applied to the rest of
    row ``k`` and to ``Z``'s column ``k`` alike (``dchud`` of LINPACK, Dongarra et al. 1979,
    which carries right-hand sides the same way). The diagonal stays positive;
    ``O(F^2 + F m)``; ``s = 1`` is exact. ``m = 0`` updates ``R`` alone.
    """
    F = R.shape[0]
    m = Z.shape[0]
    for k in range(F):
        a = s * R[k, k]
        b = V[r, k]
        h = math.hypot(a, b)
        c = a / h
        sn = b / h
        R[k, k] = h
        for j in range(k + 1, F):
            rkj = s * R[k, j]
            vj = V[r, j]
            R[k, j] = c * rkj + sn * vj
            V[r, j] = c * vj - sn * rkj
        for q in range(m):
            zk = s * Z[q, k]
            yq = V[r, F + q]
            Z[q, k] = c * zk + sn * yq
            V[r, F + q] = c * yq - sn * zk


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def forward_solve(R, Z):
    """``z <- R^-T z`` in place for every row ``z`` of ``Z`` ``(m, F)`` (``R`` upper
    triangular): forward substitution by rows of ``R`` (``z_k /= R_kk``, then
    ``z_i -= R_ki z_k`` for ``i > k``), each row of ``R`` read once for all ``z``."""
    m, F = Z.shape
    for k in range(F):
        rkk = R[k, k]
        for q in range(m):
            zk = Z[q, k] / rkk
            Z[q, k] = zk
            for i in range(k + 1, F):
                Z[q, i] -= R[k, i] * zk


@njit(cache=True, error_model="numpy", fastmath=_FAST, inline="always")
def solve_weights(R, Z, W):
    """``w_q = R^-1 z_q`` for every row (output) ``q``: back substitution
    ``w_i = (z_i - sum_{j > i} R_ij w_j) / R_ii`` from the last ``i``, each row of ``R`` read
    once for all outputs."""
    m, F = Z.shape
    for i in range(F - 1, -1, -1):
        rii = R[i, i]
        for q in range(m):
            acc = Z[q, i]
            for j in range(i + 1, F):
                acc -= R[i, j] * W[q, j]
            W[q, i] = acc / rii


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def update_rows(X, Y, omega, R, Z, W, work, prm):
    """Learn every row of ``X`` ``(N, n_in)``, ``Y`` ``(N, m)`` in order, then set ``W``.

    Per row: ``[phi; y]`` into row 0 of the scratch ``work`` ``(1, F + m)``, then
    :func:`chol_update` with ``s = sqrt(lambda)``: ``A <- lambda A + phi phi^T`` and
    ``B <- lambda B + y phi^T`` in factored form. The weights are not needed by the next row's
    update, so they are solved once at the end: the state after ``N`` rows is that of ``N``
    calls with one row each, bit for bit.
    """
    amp = prm[PRM_AMP]
    s = prm[PRM_SQRT_LAMBDA]
    m, F = Z.shape
    for t in range(X.shape[0]):
        features_into(X, t, omega, amp, work, 0)
        for q in range(m):
            work[0, F + q] = Y[t, q]
        chol_update(R, Z, work, 0, s)
    solve_weights(R, Z, W)


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def predict_rows(X, omega, R, W, prm, want_var, work, z, mean, var):
    """``mean[t] = phi(x_t)^T W`` for every row of ``X``; if ``want_var`` also
    ``var[t] = noise_std^2 (1 + |R^-T phi(x_t)|^2)``, the predictive variance of a noisy
    observation under the posterior ``N(W, noise_std^2 A^-1)``. Scratch: ``work`` ``(1, F)``
    (the features), ``z`` ``(1, F)`` (the forward solve)."""
    amp = prm[PRM_AMP]
    m, F = W.shape
    for t in range(X.shape[0]):
        features_into(X, t, omega, amp, work, 0)
        for c in range(m):
            acc = 0.0
            for i in range(F):
                acc += work[0, i] * W[c, i]
            mean[t, c] = acc
        if want_var:
            for i in range(F):
                z[0, i] = work[0, i]
            forward_solve(R, z)
            total = 0.0
            for i in range(F):
                total += z[0, i] * z[0, i]
            var[t] = prm[PRM_NOISE2] * (1.0 + total)


@njit(cache=True, error_model="numpy", fastmath=_FAST)
def features_rows(X, omega, amp, out):
    """``out[t] = phi(x_t)`` for every row of ``X``, by :func:`features_into`."""
    for t in range(X.shape[0]):
        features_into(X, t, omega, amp, out, t)
