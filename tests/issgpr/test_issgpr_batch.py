"""The incremental model against batch solutions: its own features, an independent numpy
implementation, the forgetting's weighted form, the predictive variance and the mean."""

from __future__ import annotations

import numpy as np
import pytest

from agents.issgpr import ISSGPR

N_IN, N_OUT, D = 3, 2, 25
KW = {"n_features": D, "lengthscales": [0.7, 1.3, 2.0], "signal_std": 1.5, "noise_std": 0.2}


def data(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2.0, 2.0, (n, N_IN))
    Y = np.stack([np.sin(2 * X[:, 0]) + X[:, 1], X[:, 2] * X[:, 0]], axis=1)
    return X, Y + 0.1 * rng.standard_normal(Y.shape)


def trained(n: int, **extra: object) -> tuple[ISSGPR, np.ndarray, np.ndarray]:
    X, Y = data(n)
    m = ISSGPR(N_IN, N_OUT, **KW, **extra)  # type: ignore[arg-type]
    for x, y in zip(X, Y, strict=True):
        m.update(x, y)
    return m, X, Y


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


def test_incremental_weights_equal_the_batch_solution() -> None:
    m, X, Y = trained(400)
    Phi = m.features(X)
    assert Phi.shape == (400, 2 * D)
    W = np.linalg.solve(Phi.T @ Phi + 0.2**2 * np.eye(2 * D), Phi.T @ Y)
    assert rel(m.weights, W) < 1e-9
    np.testing.assert_allclose(m.predict_many(X), Phi @ m.weights, rtol=1e-12, atol=1e-12)


def test_cholesky_factor_is_numpys_of_the_regularised_gram_matrix() -> None:
    m, X, _ = trained(150)
    Phi = m.features(X)
    L = np.linalg.cholesky(Phi.T @ Phi + 0.2**2 * np.eye(2 * D))
    R = m.cholesky_factor
    assert np.all(np.tril(R, -1) == 0.0)
    assert rel(R, L.T) < 1e-10


def test_update_many_is_row_by_row_bit_for_bit() -> None:
    m, X, Y = trained(300)
    b = ISSGPR(N_IN, N_OUT, **KW)  # type: ignore[arg-type]
    b.update_many(X[:120], Y[:120])
    b.update_many(X[120:], Y[120:])
    for name in ("weights", "cholesky_factor"):
        np.testing.assert_array_equal(getattr(b, name), getattr(m, name))
    assert b.n_data == m.n_data == 300
    Xq, _ = data(50, seed=9)
    np.testing.assert_array_equal(b.predict_many(Xq), m.predict_many(Xq))


def test_a_fixed_case_against_an_independent_numpy_implementation() -> None:
    """Frequencies, features, weights, predictions and variance written out from the
    definitions (not the library's code) for a small fixed case."""
    X, Y = data(60, seed=4)
    Xq, _ = data(7, seed=5)
    seed, ls, s, sn = 11, np.array([0.7, 1.3, 2.0]), 1.5, 0.2
    omega = np.random.default_rng(seed).standard_normal((D, N_IN)) / ls

    def phi(x: np.ndarray) -> np.ndarray:
        z = omega @ x
        return s / np.sqrt(D) * np.concatenate([np.cos(z), np.sin(z)])

    Phi = np.array([phi(x) for x in X])
    A = Phi.T @ Phi + sn**2 * np.eye(2 * D)
    W = np.linalg.inv(A) @ Phi.T @ Y
    Pq = np.array([phi(x) for x in Xq])
    mean = Pq @ W
    var = sn**2 * (1 + np.einsum("ij,jk,ik->i", Pq, np.linalg.inv(A), Pq))

    m = ISSGPR(N_IN, N_OUT, **{**KW, "seed": seed})  # type: ignore[arg-type]
    m.update_many(X, Y)
    np.testing.assert_allclose(m.features(Xq), Pq, rtol=0, atol=1e-13)
    got_mean, got_var = m.predict_many(Xq, return_var=True)
    np.testing.assert_allclose(got_mean, mean, rtol=1e-9, atol=1e-11)
    np.testing.assert_allclose(got_var, np.repeat(var[:, None], N_OUT, 1), rtol=1e-9)
    one_mean, one_var = m.predict(Xq[3], return_var=True)
    np.testing.assert_array_equal(one_mean, got_mean[3])
    np.testing.assert_array_equal(one_var, got_var[3])


