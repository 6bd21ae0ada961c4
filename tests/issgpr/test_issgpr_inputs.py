"""Bad input: a clear ``TypeError`` / ``ValueError`` naming the value, and the model unchanged."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from agents.issgpr import ISSGPR

KW: dict[str, Any] = {"n_features": 10, "lengthscales": 1.0, "signal_std": 1.0, "noise_std": 0.1}


def model(**extra: Any) -> ISSGPR:
    m = ISSGPR(2, 2, **{**KW, **extra})
    rng = np.random.default_rng(0)
    m.update_many(rng.uniform(-1, 1, (20, 2)), rng.standard_normal((20, 2)))
    return m


def snapshot(m: ISSGPR) -> list[np.ndarray]:
    return [m.weights, m.cholesky_factor, np.array(m.n_data)]


def assert_unchanged(m: ISSGPR, before: list[np.ndarray]) -> None:
    for a, b in zip(snapshot(m), before, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(
    ("x", "y", "error", "match"),
    [
        ([0.1, np.nan], [0.0, 0.0], ValueError, r"x\[1\]=nan is not finite"),
        ([0.1, 0.2], [np.inf, 0.0], ValueError, r"y\[0\]=inf"),
        ([0.1, 0.2], [1e101, 0.0], ValueError, r"y\[0\]=1e\+101 .* beyond"),
        ([0.1, 0.2, 0.3], [0.0, 0.0], ValueError, r"x has shape \(3,\), expected \(2,\)"),
        ([[0.1, 0.2]], [0.0, 0.0], ValueError, r"x has shape \(1, 2\)"),
        ([0.1, 0.2], 1.0, ValueError, r"y has shape \(\), expected \(2,\)"),
        ("ab", [0.0, 0.0], TypeError, "x='ab' is not a numeric array"),
        ([0.1, 0.2], [None, {}], TypeError, "y=.* is not a numeric array"),
    ],
)
def test_update_refuses_bad_points(x: Any, y: Any, error: type, match: str) -> None:
    m = model()
    before = snapshot(m)
    with pytest.raises(error, match=match):
        m.update(x, y)
    assert_unchanged(m, before)


def test_update_many_refuses_a_nan_row_before_anything_changes() -> None:
    m = model()
    before = snapshot(m)
    X = np.zeros((5, 2))
    Y = np.zeros((5, 2))
    Y[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"Y\[3, 1\]=nan"):
        m.update_many(X, Y)
    with pytest.raises(ValueError, match="X has 5 rows but Y has 4"):
        m.update_many(X, np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"X has shape \(5,\), expected \(N, 2\)"):
        m.update_many(X[:, 0], Y)
    assert_unchanged(m, before)


def test_predictions_refuse_bad_queries() -> None:
    m = model()
    with pytest.raises(ValueError, match=r"x\[0\]=nan"):
        m.predict([np.nan, 0.0])
    with pytest.raises(ValueError, match=r"X\[1, 0\]=inf"):
        m.predict_many([[0.0, 0.0], [np.inf, 0.0]])
    with pytest.raises(ValueError, match=r"X has shape \(3, 3\)"):
        m.features(np.zeros((3, 3)))


def test_a_bad_mean_function_is_refused_and_changes_nothing() -> None:
    def wrong_shape(x: np.ndarray) -> np.ndarray:
        return np.zeros(3)

    def nan_at_second(x: np.ndarray) -> np.ndarray:
        return np.array([0.0, np.nan if x[0] > 0.5 else 0.0])

    with pytest.raises(ValueError, match=r"mean\(X\[0\]\) has shape \(3,\), expected \(2,\)"):
        model(mean=wrong_shape)
    m = ISSGPR(2, 2, **KW, mean=nan_at_second)
    m.update([0.0, 0.0], [1.0, 1.0])
    before = snapshot(m)
    with pytest.raises(ValueError, match=r"mean\(X\)\[1, 1\]=nan"):
        m.update_many([[0.1, 0.0], [0.9, 0.0]], [[0.0, 0.0], [0.0, 0.0]])
    with pytest.raises(ValueError, match=r"mean\(x\)\[1\]=nan"):
        m.predict([0.9, 0.0])
    assert_unchanged(m, before)
    with pytest.raises(TypeError, match="mean=3 is not callable"):
        ISSGPR(2, 2, **KW, mean=3)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("change", "error", "match"),
    [
        ({"n_features": 0}, ValueError, r"n_features=0 must be in \[1, 4096\]"),
        ({"n_features": 2.5}, TypeError, "n_features=2.5 must be an integer"),
        ({"n_features": True}, TypeError, "n_features=True"),
        ({"lengthscales": [1.0, -1.0]}, ValueError, r"lengthscales\[1\]=-1.0 must be positive"),
        ({"lengthscales": [1.0]}, ValueError, "has 1 entries, expected 2"),
        ({"lengthscales": "1"}, TypeError, "lengthscales='1'"),
        ({"signal_std": 0.0}, ValueError, "signal_std=0.0 must be positive"),
        ({"noise_std": float("nan")}, ValueError, "noise_std=nan"),
        ({"noise_std": "0.1"}, TypeError, "noise_std='0.1' must be a real number"),
        ({"seed": -1}, ValueError, "seed=-1"),
        ({"forgetting": 1.5}, ValueError, r"forgetting=1.5 must be in \(0, 1\]"),
        ({"forgetting": 0.0}, ValueError, "forgetting=0.0"),
    ],
)
def test_bad_parameters_are_refused(change: dict[str, Any], error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        ISSGPR(2, 2, **{**KW, **change})


@pytest.mark.parametrize(
    ("n_in", "n_out", "error"), [(0, 1, ValueError), (2, 1.0, TypeError), (True, 1, TypeError)]
)
def test_bad_sizes_are_refused(n_in: Any, n_out: Any, error: type) -> None:
    with pytest.raises(error, match=r"n_in|n_out"):
        ISSGPR(n_in, n_out, **KW)


def test_read_only_and_integer_inputs_are_accepted() -> None:
    m = model()
    X = np.arange(4, dtype=np.int64).reshape(2, 2)
    Xr = X.astype(float)
    Xr.flags.writeable = False
    np.testing.assert_array_equal(m.predict_many(X), m.predict_many(Xr))
    np.testing.assert_array_equal(m.predict(X[1]), m.predict_many(Xr)[1])
