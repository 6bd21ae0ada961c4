"""The numba kernel of the prior's receptive field (the paper's Algorithm 1, eqs. 14-15).

The linearisation itself is Python code (:mod:`agents.lwpr.prior`); this kernel writes the RF
that reproduces it into the model state (:mod:`agents.lwpr.state`), as the update kernels
(:mod:`agents.lwpr.kernels`) do: through raw pointers, without array views.
"""

from __future__ import annotations

from numba import njit

from agents.lwpr.kernels import ERR_SHAPE, initial_metric, parts
from agents.lwpr.ptr import data_ptr
from agents.lwpr.rf import (
    BETA,
    MEAN_X,
    N_DATA,
    PRM_DIAG_ONLY,
    SSS2,
    SSX,
    SSY,
    SUM_W,
    SXY,
    TRUST,
    VAR_X,
    D,
    P,
    U,
    init_rf,
)


@njit(cache=True, error_model="numpy")
def init_prior_rf(S, d, xn_, beta0, slopes_, weight):
    """Append to output ``d`` an RF that reproduces the linearised prior
    ``beta0 + slopes . (x - xn)`` (Algorithm 1), at normalised input ``xn``.

    Its PLS state has ``n`` projections along the input axes (sign-aligned with the slopes),
    regression coefficients ``|slopes|`` and the sufficient statistics that ``weight``
    pseudo-points spread with the kernel's variance ``1 / D_kk`` along each axis would give.
    With ``weight > 2 n`` it is trustworthy and uses all projections at once; real data then
    refine it like any RF (the pseudo-points are forgotten at the rate lambda). The caller
    guarantees room for it; returns ``ERR_SHAPE`` if ``d``, ``xn`` or ``slopes`` do not fit
    the model, else 0.
    """
    # pointers and lengths first: the arrays are then dead before any branch or call, so
    # numba keeps no reference on them
    p, xn, slopes = data_ptr(S), data_ptr(xn_), data_ptr(slopes_)
    n_x, n_slopes = xn_.shape[0], slopes_.shape[0]
    _, off, counts, prm, _, _, ws, F, n, n_out, nn, cap, stride = parts(p)
    if not (0 <= d < n_out and n_x == n and n_slopes == n):
        return ERR_SHAPE
    r = (d * cap + counts[d]) * stride
    init_rf(F, r, off, n, xn, beta0, n, initial_metric(ws, nn), nn, prm)
    diag = prm[PRM_DIAG_ONLY] != 0.0
    for a in range(n):
        sgn = 1.0 if slopes[a] >= 0.0 else -1.0
        aa = a * n + a
        d_aa = F[r + off[D] + (a if diag else aa)]
        ss2 = weight / d_aa
        F[r + off[U] + aa] = sgn
        F[r + off[P] + aa] = sgn
        F[r + off[SSS2] + a] = ss2
        F[r + off[SSY] + a] = abs(slopes[a]) * ss2
        F[r + off[BETA] + a] = abs(slopes[a])
        F[r + off[SSX] + aa] = sgn * ss2
        F[r + off[SXY] + aa] = slopes[a] * ss2
        F[r + off[SUM_W] + a] = weight
        F[r + off[N_DATA] + a] = weight
        F[r + off[MEAN_X] + a] = xn[a]
        F[r + off[VAR_X] + a] = 1.0 / d_aa
    F[r + off[TRUST]] = 1.0
    counts[d] += 1
    return 0