@pytest.mark.parametrize("lam", [0.995, 0.98])
def test_forgetting_is_the_documented_weighted_batch_solution(lam: float) -> None:
    """``A = lam^n noise^2 I + sum lam^(n-i) phi_i phi_i^T``, ``B`` likewise. (With
    ``lam^n`` near 0 the batch problem itself is ill-conditioned, so ``lam^n`` stays above
    0.01 here.)"""
    n = 200
    m, X, Y = trained(n, forgetting=lam)
    Phi = m.features(X)
    w = lam ** (n - 1 - np.arange(n))
    A = lam**n * 0.2**2 * np.eye(2 * D) + (Phi * w[:, None]).T @ Phi
    W = np.linalg.solve(A, (Phi * w[:, None]).T @ Y)
    assert rel(m.weights, W) < 1e-9
    assert rel(m.cholesky_factor, np.linalg.cholesky(A).T) < 1e-9
    # and it differs from the unweighted solution: forgetting did something
    W1 = np.linalg.solve(Phi.T @ Phi + 0.2**2 * np.eye(2 * D), Phi.T @ Y)
    assert rel(W, W1) > 1e-3


def test_predictive_variance_is_the_batch_formula_and_shrinks_with_data() -> None:
    m, X, _ = trained(200)
    Phi = m.features(X)
    A = Phi.T @ Phi + 0.2**2 * np.eye(2 * D)
    Xq, _ = data(20, seed=8)
    Pq = m.features(Xq)
    expected = 0.2**2 * (1 + np.sum(Pq * np.linalg.solve(A, Pq.T).T, axis=1))
    _, var = m.predict_many(Xq, return_var=True)
    np.testing.assert_allclose(var[:, 0], expected, rtol=1e-10)
    fresh = ISSGPR(N_IN, N_OUT, **KW)  # type: ignore[arg-type]
    _, prior_var = fresh.predict_many(Xq, return_var=True)
    # before any data: noise^2 (1 + |phi|^2 / noise^2) = noise^2 + s^2 (the GP prior)
    np.testing.assert_allclose(prior_var, 0.2**2 + 1.5**2, rtol=1e-12)
    assert np.all(var < prior_var)


def test_a_mean_function_makes_the_model_learn_the_residual() -> None:
    X, Y = data(150)

    def mean(x: np.ndarray) -> np.ndarray:
        return np.array([x[1], 0.5 * x[0] - 1.0])

    M = np.array([mean(x) for x in X])
    with_mean = ISSGPR(N_IN, N_OUT, **KW, mean=mean)  # type: ignore[arg-type]
    with_mean.update_many(X[:70], Y[:70])
    for x, y in zip(X[70:], Y[70:], strict=True):
        with_mean.update(x, y)
    residual = ISSGPR(N_IN, N_OUT, **KW)  # type: ignore[arg-type]
    residual.update_many(X, Y - M)
    np.testing.assert_array_equal(with_mean.weights, residual.weights)
    Xq, _ = data(10, seed=3)
    Mq = np.array([mean(x) for x in Xq])
    np.testing.assert_allclose(
        with_mean.predict_many(Xq), residual.predict_many(Xq) + Mq, rtol=0, atol=1e-14
    )
    # with no data the prediction is the mean itself
    fresh = ISSGPR(N_IN, N_OUT, **KW, mean=mean)  # type: ignore[arg-type]
    np.testing.assert_array_equal(fresh.predict(Xq[0]), mean(Xq[0]))


def test_the_features_approximate_the_squared_exponential_kernel() -> None:
    """``phi(x)^T phi(x')`` tends to ``s^2 exp(-|(x - x') / l|^2 / 2)`` as D grows."""
    m = ISSGPR(N_IN, 1, **{**KW, "n_features": 4000})  # type: ignore[arg-type]
    X, _ = data(6, seed=2)
    X = X * 0.4
    P = m.features(X)
    diff = (X[:, None, :] - X[None, :, :]) / np.array([0.7, 1.3, 2.0])
    K = 1.5**2 * np.exp(-0.5 * np.sum(diff**2, axis=2))
    assert np.abs(P @ P.T - K).max() < 0.1 * 1.5**2  # Monte-Carlo error ~ s^2 / sqrt(D)
