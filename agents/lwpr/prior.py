"""Linearisation of a prior model for new receptive fields (paper Section 4, eqs. 14-15)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

PriorFn = Callable[[np.ndarray], np.ndarray]
PriorJacobianFn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


def _checked(name: str, value: object, shape: tuple[int, ...]) -> np.ndarray:
    a = np.asarray(value, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"{name} returned shape {a.shape}, expected {shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} returned a non-finite value: {a!r}")
    return a


def linearise(
    x: np.ndarray,
    n_out: int,
    prior: PriorFn | None,
    prior_jacobian: PriorJacobianFn | None,
    tol: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Value ``f(x)`` and slopes ``J = df/dx`` (14) of the prior at ``x``, shape (n_out, n_in).

    With ``prior_jacobian`` the analytic derivatives are used. Otherwise the slopes come from
    the backward difference of (15), ``J[i, k] = (f(x) - f(x - tol e_k)) / tol``. (The paper
    prints the numerator as ``f(x - tol e_k) - f(x)``, which is the negative slope; the sign
    here is the one that makes (14) a linearisation.)
    """
    n = x.shape[0]
    if prior_jacobian is not None:
        y0, jac = prior_jacobian(x.copy())
        return (
            _checked("prior_jacobian", y0, (n_out,)),
            _checked("prior_jacobian", jac, (n_out, n)),
        )
    assert prior is not None
    y0 = _checked("prior", prior(x.copy()), (n_out,))
    jac = np.empty((n_out, n))
    for k in range(n):
        xk = x.copy()
        xk[k] -= tol
        jac[:, k] = (y0 - _checked("prior", prior(xk), (n_out,))) / tol
    return y0, jac
