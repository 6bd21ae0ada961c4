"""Prior knowledge (paper Algorithm 1, eqs. 14-15) on a 3-DOF inverse-dynamics-like map."""

from __future__ import annotations

import numpy as np
import pytest

from agents.lwpr import LWPR
from agents.lwpr.bench.maps import smooth_map_9_3

X0 = np.array([0.3, -0.4, 0.8, 0.2, -0.1, 0.5, 1.0, -0.6, 0.3])
NORM_IN = np.array([1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 5.0, 5.0, 5.0])
NORM_OUT = np.array([20.0, 10.0, 3.0])


def f(x: np.ndarray) -> np.ndarray:
    return smooth_map_9_3(x)[0]


def f_and_jacobian(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact derivatives by complex-step differentiation (the map is analytic)."""
    h = 1e-30
    jac = np.empty((3, 9))
    for k in range(9):
        xc = x.astype(complex)
        xc[k] += 1j * h
        jac[:, k] = smooth_map_9_3(xc)[0].imag / h
    return f(x), jac


def model(**kw) -> LWPR:
    return LWPR(9, 3, norm_in=NORM_IN, norm_out=NORM_OUT, init_D=0.5, **kw)


def test_exact_prior_predicts_the_linearisation_before_any_data() -> None:
    m = model(prior=f)
    np.testing.assert_allclose(m.predict(X0), f(X0), rtol=1e-12)
    assert m.num_rfs == (1, 1, 1)
    u = np.random.default_rng(0).standard_normal(9)
    u /= np.linalg.norm(u)
    errs = [
        np.abs(m.predict(X0 + r * u, create=False) - f(X0 + r * u)).max()
        for r in (0.04, 0.02, 0.01)
    ]
    # second order in the distance: halving it quarters the error
    assert 0.2 < errs[1] / errs[0] < 0.3 and 0.2 < errs[2] / errs[1] < 0.3
    assert errs[0] < 0.05


def test_numerical_slopes_have_the_sign_of_the_derivative() -> None:
    m = LWPR(1, 1, prior=lambda x: 3.0 * x + 1.0)
    m.predict(np.array([0.0]))
    np.testing.assert_allclose(m.predict(np.array([0.1]), create=False), [1.3], rtol=1e-5)


def test_analytic_and_numerical_initialisations_agree() -> None:
    num = model(prior=f)
    ana = model(prior_jacobian=f_and_jacobian)
    _, jac = f_and_jacobian(X0)
    rng = np.random.default_rng(1)
    pts = X0 + 0.05 * rng.standard_normal((20, 9))
    num.predict(X0)
    ana.predict(X0)
    a = ana.predict_many(pts, create=False)
    b = num.predict_many(pts, create=False)
    np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-4 * np.abs(jac).max())


def test_query_creates_rfs_only_when_asked(state_of, same_state) -> None:
    m = model(prior=f)
    before = state_of(m)
    y = m.predict(X0, create=False)
    np.testing.assert_array_equal(y, np.zeros(3))
    same_state(before, state_of(m))
    m.predict(X0)
    assert m.num_rfs == (1, 1, 1)
    m.predict(X0 + 0.01)
    assert m.num_rfs == (1, 1, 1)  # covered by the RF just created (w > w_gen)


def test_bad_prior_output_leaves_model_unchanged(state_of, same_state) -> None:
    m = model(prior=lambda x: np.zeros(2))
    before = state_of(m)
    with pytest.raises(ValueError, match="shape"):
        m.update(X0, f(X0))
    same_state(before, state_of(m))
    m = model(prior=lambda x: np.full(3, np.nan))
    with pytest.raises(ValueError, match="non-finite"):
        m.predict(X0)
    assert m.num_rfs == (0, 0, 0)


def test_wrong_prior_converges_towards_the_data() -> None:
    rng = np.random.default_rng(2)
    scale = np.array([0.3, 0.3, 0.3, 0.5, 0.5, 0.5, 1.0, 1.0, 1.0])
    X = X0 + scale * rng.uniform(-1, 1, (6000, 9))
    Y = smooth_map_9_3(X)
    Xt = X0 + scale * rng.uniform(-1, 1, (300, 9))
    Yt = smooth_map_9_3(Xt)
    m = model(prior=lambda x: 0.7 * f(x))
    before = np.mean((m.predict_many(Xt) - Yt) ** 2, axis=0)
    for x, y in zip(X, Y, strict=True):
        m.update(x, y)
    after = np.mean((m.predict_many(Xt) - Yt) ** 2, axis=0)
    assert np.all(after < 0.2 * before)
